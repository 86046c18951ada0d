#pragma once
// The explicit side of the hybrid for NCS counts (DESIGN.md 4.0): the plant
// graph π(F) (x -> x' for some input) in CSR form and deg(x) = |{(u, x')}|,
// from which construction rules count transitions as sums over chains
// (1ᵀ A^k d), without the monolithic relation or even the product C ∧ G.
#include <sense/count.hpp>
#include <sense/export.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace sense {

struct PlantModel;

struct SENSE_API PlantGraph {
  std::uint64_t states = 0;              // grid points (flat index, axis 0 fastest)
  std::vector<std::uint64_t> offsets;    // CSR of π(F)
  std::vector<std::uint64_t> targets;
  std::vector<std::uint64_t> degree;     // deg(x)
  std::vector<bool> in_state_set;

  // (A v)[x] = sum over x -> y of v[y], in 128-bit arithmetic; nothing on overflow.
  __extension__ typedef unsigned __int128 Weight;
  std::optional<std::vector<Weight>> forward(const std::vector<Weight>& v) const;
  bool has_edge(std::uint64_t from, std::uint64_t to) const;
};

// The plant graph, built once per plant model and cached in it; nothing when
// the plant has too many transitions to enumerate (rules then count symbolically).
SENSE_API std::shared_ptr<const PlantGraph> plant_graph(const PlantModel& plant);

}  // namespace sense
