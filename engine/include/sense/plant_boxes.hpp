#pragma once
// The explicit side of a growth-bound abstraction (DESIGN.md 3.2, 4.0): every
// state-input pair's successor box, grouped by state. The relation F is the
// union of these boxes; the NCS counts (sums over chains of the plant graph)
// are computed from them in time linear in the number of pairs, where
// enumerating F would cost a step per transition (Inver: 5.8 M pairs against
// 3.6·10⁹ transitions). Plant files carry them as the section "boxes".
//
// Two forms: materialized (the abstraction's tables) or encoded (a plant
// file's section, 9 bytes a pair before compression: walking it decodes state
// by state, so reading a plant file costs nothing until the boxes are used).
#include <sense/count.hpp>
#include <sense/export.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace sense {

class Grid;

struct SENSE_API PlantBoxes {
  std::vector<std::uint64_t> extent;  // points per state axis
  std::uint64_t inputs = 0;  // input grid points
  // Materialized:
  std::vector<std::uint64_t> offsets;  // pairs of state s (flat index, axis 0 fastest): [offsets[s], offsets[s+1])
  std::vector<std::uint32_t> input;  // per pair: flat input index, increasing within a state
  std::vector<std::uint32_t> bounds;  // per pair: 2d cell indices, lo[0..d) then hi[0..d)
  // Encoded (offsets, input and bounds empty), in blocks of block_states
  // states compressed one by one, so that threads can decode ranges:
  std::string encoded;
  std::string source;  // the file, for "is corrupted" messages
  std::uint64_t encoded_pairs = 0;
  std::uint64_t block_states = 0;
  struct Block {
    std::uint64_t offset = 0, packed = 0, raw = 0, pairs = 0;  // offset of its bytes in `encoded`
  };
  std::vector<Block> blocks;

  bool is_encoded() const noexcept { return !encoded.empty(); }
  std::size_t dimension() const noexcept { return extent.size(); }
  std::uint64_t states() const noexcept;
  std::uint64_t pairs() const noexcept { return is_encoded() ? encoded_pairs : input.size(); }
  // Materialized form only:
  const std::uint32_t* lo(std::uint64_t pair) const noexcept { return &bounds[pair * 2 * dimension()]; }
  const std::uint32_t* hi(std::uint64_t pair) const noexcept { return lo(pair) + dimension(); }

  // visit(state, inputs, bounds, n) for every state of [first, last) in order,
  // n pairs each (bounds: 2d per pair, lo then hi); stops when visit returns
  // false. An encoded form is checked as it is decoded: damage throws
  // sense::Error. Ranges that start on a block boundary decode nothing twice.
  using Visitor = std::function<bool(std::uint64_t, const std::uint32_t*, const std::uint32_t*, std::size_t)>;
  void for_each_state(const Visitor& visit) const { for_each_state(visit, 0, states()); }
  void for_each_state(const Visitor& visit, std::uint64_t first, std::uint64_t last) const;
  // Where ranges for threads should start: block boundaries (1 when materialized).
  std::uint64_t range_granularity() const noexcept { return is_encoded() ? block_states : 1; }
  Count transitions() const;  // |F|
};

// The successors of one box.
inline std::uint64_t box_cells(const std::uint32_t* bounds, std::size_t d) noexcept {
  std::uint64_t n = 1;
  for (std::size_t i = 0; i < d; ++i) n *= static_cast<std::uint64_t>(bounds[d + i] - bounds[i]) + 1;
  return n;
}

// The section's bytes (docs/file-format.md, "The boxes section"): a header and
// a zlib-compressed stream of per-pair differences (of an encoded form: its bytes).
SENSE_API std::string encode_boxes(const PlantBoxes& boxes);

// The same bytes made state by state, block by block, so that the pairs of a large
// abstraction (computed in slabs, or read from shards) are never all in memory.
// States per block of the section for a grid of `states` points (blocks encode and decode on their own).
SENSE_API std::uint64_t box_block_states(std::uint64_t states) noexcept;

class SENSE_API BoxesEncoder {
 public:
  BoxesEncoder(std::vector<std::uint64_t> extent, std::uint64_t inputs);
  // The n pairs of state s (inputs increasing, bounds 2d each, lo then hi). States come in
  // increasing order; a state not given has no pairs.
  void add(std::uint64_t s, const std::uint32_t* inputs, const std::uint32_t* bounds, std::size_t n);
  std::uint64_t pairs() const noexcept { return pairs_ + block_pairs_; }
  // Block `block` of an encoded form of the same grids, copied as it is compressed: the
  // encoder must stand at that block's first state (every state before it given).
  void copy_block(const PlantBoxes& encoded, std::uint64_t block);
  std::uint64_t block_states() const noexcept { return per_block_; }
  std::string finish();  // the section's bytes; the encoder is spent

 private:
  void record(std::uint64_t s, const std::uint32_t* inputs, const std::uint32_t* bounds, std::size_t n);
  void flush();  // compresses the current block
  std::vector<std::uint64_t> extent_;
  std::uint64_t inputs_ = 0, states_ = 0, per_block_ = 0, block_count_ = 0;
  std::uint64_t next_ = 0, block_ = 0, block_pairs_ = 0, pairs_ = 0;
  std::vector<std::int64_t> ref_;
  std::string raw_, table_, data_;
};
// The encoded form; the header is checked against the grids (axis lengths,
// inputs), the rest when walked. `source` names the file in error messages.
SENSE_API PlantBoxes encoded_boxes(std::string bytes, const Grid& states, const Grid& inputs, std::string source);
// The materialized form of either.
SENSE_API PlantBoxes materialize(const PlantBoxes& boxes);

}  // namespace sense
