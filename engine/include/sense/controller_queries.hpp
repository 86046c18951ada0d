#pragma once
// Queries of a controller over states given as numbers, for the bindings (the
// Python module, the Octave/MATLAB MEX functions): its slots as columns of a
// state row, the admissible actions of one state or of a batch, and the arrays
// of its coverage picture. Batches are answered from flat copies of its BDDs,
// on all cores and without BuDDy, so a binding may run them without the engine
// to itself (the Python module releases the GIL).
#include <sense/controller.hpp>
#include <sense/export.hpp>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sense {
namespace detail {
class FlatDiagram;
}

// One state slot as the user writes it: its grid axes are columns of a state row.
struct SENSE_API WrittenSlot {
  std::size_t slot = 0;
  std::string name;
  std::size_t first_column = 0;
  std::optional<std::size_t> flag;  // the packet flag: NaN in every column means "no packet yet" (q)
};

struct SENSE_API CoverageGrid {
  std::uint64_t width = 0, height = 0;
  std::vector<std::uint8_t> winning, obstacles;  // row-major, row 0 = the lowest y
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> targets;
  std::vector<double> x, y;  // cell centres of both axes
  bool from_initial = false;
};

class SENSE_API ControllerQueries {
 public:
  // The controller file at `path` (sense::Error for a file that is not one).
  explicit ControllerQueries(const std::string& path);
  ~ControllerQueries();
  ControllerQueries(const ControllerQueries&) = delete;
  ControllerQueries& operator=(const ControllerQueries&) = delete;

  const Controller& controller() const noexcept { return c_; }
  const std::string& path() const noexcept { return path_; }
  const std::vector<WrittenSlot>& written() const noexcept { return written_; }
  std::size_t columns() const noexcept { return columns_; }
  std::vector<std::string> column_names() const;
  std::size_t action_count() const noexcept { return action_flat_count_; }
  std::vector<double> action_values(std::size_t flat) const;  // user units of the input grid point

  // Per state row (columns() values each): whether it is in the domain, and the admissible
  // actions (a row of action_count() flags, flat input-grid order) in mode `mode` after
  // advancing. Values are quantised to their cells; a row off the grid has none.
  void query(const double* states, std::size_t rows, std::size_t mode, std::uint8_t* in_domain,
             std::uint8_t* admissible) const;

  CoverageGrid coverage(std::size_t ax, std::size_t ay, std::optional<std::size_t> mode) const;

 private:
  bool encode(const double* row, std::uint8_t* value_of) const;
  void collect(std::uint32_t node, const detail::FlatDiagram& d, const std::uint8_t* value_of, std::uint32_t fixed,
               std::uint32_t bits, std::uint8_t* out) const;

  std::string path_;
  Controller c_;
  std::vector<WrittenSlot> written_;
  std::size_t columns_ = 0;
  std::unique_ptr<detail::FlatDiagram> domain_;
  std::vector<detail::FlatDiagram> pairs_, advance_;
  std::vector<int> input_position_;  // by BDD variable: its bit in the action code, or -1
  std::size_t action_bits_ = 0;
  std::vector<std::int64_t> flat_of_code_;  // action code -> flat input-grid index (-1: no grid point)
  std::size_t action_flat_count_ = 0;
  int variables_ = 0;
};

}  // namespace sense
