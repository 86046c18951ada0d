#pragma once
// Controller: a state-action relation over an NCS model's state (all
// admissible actions), with its domain and, for dynamic controllers, modes
// and their switching sets (DESIGN.md 5).
//
// Mode logic (one step, also followed by verify, simulate and codegen): in
// mode k at state s, if s lies in advance(k) the mode becomes (k+1) mod K;
// then the action is one of pairs(k') at s. A static controller has one mode
// whose advance set is empty (recurrence: its target, back to mode 0).
#include <sense/acceptance.hpp>
#include <sense/archive.hpp>
#include <sense/bdd.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>
#include <sense/ncs_model.hpp>
#include <sense/ncs_structure.hpp>
#include <sense/set.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sense {

// Pairs and advance sets mean something on the controller's domain only: at a
// domain state s the admissible actions are {a : (s, a) ∈ pairs}. Outside the
// domain they may hold anything (synthesis leaves the validity C out of them,
// which keeps them as small as the game's sets); use them with the domain.
struct ControllerMode {
  std::string target;  // the set this mode drives to (empty for static controllers)
  bdd pairs;  // admissible (state, action) pairs (on the domain)
  bdd advance;  // states at which the mode advances to the next one (on the domain)
};

class SENSE_API Controller {
 public:
  std::shared_ptr<const Layout> layout;
  Space state;  // the NCS state (current copies)
  std::size_t input = 0;  // the action slot
  std::vector<ControllerMode> modes;  // at least one
  bdd domain;  // states where the controller is defined (every mode)
  std::string spec;  // the plugin that wrote it, e.g. "generalized_recurrence"
  Acceptance acceptance;  // what every run must satisfy (acceptance.hpp)
  std::string policy;  // determinisation policy; empty: all admissible actions
  // The NCS model's structure: slot roles, closed-loop semantics, rule and
  // delays (ncs_structure.hpp); its state and input are `state` and `input`.
  NcsStructure ncs;
  nlohmann::json provenance;  // plant, rule options, synthesis summary
  // Named sets over x1 for pictures and reports ("obstacles" and the problem's sets).
  std::vector<std::pair<std::string, Set>> sets;
  std::optional<double> tau;

  Space pair_space() const;
  bool deterministic() const noexcept { return !policy.empty(); }
  // The mode used at `state` when the controller is in mode `mode` (after advancing).
  std::size_t effective_mode(const Element& state, std::size_t mode) const;
  // Admissible actions (input-grid indices) at `state` in mode `mode` (after
  // advancing); none outside the domain.
  std::vector<Element> actions(const Element& state, std::size_t mode) const;
  Count domain_size() const;
  bdd pairs_on_domain(std::size_t mode) const { return modes.at(mode).pairs & domain; }
};

SENSE_API Archive controller_archive(const Controller& controller);
// The controller on another layout of the same structure (e.g. the model's,
// read from its own file); throws sense::Error if the structures differ.
SENSE_API Controller rebase(const Controller& controller, std::shared_ptr<const Layout> layout);
SENSE_API Controller controller_from(const Archive& archive);

enum class DeterminizationPolicy { first, last, min, max, random };
SENSE_API DeterminizationPolicy determinization_policy_from(std::string_view name);  // throws sense::Error
SENSE_API std::string_view to_string(DeterminizationPolicy policy);

// One action per state of the domain and mode, chosen by the policy:
//   first / last: the first / last admissible action in index order (the order
//                 `explore` lists them);
//   min / max:    the admissible action of least / greatest Euclidean norm in
//                 user units (ties: the first in index order);
//   random:       uniform among the admissible actions, per state, seeded.
SENSE_API Controller determinize(const Controller& controller, DeterminizationPolicy policy, std::uint64_t seed = 0);

}  // namespace sense
