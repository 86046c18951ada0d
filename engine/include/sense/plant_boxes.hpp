#pragma once
// The explicit side of a growth-bound abstraction (DESIGN.md 3.2, 4.0): every
// state-input pair's successor box, grouped by state. The relation F is the
// union of these boxes; the NCS counts (sums over chains of the plant graph)
// are computed from them in time linear in the number of pairs, where
// enumerating F would cost a step per transition (Inver: 5.8 M pairs against
// 3.6·10⁹ transitions). Plant files carry them as the section "boxes".
#include <sense/count.hpp>
#include <sense/export.hpp>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace sense {

class Grid;

struct SENSE_API PlantBoxes {
  std::vector<std::uint64_t> extent;   // points per state axis
  std::uint64_t inputs = 0;            // input grid points
  std::vector<std::uint64_t> offsets;  // pairs of state s (flat index, axis 0 fastest): [offsets[s], offsets[s+1])
  std::vector<std::uint32_t> input;    // per pair: flat input index, increasing within a state
  std::vector<std::uint32_t> bounds;   // per pair: 2d cell indices, lo[0..d) then hi[0..d)

  std::size_t dimension() const noexcept { return extent.size(); }
  std::uint64_t states() const noexcept { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::uint64_t pairs() const noexcept { return input.size(); }
  const std::uint32_t* lo(std::uint64_t pair) const noexcept { return &bounds[pair * 2 * dimension()]; }
  const std::uint32_t* hi(std::uint64_t pair) const noexcept { return lo(pair) + dimension(); }
  std::uint64_t cells(std::uint64_t pair) const noexcept;  // successors of one pair
  Count transitions() const;                               // |F|
};

// The section's bytes (docs/file-format.md, "The boxes section"): a header and
// a zlib-compressed stream of per-pair differences.
SENSE_API std::string encode_boxes(const PlantBoxes& boxes);
// Checks everything against the grids (axis lengths, increasing inputs, boxes
// inside the grid); `source` names the file in the "is corrupted" errors.
SENSE_API PlantBoxes decode_boxes(std::string_view bytes, const Grid& states, const Grid& inputs, std::string_view source);

}  // namespace sense
