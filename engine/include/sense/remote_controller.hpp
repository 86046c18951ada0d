#pragma once
// RemoteController: what a code generator needs to emit the complete remote
// controller of an NCS model (DESIGN.md 4.3, docs/codegen.md): the step
// function a deployment calls once per sampling instant with the packets it
// received. It keeps the actions it sent, tracks the NCS states consistent
// with what it has seen (the model's successors under the action it sent, met
// with each observation the rule declares: the belief simulate keeps) and
// answers an action admissible in every one of them, following the modes of a
// dynamic controller where all of them agree.
//
// Plain data, no BuDDy: the slots and their bits (the encoding of
// CodegenModel), the observations, the initial values, the shift, and one
// netlist of the admissible pairs and switching sets of each mode, the domain
// and the model's step G (and C when the model is not closed).
#include <sense/boolean_netlist.hpp>
#include <sense/codegen_model.hpp>
#include <sense/controller.hpp>
#include <sense/delay_bounds.hpp>
#include <sense/export.hpp>
#include <sense/ncs_model.hpp>
#include <sense/ncs_structure.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sense {

struct RemoteSlot {
  std::string name;
  std::vector<CodegenAxis> axes;  // first_bit: in the encoded state
};

struct RemoteObservation {
  Observation::Kind kind = Observation::Kind::measurement;
  std::size_t slot = 0;  // index into RemoteController::slots
  int age = 0;
  std::optional<std::size_t> flag;  // measurement: the slot's packet flag
};

// How a generated remote controller tracks the NCS states consistent with what it saw.
enum class RemoteTracking {
  belief_set,  // a set of states, enumerated each step (c, cpp)
  one_state,  // one state, each hidden bit deduced from the last (the HDL entities)
};

struct RemoteInitial {
  InitialValue::Kind kind = InitialValue::Kind::any;
  std::vector<std::uint64_t> code;
};

class SENSE_API RemoteController {
 public:
  std::vector<RemoteSlot> slots;  // the encoded state, in state order
  std::size_t state_bits = 0;
  std::vector<CodegenAxis> action_axes;  // first_bit: among the action bits
  std::size_t action_bits = 0;
  std::uint64_t action_points = 1;
  std::size_t modes = 1;
  std::size_t plant_slot = 0;  // the slot whose grid measurements are quantised on (and x0)
  ExecutionSemantics semantics;  // slots of its observations as indices into `slots`
  DelayBounds delays;
  std::vector<RemoteObservation> observations;
  std::vector<RemoteInitial> initial;  // per slot
  // Each step: target := source slot (none: the action sent), and every fresh
  // slot takes the next values G allows.
  struct Shift {
    std::optional<std::size_t> source;
    std::size_t target = 0;
  };
  std::vector<Shift> shift;
  struct Fresh {
    std::size_t slot = 0;
    std::size_t first_bit = 0;  // among the fresh inputs (after the state and action bits)
    bool measured = false;  // a measurement observation reports it
  };
  std::vector<Fresh> fresh;
  std::size_t fresh_bits = 0;
  bool closed = false;  // successors of valid states are valid: C is not evaluated

  // Inputs: state bits 0..state_bits-1, then the action's bits, then the fresh slots' next bits.
  BooleanNetlist netlist;
  std::vector<BooleanNetlist::Ref> pairs, advance;  // per mode: (state, action) admissible; state advances
  BooleanNetlist::Ref domain = BooleanNetlist::zero, step = BooleanNetlist::zero,
                      valid = BooleanNetlist::one;  // valid: C
  std::vector<std::uint64_t> action_order;  // flat action indices, in the order the policy prefers them
  int oldest_action = 1;  // the oldest sent action an observation reads (steps)

  // One-state tracking (RemoteTracking::one_state). A model whose belief is always one state
  // (no hidden slot along which a step branches, every initial value fixed) has, for each
  // fresh bit i, "can be 1" = ∃ F. G ∧ f'_i and "can be 0" = ∃ F. G ∧ ¬f'_i: for a bit of a
  // measured slot F is every fresh slot (a function of the state and the action: it stands in
  // for a missing measurement), for a bit of a hidden slot F is the hidden fresh slots (the
  // measured slots' next values are inputs too). Where exactly one holds, the bit is known.
  // `tracking` holds them and G and C over the same inputs as `netlist` (its own table, so
  // the belief-set runtimes do not carry them). Otherwise why not.
  std::optional<std::string> not_one_state;
  BooleanNetlist tracking;
  std::vector<BooleanNetlist::Ref> can_be_one, can_be_zero;  // per fresh bit
  BooleanNetlist::Ref tracking_step = BooleanNetlist::zero, tracking_valid = BooleanNetlist::one;

  std::size_t input_bits() const noexcept { return state_bits + action_bits + fresh_bits; }
};

// The remote controller of `controller` (on the model's layout: see rebase)
// for `model`; the policy orders the actions among which it picks the first
// that every consistent state admits (random: a seeded fixed order). With
// RemoteTracking::one_state it also decides whether the belief is always one
// state and, if so, builds `tracking`. Throws sense::Error when the model
// declares no execution semantics.
SENSE_API RemoteController make_remote_controller(const Controller& controller, const NcsModel& model,
                                                  DeterminizationPolicy policy, std::uint64_t seed,
                                                  RemoteTracking tracking = RemoteTracking::belief_set);

}  // namespace sense
