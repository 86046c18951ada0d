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

  std::size_t input_bits() const noexcept { return state_bits + action_bits + fresh_bits; }
};

// The remote controller of `controller` (on the model's layout: see rebase)
// for `model`; the policy orders the actions among which it picks the first
// that every consistent state admits (random: a seeded fixed order). Throws
// sense::Error when the model declares no execution semantics.
SENSE_API RemoteController make_remote_controller(const Controller& controller, const NcsModel& model,
                                                  DeterminizationPolicy policy, std::uint64_t seed);

}  // namespace sense
