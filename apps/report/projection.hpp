#pragma once
// Pictures of plant sets: a set over x1 projected onto two of its axes, as a
// raster of cells (coverage and simulate draw with it).
#include <sense/controller.hpp>
#include <sense/set.hpp>

#include <fmt/format.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sense::cli {

// The colours of the targets in both pictures, with the names their legends give.
struct TargetColour {
  const char* hex;
  const char* name;
};
inline constexpr TargetColour target_colours[] = {{"#1f77b4", "blue"},  {"#ff7f0e", "orange"}, {"#9467bd", "purple"},
                                                  {"#8c564b", "brown"}, {"#e377c2", "pink"},   {"#17becf", "cyan"}};
inline const TargetColour& target_colour(std::size_t t) { return target_colours[t % std::size(target_colours)]; }

// The vertical axis's title, turned along the left edge: beside the top value it was clipped
// at the picture's border ("axis 1)").
inline std::string vertical_axis_title(double top, double height, std::size_t axis) {
  const double x = 12, y = top + height / 2;
  return fmt::format(
      "<text x=\"{0}\" y=\"{1:.2f}\" text-anchor=\"middle\" transform=\"rotate(-90 {0} {1:.2f})\">axis "
      "{2}</text>\n",
      x, y, axis);
}

// A 2-D boolean picture of a set over x1, projected onto axes (ax, ay).
struct Raster {
  std::uint64_t w = 0, h = 0;
  std::vector<std::uint8_t> cells;  // row-major, y = 0 first
  bool at(std::uint64_t x, std::uint64_t y) const { return cells[y * w + x] != 0; }
};

class Projector {
 public:
  Projector(const Controller& c, std::size_t x1, std::size_t ax, std::size_t ay) : c_(c), x1_(x1), ax_(ax), ay_(ay) {
    const Slot& slot = c.layout->slot(x1);
    bdd others = bddtrue, zero = bddtrue;
    for (std::size_t a = 0; a < slot.domains.size(); ++a) {
      if (a == ax || a == ay) continue;
      for (int v : slot.domains[a].current) {
        others &= bdd_ithvar(v);
        zero &= bdd_nithvar(v);
      }
    }
    other_axes_ = others;
    zero_others_ = zero;
  }
  // f over {x1} (and possibly other axes): the cells (x, y) with some x1 in f.
  Raster raster(const bdd& f) const {
    const Grid& g = c_.layout->slot(x1_).grid;
    // Both axes the same (a 1-D plant state): one row.
    const bool row = ax_ == ay_;
    Raster r{g.axis(ax_).points, row ? 1 : g.axis(ay_).points, {}};
    r.cells.assign(r.w * r.h, 0);
    const bdd flat = bdd_exist(f, other_axes_) & zero_others_;
    Set(c_.layout, {{x1_, Copy::current}}, flat).for_each([&](const Element& e) {
      r.cells[(row ? 0 : e[ay_]) * r.w + e[ax_]] = 1;
      return true;
    });
    return r;
  }

 private:
  const Controller& c_;
  std::size_t x1_, ax_, ay_;
  bdd other_axes_, zero_others_;
};

}  // namespace sense::cli
