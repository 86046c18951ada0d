#pragma once
// The fixed points of DESIGN.md 5 on a Game, with controller extraction that
// guarantees progress. All sets are BDDs over the game's states (or pairs for
// controllers); `allowed` is the set a run may never leave (C ∧ safe ∧ ¬avoid).
//
//   safety      G allowed:           νZ. allowed ∧ pre(Z)
//   reach       allowed U target:    μZ. target ∨ (allowed ∧ pre(Z)), layered
//   persistence G allowed ∧ FG T:    μX. νY. allowed ∧ ((T ∧ pre(Y)) ∨ pre(X)), by outer layer
//   recurrence  G allowed ∧ ∧k GF Tk: νX. ∧k μY. X ∧ ((Tk ∧ pre(X)) ∨ pre(Y)); mode k is the
//               layered reach to Tk inside the final X (K = 1: GF T)
#include <sense/bdd.hpp>
#include <sense/controller.hpp>
#include <sense/export.hpp>
#include <sense/game.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sense {

struct SynthesisStatistics {
  std::size_t iterations = 0;  // outer iterations (the only loop's for safety and reach)
  std::size_t inner_iterations = 0;  // inner iterations, summed
  std::size_t pre_calls = 0;
  double pre_seconds = 0;
  double seconds = 0;
  std::size_t peak_nodes = 0;  // the largest iterate
  nlohmann::json to_json() const;
};

struct SynthesisResult {
  bdd winning;  // states
  std::vector<ControllerMode> modes;  // pairs over the game's pair space; advance over states
  SynthesisStatistics statistics;
};

// The controller of a synthesis result on `model`: its domain, modes and the
// model's structure (provenance and tau are the caller's).
SENSE_API Controller controller_of(const NcsModel& model, const SynthesisResult& result, std::string spec,
                                   Acceptance acceptance);

// The layered attractor of `base` inside `within`: every state keeps the pairs
// of the first layer that reached it (base states keep `base_pairs`).
struct LayeredReach {
  bdd states;
  bdd pairs;
  std::size_t layers = 0;
};
// At most `max_layers` layers beyond the base (bounded reachability).
SENSE_API LayeredReach layered_reach(const Game& game, const bdd& base, const bdd& base_pairs, const bdd& within,
                                     SynthesisStatistics& statistics, std::size_t max_layers = SIZE_MAX);

SENSE_API SynthesisResult solve_safety(const Game& game, const bdd& allowed);
SENSE_API SynthesisResult solve_reach(const Game& game, const bdd& target, const bdd& allowed,
                                      std::size_t max_steps = SIZE_MAX);
SENSE_API SynthesisResult solve_persistence(const Game& game, const bdd& target, const bdd& allowed);
SENSE_API SynthesisResult solve_recurrence(const Game& game, const std::vector<bdd>& targets,
                                           const std::vector<std::string>& names, const bdd& allowed);

}  // namespace sense
