#pragma once
// GraphSource: a symbolic model seen state by state, for explicit graph
// exports. It gives the successors of one state, the model's exact sizes (for
// the size limit, before anything is enumerated) and how states read as text.
//
// NCS models stay in their partitioned form (DESIGN.md 4.0): the successors of
// a state s are read off G restricted to s (the action and the fresh next
// slots), and the shifted slots are copied explicitly, so no monolithic
// relation is ever built, not even the shift constraint.
#include <sense/controller.hpp>
#include <sense/count.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>
#include <sense/ncs_model.hpp>
#include <sense/set.hpp>

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace sense {

// One component of the state (or input) vector: an axis of a slot, with the
// values it can take as text in user units.
struct GraphComponent {
  std::string name;  // e.g. "x1_0" (slot, then axis when the slot has several)
  std::string domain;  // the value domain's name, e.g. "X_0" ("X_0q" when q is a value)
  std::vector<std::string> values;  // grid values; "q" last for state slots that can be empty
};

// One outgoing transition of a state.
struct Successor {
  Element input;  // input-grid indices
  Element target;  // the successor, over the source's state space
};

// A named set whose membership the exported states carry (targets,
// obstacles...). It ranges over one slot of the state (x for plants, x1 for NCS).
struct GraphSet {
  std::string name;
  Set set;
};

class SENSE_API GraphSource {
 public:
  enum class Kind { plant, ncs, closed_loop };

  // A plant model (kind plant): states x, labels u. `sets` range over {x}.
  static GraphSource plant(const PlantModel& plant, std::vector<GraphSet> sets);
  // An NCS model: `sets` range over {x1} (the lifted "set:NAME" payloads).
  // Raw-code (SENSE compat) models are refused: their states are not grid points.
  static GraphSource ncs(const NcsModel& model, std::vector<GraphSet> sets);
  // How a closed loop treats a dynamic controller's modes.
  enum class Modes {
    merged,  // states are NCS states; their actions those that some mode admits (the union)
    product,  // states are (NCS state, mode): the controller's mode logic (controller.hpp), exact
  };
  // The closed loop of an NCS model and a controller on the model's layout
  // (see rebase): the controller's domain states and, at each, the transitions
  // under the admitted actions. With Modes::product a state is an NCS state and
  // the mode before it (an extra last component, "mode"): in mode k at s the
  // controller advances to k' (= k + 1 mod K where s is in advance(k), else k),
  // acts by pairs(k'), and the successor has mode k'. `sets` range over {x1}.
  static GraphSource closed_loop(const NcsModel& model, const Controller& controller, std::vector<GraphSet> sets,
                                 Modes modes = Modes::merged);

  Kind kind() const noexcept;
  const Space& state_space() const noexcept;
  const std::shared_ptr<const Layout>& layout() const noexcept;

  // The whole model: every state in lexicographic order (of the NCS state,
  // then the mode) and exact counts over valid codes, computed on the BDDs
  // without enumerating anything.
  void for_each_state(const std::function<void(const Element&)>& visit) const;
  Count state_count() const;
  Count transition_count() const;

  // The number of modes a state carries (Modes::product), else 0.
  std::size_t modes() const noexcept;

  // Whether `state` is a state of the model (for plants: in the state set;
  // NCS: a valid state; closed loop: a valid state, in or out of the domain,
  // and an existing mode).
  bool contains(const Element& state) const;
  // The successors of `state` in lexicographic order of (input, fresh slots);
  // none for an element that is not a state of the model. `known_state`: the
  // caller knows it is one (see closed()), which saves checking it.
  std::vector<Successor> successors(const Element& state, bool known_state = false) const;
  // Every successor of a state is a state (NCS models whose rule guarantees it,
  // NcsModel::closed): an exploration from a state need not check its successors.
  bool closed() const noexcept;

  // Text: "10,10" for plants, "10,10/q/1,1/1,1" for NCS states (as explore's
  // --state reads them), "10,10/q/1,1/1,1 mode 1" with modes, "1,1" for inputs.
  std::string state_text(const Element& state) const;
  std::string input_text(const Element& input) const;
  // The state vector's components (flag slots folded into the slot they flag,
  // as q) and the value index of each for a state; and the input's.
  const std::vector<GraphComponent>& state_components() const noexcept;
  const std::vector<GraphComponent>& input_components() const noexcept;
  std::vector<std::uint32_t> state_values(const Element& state) const;
  std::vector<std::uint32_t> input_values(const Element& input) const;

  const std::vector<GraphSet>& sets() const noexcept;
  // Membership of `state` in each of sets(), in order.
  std::vector<bool> memberships(const Element& state) const;

  struct Impl;

 private:
  explicit GraphSource(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

}  // namespace sense
