#pragma once
// The two archive targets' work on one input: decode it as the CLI reads a
// file, interpret it as its kind says (what every command does next), and
// check that what was accepted can be written and read back unchanged.
#include "fuzz_support.hpp"

#include <sense/archive.hpp>
#include <sense/controller.hpp>
#include <sense/ncs_model.hpp>
#include <sense/ncs_state.hpp>
#include <sense/plant_boxes.hpp>
#include <sense/plant_graph.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace sense::fuzz {

inline void interpret(const Archive& a) {
  switch (a.metadata.kind) {
    case ArtifactKind::plant: {
      const PlantModel p = plant_model_from(a);
      if (p.boxes) (void)plant_graph(p);  // decodes the boxes and checks them against |F|
      break;
    }
    case ArtifactKind::ncs: {
      const NcsModel m = ncs_model_from(a);
      const NcsStateCodec codec(m.layout, m);
      (void)codec.written_slots();
      break;
    }
    case ArtifactKind::controller: {
      const Controller c = controller_from(a);
      const NcsStateCodec codec(c.layout, c.ncs);
      (void)codec.written_slots();
      break;
    }
    case ArtifactKind::set: break;
    case ArtifactKind::plant_shard: break;
  }
}

// A decoded archive encodes to bytes that decode again, and encoding those
// gives the same bytes (encode fills in an empty tool version or creation
// time; a file's unknown metadata keys are dropped, once).
inline void check_round_trip(const Archive& a) {
  const std::string once = encode_archive(a);
  const Archive again = decode_archive(once, "the re-encoded archive", Context::get());
  if (encode_archive(again) != once) {
    std::fprintf(stderr, "sense fuzz: an accepted archive does not round-trip through encode and decode\n");
    std::abort();
  }
}

inline void decode_input(std::string_view bytes) {
  run_input([&] {
    const Archive a = decode_archive(bytes, "input.sense", Context::get());
    // A file's content refused by its interpretation is a rejection too; the
    // round trip must hold for every file decode accepts.
    check_round_trip(a);
    interpret(a);
  });
}

}  // namespace sense::fuzz
