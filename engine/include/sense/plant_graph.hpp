#pragma once
// The explicit side of the hybrid for NCS counts (DESIGN.md 4.0): the plant
// graph π(F) (x -> x' for some input) and deg(x) = |{(u, x')}|, from which
// construction rules count transitions as sums over chains (1ᵀ A^k d),
// without the monolithic relation or even the product C ∧ G.
//
// Two representations: the plant's successor boxes when it has them (the
// cost of A·v is then a few box sums per pair, whatever the boxes' sizes), or
// else the edges of π(F) enumerated from the BDD (a step per transition).
#include <sense/count.hpp>
#include <sense/export.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

namespace sense {

struct BoxTerms;
struct PlantBoxes;
struct PlantModel;

struct SENSE_API PlantGraph {
  __extension__ typedef unsigned __int128 Weight;

  std::uint64_t states = 0;  // grid points (flat index, axis 0 fastest)
  std::vector<std::uint64_t> degree;  // deg(x)
  Count transitions = 0;  // |F| = Σ deg (from boxes: checked against the relation)
  std::vector<bool> in_state_set;

  // (A v)[x] = sum over x -> y of v[y], in 128-bit arithmetic; nothing on overflow.
  std::optional<std::vector<Weight>> forward(const std::vector<Weight>& v) const;
  // A v and A w in one pass (about the cost of one).
  std::optional<std::pair<std::vector<Weight>, std::vector<Weight>>> forward(const std::vector<Weight>& v,
                                                                             const std::vector<Weight>& w) const;
  // For k = 0..steps: Σ (A^k deg) and Σ (A^k s), s the state set's indicator:
  // the sums over chains of k + 1 states that the rules' counts are made of.
  // From boxes they are ((Aᵀ)^k 1)ᵀ deg and ((Aᵀ)^k 1)ᵀ s, one vector for
  // both. Nothing beyond 2^128 per entry.
  std::optional<std::vector<std::pair<Count, Count>>> chain_sums(std::size_t steps) const;
  bool has_edge(std::uint64_t from, std::uint64_t to) const;
  // Σ v exactly; nothing beyond 2^128.
  static std::optional<Count> total(const std::vector<Weight>& v);

  // Enumerated edges: the CSR of π(F).
  std::vector<std::uint64_t> offsets, targets;
  // Or signed boxes grouped by shape (engine/src/detail/box_terms.hpp).
  std::shared_ptr<const PlantBoxes> boxes;
  std::shared_ptr<const BoxTerms> terms;
};

// The plant graph, built once per plant model and cached in it; nothing when
// the plant has too many transitions to enumerate and no boxes (rules then
// count symbolically).
SENSE_API std::shared_ptr<const PlantGraph> plant_graph(const PlantModel& plant);
// Starts building the graph from the plant's boxes on other threads, where no
// BDD work happens (the BDD parts it needs are done here first), so that a
// rule's BDD construction and the count's explicit work overlap; plant_graph()
// then waits for it. Nothing without boxes or with a graph already.
SENSE_API void prefetch_plant_graph(const PlantModel& plant);

}  // namespace sense
