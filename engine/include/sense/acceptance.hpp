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
//                    (co-Büchi, FG target).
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
  enum class Goal { stay, reach, visit_each, stay_eventually };

  Goal goal = Goal::stay;
  std::vector<std::pair<std::string, Set>> targets;
  std::vector<std::pair<std::string, Set>> avoid;
  std::optional<std::pair<std::string, Set>> safe;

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
