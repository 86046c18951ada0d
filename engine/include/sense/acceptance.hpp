#pragma once
// Acceptance: what every run of a controller's closed loop must satisfy
// (DESIGN.md 4.3). A specification plugin returns it with its fixed point; the
// controller file keeps it; verify checks it on the model and simulate along
// runs of the concrete plant, neither knowing which plugin made it. Sets are
// plant sets lifted to the model's plant_state slot (space {x1}), by name.
//
// Every run stays allowed (in the safe set when there is one, outside every
// avoid set, in the model's valid states) and, by the goal:
//   stay             nothing more (safety, G allowed);
//   reach            it reaches the union of the targets (allowed U target);
//   visit_each       it visits every target infinitely often (generalized Büchi,
//                    ∧ GF target_i; one target: GF T);
//   stay_eventually  from some point on it stays in the union of the targets
//                    (co-Büchi, FG target);
//   parity           target i is the set of priority i (they partition the
//                    allowed states): the greatest priority it visits
//                    infinitely often is even (max-even parity).
//
// An automaton specification (LTL formula or HOA file) carries its automaton:
// the controller is then one over the product of the model with it (memory
// slot `aut`, automaton_product.hpp), its targets and avoid sets are sets of
// product states, and verify and simulate rebuild that product from the
// automaton and the plant sets its propositions name.
#include <sense/export.hpp>
#include <sense/set.hpp>

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sense {

struct SENSE_API Acceptance {
  enum class Goal { stay, reach, visit_each, stay_eventually, parity };

  Goal goal = Goal::stay;
  std::vector<std::pair<std::string, Set>> targets;
  std::vector<std::pair<std::string, Set>> avoid;
  std::optional<std::pair<std::string, Set>> safe;

  struct Automaton {
    std::string formula;  // the LTL formula it was translated from; empty for an HOA file
    std::string hoa;  // the automaton, HOA v1 (as sense writes it)
    std::string reading;  // how its condition is played (automaton_objective.hpp)
    std::vector<std::pair<std::string, Set>> propositions;  // plant sets, in the automaton's AP order
  };
  // A default member initializer: plugins aggregate-initialise the members before it.
  std::optional<Automaton> automaton = std::nullopt;

  // The plant sets pictures show as targets: the targets, or for an automaton
  // specification (whose targets range over its state) the sets its propositions name.
  const std::vector<std::pair<std::string, Set>>& pictured_targets() const {
    return automaton ? automaton->propositions : targets;
  }

  // What it asks of every run, in words ("every run stays allowed and ...").
  std::string property() const;
  // Whether the goal reads the targets (every goal but stay).
  bool has_targets() const noexcept { return goal != Goal::stay; }
};

SENSE_API std::string_view to_string(Acceptance::Goal goal);
// The goal of a name as files write it (also the specification kinds of files
// before acceptance conditions: safety, reach, recurrence, persistence).
// Throws sense::Error for an unknown name.
SENSE_API Acceptance::Goal acceptance_goal_from(std::string_view name);

}  // namespace sense
