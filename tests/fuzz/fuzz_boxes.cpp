// The plant files' successor-boxes section (docs/fuzzing.md, plant_boxes.hpp):
// encoded_boxes on any bytes, then every walk of the encoded form. The grids
// are the ones the input's header names when they are small (so that inputs
// get past the header's check against the grids and into the blocks), a fixed
// pair otherwise. Accepted boxes must survive encode_boxes and a second decoding.
#include "fuzz_support.hpp"

#include <sense/grid.hpp>
#include <sense/plant_boxes.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

namespace {

constexpr std::uint64_t max_dimension = 4, max_states = std::uint64_t{1} << 16, max_inputs = 64;

std::uint64_t u64_at(std::string_view data, std::size_t pos) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t{static_cast<unsigned char>(data[pos + i])} << (8 * i);
  return v;
}

int bits_for(std::uint64_t points) {
  int bits = 1;
  while (bits < 64 && (std::uint64_t{1} << bits) < points) ++bits;
  return bits;
}

sense::Grid grid_of(const std::vector<std::uint64_t>& points) {
  std::vector<sense::Axis> axes;
  for (std::uint64_t n : points) axes.push_back({0, 1, n, bits_for(n), 0});
  return sense::Grid(std::move(axes));
}

// The grids the header names (magic, d, extents, inputs), if small; else 16 x 16 states and 9 inputs.
std::pair<sense::Grid, sense::Grid> grids_for(std::string_view data) {
  std::vector<std::uint64_t> extent{16, 16};
  std::uint64_t inputs = 9;
  if (data.size() >= 12) {
    const std::uint64_t d = u64_at(data, 4);
    if (d >= 1 && d <= max_dimension && data.size() >= 12 + 8 * (d + 1)) {
      std::vector<std::uint64_t> e;
      std::uint64_t states = 1;
      for (std::uint64_t i = 0; i < d; ++i) {
        e.push_back(u64_at(data, 12 + 8 * i));
        if (e.back() == 0 || e.back() > max_states) states = max_states + 1;
        if (states <= max_states) states *= e.back();
      }
      const std::uint64_t u = u64_at(data, 12 + 8 * d);
      if (states <= max_states && u >= 1 && u <= max_inputs) extent = e, inputs = u;
    }
  }
  return {grid_of(extent), grid_of({inputs})};
}

void walk(const std::string& bytes) {
  const auto [states, inputs] = grids_for(bytes);
  const sense::PlantBoxes encoded = sense::encoded_boxes(bytes, states, inputs, "input.boxes");
  const sense::PlantBoxes boxes = sense::materialize(encoded);  // every block, checked
  (void)encoded.transitions();
  // Ranges from the second block on, as threads walk them.
  if (encoded.blocks.size() > 1) {
    encoded.for_each_state([](std::uint64_t, const std::uint32_t*, const std::uint32_t*, std::size_t) { return true; },
                           encoded.block_states, encoded.states());
  }
  // The materialized form encodes to the same section (encode_boxes's block size and compression).
  if (sense::encode_boxes(boxes) != bytes) {
    const sense::PlantBoxes again =
        sense::materialize(sense::encoded_boxes(sense::encode_boxes(boxes), states, inputs, "the re-encoded boxes"));
    if (again.offsets != boxes.offsets || again.input != boxes.input || again.bounds != boxes.bounds) {
      std::fprintf(stderr, "sense fuzz: accepted boxes do not round-trip through encode_boxes\n");
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  sense::fuzz::init_context();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(sense::fuzz::text_of(data, size));
  sense::fuzz::run_input([&] { walk(bytes); });
  return 0;
}
