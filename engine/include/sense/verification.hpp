#pragma once
// verify: checks that a controller enforces its specification on an NCS
// model, independently of the synthesis code (no controllable predecessor):
// forward reachability of the closed loop with plain image computations on
// the model's partitioned relation (C, G and the renaming σ; never the
// monolithic BDD), then the specification's condition on the reachable product of
// states and modes. A failure comes with a counterexample path (a lasso for
// liveness).
//
// The closed loop starts in every state of the domain and every mode; its
// step follows the mode logic of controller.hpp. Conditions:
//   every reachable product state has an action, every action a successor;
//   safety, persistence, recurrence: every reachable state is allowed
//     (in C and the safe set, outside the avoid sets);
//   reach: every path reaches the target, allowed until then;
//   persistence: no reachable cycle through a state outside the target;
//   recurrence: for each target, no reachable cycle that avoids it.
#include <sense/controller.hpp>
#include <sense/export.hpp>
#include <sense/ncs_model.hpp>
#include <sense/set.hpp>

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace sense {

struct ClosedLoopStep {
  Element state;  // over the model's state space
  std::size_t mode = 0;  // the mode before advancing at this state
  std::optional<Element> action;  // the action taken (absent at the last step)
};

struct VerificationReport {
  bool passed = false;
  std::string property;  // what was checked, in words
  std::string failure;  // empty when passed
  std::vector<ClosedLoopStep> path;  // counterexample from a domain state
  std::optional<std::size_t> cycle_start;  // the path's last step returns to path[*cycle_start]
  Count reachable;  // reachable product states (state, mode)
  std::vector<std::string> history;  // history slots left out of `reachable` (closed models)
  std::size_t iterations = 0;  // forward image steps
  double seconds = 0;
};

SENSE_API VerificationReport verify_controller(const Controller& controller, const NcsModel& model);

}  // namespace sense
