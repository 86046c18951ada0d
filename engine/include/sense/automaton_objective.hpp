#pragma once
// How the acceptance condition of a specification automaton is played on its
// product with a model (automaton_product.hpp): as one of the engine's fixed
// points, on sets of product states.
//
// Rejecting sinks (states every letter keeps, with the same marks, that the
// condition rejects) are left out of the allowed states and the marks only
// they carry out of the condition. What remains is read as
//   t                  stay: safety (G of the allowed states);
//   Inf(m)             reach when only accepting sinks carry m (their states
//                      the target), else GF of the m-marked product states;
//   Inf(m1) & ...      visit_each: GF of each mark (generalized Büchi);
//   Fin(m1) & ...      stay_eventually: FG outside the marked product states;
//   otherwise          parity (parity_game.hpp), when the condition's Zielonka
//                      tree over the mark combinations that occur is a chain
//                      (parity conditions, Inf & Fin, one Rabin or Streett
//                      pair): a priority per combination;
// and anything else (generalized Rabin or Streett conditions) is first turned
// into a parity automaton (zielonka_tree.hpp) by the caller: plays_directly says
// whether that is needed.
#include <sense/acceptance.hpp>
#include <sense/automaton_product.hpp>
#include <sense/bdd.hpp>
#include <sense/export.hpp>
#include <sense/omega_automaton.hpp>
#include <sense/synthesis.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sense {

struct AutomatonObjective {
  Acceptance::Goal goal = Acceptance::Goal::stay;
  std::vector<std::pair<std::string, bdd>> targets;  // over the product state
  bdd rejecting = bddfalse;  // product states in a rejecting sink
  std::string reading;  // how the condition was read, for summaries ("Inf(0) & Inf(1): GF of each mark")
};

// True when automaton_objective plays the automaton as it is (sense::Error, internal, otherwise).
SENSE_API bool plays_directly(const OmegaAutomaton& automaton);
SENSE_API AutomatonObjective automaton_objective(const OmegaAutomaton& automaton, const AutomatonProduct& product);

// Max-even priorities of the mark combinations `combos` (the mark sets that
// transitions carry) under `condition`, when one priority per combination
// says it: for every nonempty set S of combinations seen infinitely often,
// condition(∪S) holds iff the greatest priority in S is even. Nothing when no
// such assignment exists (or beyond 12 combinations).
SENSE_API std::optional<std::vector<unsigned>> parity_priorities(const AcceptanceCondition& condition,
                                                                 const std::vector<MarkSet>& combos);

// The acceptance condition of the objective's controller: its goal, its
// targets and the rejecting sinks (an avoid set) as sets over the memory and
// the plant state ({aut, x1}: verify lifts them by slot name).
SENSE_API Acceptance objective_acceptance(const AutomatonObjective& objective, const AutomatonProduct& product);

// The objective's fixed point on the product's game; `allowed` the states a
// run may visit (the product's C, safe and avoid sets), the rejecting sinks
// taken out here.
SENSE_API SynthesisResult solve_automaton_objective(const Game& game, const AutomatonObjective& objective,
                                                    const bdd& allowed);

}  // namespace sense
