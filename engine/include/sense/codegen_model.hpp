#pragma once
// CodegenModel: what a code-generation backend needs of a controller
// (DESIGN.md 7), as plain data: how the NCS state is encoded into bits, the
// action's grid, and the determinised controller as boolean functions in a
// shared netlist.
//
// Encoding. The encoded state is the bit vector of the controller's state
// slots in state order (x1..xN, the q flags, u1..uM), axis by axis, each axis
// index LSB first; a q flag is 1 while its slot holds no packet yet (the slot
// itself then holds cell 0). A dynamic controller's K modes follow as
// ceil(log2 K) bits, LSB first: netlist inputs 0 .. state_bits-1 are the
// state, state_bits .. state_bits+mode_bits-1 the mode. Axis indices are the
// engine's quantisation: index(v) = lround((v - first)/eta) for v within half
// a cell of the grid.
//
// Outputs of the netlist, in this order: action bit 0 .. action_bits-1 (the
// action's axis indices, axis by axis, LSB first: the action the controller
// takes in the given mode, the mode input being the mode after advancing),
// "valid" (the state lies in the domain; it does not depend on the mode),
// and for dynamic controllers "advance" (in the given mode at this state the
// mode advances to the next one). Action and advance bits are unspecified
// outside the domain (they are simplified with the domain as a don't-care).
#include <sense/boolean_netlist.hpp>
#include <sense/controller.hpp>
#include <sense/count.hpp>
#include <sense/export.hpp>
#include <sense/set.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace sense {

struct CodegenAxis {
  double first = 0;
  double eta = 1;
  std::uint64_t points = 1;
  int bits = 1;
  std::size_t first_bit = 0;  // of its index in the encoded state (or the action)
};

// One slot of the encoded state.
struct CodegenSlot {
  std::string name;  // the layout's slot name: x1, x2, q2, u1, ...
  std::vector<CodegenAxis> axes;
  bool is_flag = false;  // a q flag (one bit)
  std::optional<std::size_t> flag;  // a slot that may wait: the index of its flag slot
};

// The state as a user gives it: the slots that are not flags, in state order,
// their values flattened axis by axis (value offset), and whether it may wait.
struct CodegenField {
  std::size_t slot = 0;  // index into CodegenModel::slots
  std::size_t first_value = 0;  // offset of its axis 0 among the state values
  bool can_wait = false;
};

class SENSE_API CodegenModel {
 public:
  std::vector<CodegenSlot> slots;  // encoding order
  std::vector<CodegenField> fields;  // the user's view
  std::size_t state_values = 0;  // sum of the fields' axes
  std::size_t state_bits = 0;
  std::size_t modes = 1;
  std::size_t mode_bits = 0;  // 0 for a static controller
  std::vector<std::string> mode_targets;
  std::string action_name;  // the input slot, e.g. "a"
  std::vector<CodegenAxis> action_axes;
  std::size_t action_bits = 0;
  std::uint64_t action_points = 1;  // number of actions (flat indices 0 .. action_points-1)
  BooleanNetlist netlist;
  std::string policy;  // the determinisation, e.g. "first" or "random:7"
  Count domain_states = 0;
  nlohmann::json provenance;  // of the controller (plant, rule, delays...)

  std::size_t input_bits() const noexcept { return state_bits + mode_bits; }
  bool dynamic() const noexcept { return modes > 1; }
  // The netlist inputs for a state (grid indices over the controller's state
  // space, as Set elements) in a mode.
  std::vector<bool> encode(const Element& state, std::size_t mode) const;
  // The flat action index (axis 0 fastest) of an action's axis indices.
  std::uint64_t action_index(const Element& action) const;

  // The controller it was made from (admissible actions) and its
  // determinisation; for test vectors and tables, not for emitting code.
  std::shared_ptr<const Controller> admissible;
  std::shared_ptr<const Controller> deterministic;
};

// Determinises `controller` by the policy (determinize) and builds the model.
// Throws sense::Error for a controller with an empty domain.
SENSE_API CodegenModel make_codegen_model(const Controller& controller, DeterminizationPolicy policy,
                                          std::uint64_t seed);

}  // namespace sense
