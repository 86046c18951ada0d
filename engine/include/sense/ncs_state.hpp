#pragma once
// NCS states as people read and write them: slot by slot in state order, a
// flagged state slot ("no packet yet") shown as q, flag slots folded into
// the slot they flag. Text form on the command line: slots separated by '/',
// values by ',', e.g. "10,10/q/1,1/1,1" for (x1, x2, u1, u2) of a (2,2) model.
#include <sense/export.hpp>
#include <sense/layout.hpp>
#include <sense/ncs_structure.hpp>
#include <sense/set.hpp>

#include <nlohmann/json.hpp>

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sense {

class SENSE_API NcsStateCodec {
 public:
  NcsStateCodec(std::shared_ptr<const Layout> layout, const NcsStructure& structure);

  const Space& space() const noexcept { return space_; }
  // The slots a user writes, in order (flags excluded), e.g. {"x1", "x2", "u1", "u2"}.
  std::vector<std::string> written_slots() const;

  std::string format(const Element& state) const;  // "x1 = (10, 10)  x2 = q  u1 = (1, 1)  u2 = (1, 1)"
  std::string text(const Element& state) const;  // as parse reads it: "10,10/q/1,1/1,1"
  nlohmann::json to_json(const Element& state) const;  // {"x1": [10, 10], "x2": "q", ...}
  // Values must be grid points (within 1e-9 of a cell centre, relative to
  // eta): otherwise the error names the nearest one. Throws sense::Error.
  Element parse(std::string_view text) const;

  // The values of the plant_state slot (x1) in user units.
  std::vector<double> plant_state(const Element& state) const;

 private:
  struct Entry {
    std::size_t slot = 0;
    std::size_t offset = 0;  // in the Element
    std::optional<std::size_t> flag;  // offset of its flag component
    bool is_flag = false;
  };
  std::shared_ptr<const Layout> layout_;
  Space space_;
  std::vector<Entry> entries_;
  std::size_t plant_offset_ = 0, plant_slot_ = 0;
  std::size_t width_ = 0;
};

}  // namespace sense
