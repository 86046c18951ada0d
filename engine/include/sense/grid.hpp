#pragma once
// Grid: the uniform, origin-aligned grid of SCOTS v0.2 (DESIGN.md 3.1), bit for
// bit. Per axis: Nl = ceil(lb/eta), Nu = floor(ub/eta) in IEEE double,
// n = Nu - Nl + 1 points, first = Nl*eta, value(k) = eta*k + first,
// index(v) = lround((v - first)/eta), b = max(1, ceil(log2 n)) bits. Codes
// n .. 2^b - 1 are not grid points. The user's lb/ub are not kept.
#include <sense/export.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace sense {

struct SENSE_API Axis {
  double first = 0;  // value of index 0
  double eta = 1;  // spacing
  std::uint64_t points = 1;
  int bits = 1;  // BDD bits of the index, max(1, ceil(log2 points))
  double z = 0;  // measurement-error bound (cell radius is eta/2 + z)

  double value(std::uint64_t k) const noexcept { return eta * static_cast<double>(k) + first; }
  double last() const noexcept { return value(points - 1); }
  double radius() const noexcept { return eta / 2 + z; }
  // lround((v - first)/eta) if v lies in [first - eta/2, last + eta/2], else nothing.
  std::optional<std::uint64_t> index_of(double v) const noexcept;
  bool operator==(const Axis&) const = default;
};

// Index ranges [lo, hi] of the cells that touch (outer) or lie inside (inner)
// the interval [a, b], with SCOTS's epsilon 1e-12 (CASES.md 0.7).
enum class BoxMode { outer, inner };

class SENSE_API Grid {
 public:
  Grid() = default;
  explicit Grid(std::vector<Axis> axes);

  // Throws sense::Error on lb > ub, eta <= 0, non-finite values, ub - lb < eta,
  // or an axis of more than 2^62 points.
  static Grid from_bounds(std::span<const double> lb, std::span<const double> ub, std::span<const double> eta,
                          std::span<const double> z = {});
  // A 1-D grid of n points with values 0 .. n-1 (counters, modes, flags).
  static Grid discrete(std::uint64_t n);

  std::size_t dimension() const noexcept { return axes_.size(); }
  const Axis& axis(std::size_t i) const { return axes_.at(i); }
  const std::vector<Axis>& axes() const noexcept { return axes_; }
  int total_bits() const noexcept;

  // Number of grid points; throws sense::Error when it exceeds 2^64 - 1.
  std::uint64_t points() const;
  // Number of grid points as a double (never overflows).
  double points_approx() const noexcept;

  // Flat index over all points with axis 0 varying fastest.
  std::uint64_t flat(std::span<const std::uint64_t> indices) const noexcept;
  void unflat(std::uint64_t id, std::span<std::uint64_t> indices) const noexcept;

  std::optional<std::vector<std::uint64_t>> indices_of(std::span<const double> values) const;
  std::vector<double> values_of(std::span<const std::uint64_t> indices) const;

  std::optional<std::pair<std::uint64_t, std::uint64_t>> cell_range(std::size_t axis, double a, double b,
                                                                    BoxMode mode) const;

  bool operator==(const Grid&) const = default;

 private:
  std::vector<Axis> axes_;
};

SENSE_API std::string format_value(double v);  // 12 significant digits, trailing zeros dropped

}  // namespace sense
