#include <sense/error.hpp>
#include <sense/grid.hpp>

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <limits>

namespace sense {
namespace {

constexpr double scots_epsilon = 1e-12;  // CUDD's epsilon, used by SCOTS's polytope sets
constexpr std::uint64_t max_axis_points = std::uint64_t{1} << 62;

int bits_for(std::uint64_t points) {
  int bits = 1;
  while (bits < 64 && (std::uint64_t{1} << bits) < points) ++bits;
  return bits;
}

}  // namespace

std::string format_value(double v) {
  // 12 significant digits: a grid value first + k * eta is 0.6000000000000001 in binary
  // (issue 19, finding 13), and no grid is that fine; a value written so still reads back
  // onto its grid point (the parsers allow 1e-9 * eta).
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::general, 12);
  return std::string(buffer, result.ptr);
}

std::optional<std::uint64_t> Axis::index_of(double v) const noexcept {
  if (!std::isfinite(v)) return std::nullopt;
  if (v < first - eta / 2 || v > last() + eta / 2) return std::nullopt;
  const long long k = std::lround((v - first) / eta);
  if (k < 0 || static_cast<std::uint64_t>(k) >= points) return std::nullopt;
  return static_cast<std::uint64_t>(k);
}

Grid::Grid(std::vector<Axis> axes) : axes_(std::move(axes)) {
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    const Axis& a = axes_[i];
    if (a.points == 0 || a.points > max_axis_points || !(a.eta > 0) || !std::isfinite(a.first) ||
        !std::isfinite(a.eta) || !std::isfinite(a.z) || a.z < 0 || a.bits != bits_for(a.points)) {
      throw Error(fmt::format("invalid grid axis {}: first {}, eta {}, {} points, {} bits, z {}", i,
                              format_value(a.first), format_value(a.eta), a.points, a.bits, format_value(a.z)));
    }
  }
}

Grid Grid::from_bounds(std::span<const double> lb, std::span<const double> ub, std::span<const double> eta,
                       std::span<const double> z) {
  if (lb.empty()) throw Error("a grid needs at least one dimension");
  if (ub.size() != lb.size() || eta.size() != lb.size() || (!z.empty() && z.size() != lb.size())) {
    throw Error(fmt::format("grid bounds disagree in dimension: lb has {}, ub {}, eta {}{}", lb.size(), ub.size(),
                            eta.size(), z.empty() ? "" : fmt::format(", z {}", z.size())));
  }
  std::vector<Axis> axes(lb.size());
  for (std::size_t i = 0; i < lb.size(); ++i) {
    const double l = lb[i], u = ub[i], e = eta[i], zi = z.empty() ? 0.0 : z[i];
    if (!std::isfinite(l) || !std::isfinite(u) || !std::isfinite(e) || !std::isfinite(zi)) {
      throw Error(fmt::format("grid dimension {}: bounds, eta and z must be finite numbers", i));
    }
    if (!(e > 0)) throw Error(fmt::format("grid dimension {}: eta must be positive (got {})", i, format_value(e)));
    if (u < l) {
      throw Error(fmt::format("grid dimension {}: upper bound {} is below lower bound {}", i, format_value(u),
                              format_value(l)));
    }
    if (zi < 0) throw Error(fmt::format("grid dimension {}: z must not be negative (got {})", i, format_value(zi)));
    if (u - l < e) {
      throw Error(fmt::format("grid dimension {}: the interval [{}, {}] is shorter than eta {}, so it holds no cell", i,
                              format_value(l), format_value(u), format_value(e)));
    }
    // IEEE double division on purpose: SCOTS does it so, and Jet, DC-DC and
    // onedim lose points against exact arithmetic (CASES.md 15).
    const double nl = std::ceil(l / e);
    const double nu = std::floor(u / e);
    const double count = nu - nl + 1;
    if (!(count >= 1) || count > static_cast<double>(max_axis_points) || std::fabs(nl) > 9.0e15 ||
        std::fabs(nu) > 9.0e15) {
      throw Error(
          fmt::format("grid dimension {}: [{}, {}] with eta {} has about {:.3g} points, more than the "
                      "2^62 an axis can hold",
                      i, format_value(l), format_value(u), format_value(e), count));
    }
    Axis& a = axes[i];
    a.points = static_cast<std::uint64_t>(count);
    a.first = nl * e;
    a.eta = e;
    a.z = zi;
    a.bits = bits_for(a.points);
  }
  return Grid(std::move(axes));
}

Grid Grid::discrete(std::uint64_t n) {
  if (n == 0) throw Error("a discrete grid needs at least one value");
  Axis a;
  a.first = 0;
  a.eta = 1;
  a.points = n;
  a.bits = bits_for(n);
  return Grid({a});
}

int Grid::total_bits() const noexcept {
  int bits = 0;
  for (const Axis& a : axes_) bits += a.bits;
  return bits;
}

std::uint64_t Grid::points() const {
  std::uint64_t total = 1;
  for (const Axis& a : axes_) {
    if (a.points != 0 && total > std::numeric_limits<std::uint64_t>::max() / a.points) {
      throw Error(fmt::format("the grid has about {:.3g} points, more than 2^64", points_approx()),
                  ErrorCategory::resource);
    }
    total *= a.points;
  }
  return total;
}

double Grid::points_approx() const noexcept {
  double total = 1;
  for (const Axis& a : axes_) total *= static_cast<double>(a.points);
  return total;
}

std::uint64_t Grid::flat(std::span<const std::uint64_t> indices) const noexcept {
  std::uint64_t id = 0;
  for (std::size_t i = axes_.size(); i-- > 0;) id = id * axes_[i].points + indices[i];
  return id;
}

void Grid::unflat(std::uint64_t id, std::span<std::uint64_t> indices) const noexcept {
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    indices[i] = id % axes_[i].points;
    id /= axes_[i].points;
  }
}

std::optional<std::vector<std::uint64_t>> Grid::indices_of(std::span<const double> values) const {
  if (values.size() != axes_.size()) {
    throw Error(fmt::format("expected {} coordinates, got {}", axes_.size(), values.size()));
  }
  std::vector<std::uint64_t> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto k = axes_[i].index_of(values[i]);
    if (!k) return std::nullopt;
    out[i] = *k;
  }
  return out;
}

std::vector<double> Grid::values_of(std::span<const std::uint64_t> indices) const {
  std::vector<double> out(indices.size());
  for (std::size_t i = 0; i < indices.size(); ++i) out[i] = axes_.at(i).value(indices[i]);
  return out;
}

std::optional<std::pair<std::uint64_t, std::uint64_t>> Grid::cell_range(std::size_t axis, double a, double b,
                                                                        BoxMode mode) const {
  const Axis& ax = axes_.at(axis);
  const double rho = ax.radius();
  // The exact evaluation of CASES.md 0.7: cell bounds are eta*k + (first -/+ rho).
  const double lo_offset = ax.first - rho;
  const double hi_offset = ax.first + rho;
  // Both conditions are monotone in k (eta*k + c is monotone in IEEE
  // arithmetic), so each end of the kept interval is a binary search.
  auto cell_lo = [&](std::uint64_t k) { return ax.eta * static_cast<double>(k) + lo_offset; };
  auto cell_hi = [&](std::uint64_t k) { return ax.eta * static_cast<double>(k) + hi_offset; };
  auto lower_ok = [&](std::uint64_t k) {  // false ... false true ... true
    return mode == BoxMode::outer ? cell_hi(k) >= a - scots_epsilon : cell_lo(k) >= a + scots_epsilon;
  };
  auto upper_ok = [&](std::uint64_t k) {  // true ... true false ... false
    return mode == BoxMode::outer ? cell_lo(k) <= b + scots_epsilon : cell_hi(k) <= b - scots_epsilon;
  };
  std::uint64_t first_ok = 0, end = ax.points;  // first k with lower_ok
  while (first_ok < end) {
    const std::uint64_t mid = first_ok + (end - first_ok) / 2;
    if (lower_ok(mid))
      end = mid;
    else
      first_ok = mid + 1;
  }
  std::uint64_t past_ok = 0;  // first k without upper_ok
  end = ax.points;
  while (past_ok < end) {
    const std::uint64_t mid = past_ok + (end - past_ok) / 2;
    if (upper_ok(mid))
      past_ok = mid + 1;
    else
      end = mid;
  }
  if (first_ok >= ax.points || past_ok == 0 || first_ok > past_ok - 1) return std::nullopt;
  const std::uint64_t lo = first_ok, hi = past_ok - 1;
  return std::make_pair(lo, hi);
}

}  // namespace sense
