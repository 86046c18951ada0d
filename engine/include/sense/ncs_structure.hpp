#pragma once
// NcsStructure: everything about an NCS model but its BDDs, typed (DESIGN.md
// 4.3). A rule declares what each slot of its state stands for (its role), the
// model's initial states, and how its closed loop runs: the network it covers
// and what the remote controller observes of the state each step. The stages
// after synthesis (simulate, explore, coverage, codegen) read this and nothing
// else, so a rule that declares no execution semantics is refused by the stages
// that need them, never run with another rule's network.
//
// The host (the expand stage) records the rule's name, version and the delays
// it was asked for; a rule fills in the rest. The structure travels in the
// metadata of ncs and controller files ("ncs", to_json) and is validated when
// read: a description that disagrees with the file's layout makes the file
// "corrupted".
#include <sense/delay_bounds.hpp>
#include <sense/export.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sense {

class Layout;

// What a slot of the NCS state stands for.
enum class SlotRole {
  plant_state,  // a plant state, `age` samples old (x_i of the prolonged family: age i-1)
  packet_flag,  // 1 while slot `flagged` holds no packet yet ("q"); that slot then holds cell 0
  sent_action,  // the action the controller sent `age` steps ago (u_i: age i)
  delay_code,  // the delay a buffered packet suffered (time-varying delays)
  loss_counter,  // consecutive lost packets (counted, or left before the bound)
  held_input,  // the input the actuator holds
  memory,  // a rule's or specification's memory (an automaton state, a phase)
  other,
};
enum class Channel { none, sensor, actuator };

SENSE_API std::string_view to_string(SlotRole role);
SENSE_API std::string_view to_string(Channel channel);

// The slot's value in the model's initial states (NcsModel::initial).
struct InitialValue {
  enum class Kind {
    plant_state,  // the initial plant state x0 (a plant_state slot)
    initial_input,  // the initial input u0 (a slot on the input grid)
    code,  // these grid indices, one per axis
    any,  // every value C allows
  } kind = Kind::any;
  std::vector<std::uint64_t> code;
};

struct SlotDeclaration {
  std::size_t slot = 0;
  SlotRole role = SlotRole::other;
  int age = 0;  // plant_state, sent_action: how old (see SlotRole)
  std::optional<std::size_t> flagged;  // packet_flag: the slot it flags
  Channel channel = Channel::none;  // delay_code, loss_counter: the channel it belongs to
  InitialValue initial;
};

// What the remote controller knows of one slot at each step. A slot no
// observation names is hidden: the controller tracks the set of NCS states
// consistent with what it has seen (simulate, and codegen's step function).
struct Observation {
  enum class Kind {
    measurement,  // the cell of a measurement: the one `age` samples old (MeasurementUse::fixed_age),
    // or the newest the controller holds (freshest); its packet flag, if any, is
    // observed with it (set while there is none yet)
    measurement_age,  // the age of the newest measurement it uses (freshest: the newest it holds; fixed_age: the
    // newest at least `age` samples old), as the code age - `age`
    sent_action,  // the action the controller sent `age` steps ago (u0 before the first)
    applied_action,  // the action the actuator applied `age` steps ago, acknowledged by the sensor
  } kind = Kind::measurement;
  std::size_t slot = 0;
  int age = 0;
};

// How the model's closed loop runs: the network the model covers (its delay
// bounds are the model's; docs/rules.md gives their physical meaning) and what
// the controller observes.
struct ExecutionSemantics {
  enum class MeasurementUse {
    fixed_age,  // the controller buffers each measurement until it is sc_max - 1 samples old
    freshest,  // the controller uses the newest measurement it has received
  } measurement = MeasurementUse::fixed_age;
  int sensor_losses = 0;  // consecutive lost measurements the model covers
  int actuator_losses = 0;  // consecutive lost actions the model covers (the actuator holds its input)
  bool acknowledgements = false;  // measurement packets carry the action the actuator applied
  std::vector<Observation> observations;
};

class SENSE_API NcsStructure {
 public:
  // The relation's shape (DESIGN.md 4.0, NcsModel).
  std::vector<std::size_t> state;  // slots of the NCS state, in layout order
  std::size_t input = 0;  // the action (the relation's label)
  std::vector<std::size_t> fresh;  // slots whose next copy G constrains
  std::vector<std::pair<std::size_t, std::size_t>> shift;  // (source slot, target slot): target' := source
  // The plant_state slot where plant sets are lifted (specifications and
  // pictures): x1, the current plant state, for the prolonged family.
  std::size_t plant_state = 0;
  bool raw_codes = false;  // count over all codes, not only grid points (SENSE compat)
  // Every successor of a valid state is valid (C(s) ∧ G ∧ σ implies C(s')):
  // synthesis and verify may then leave history slots out.
  bool closed = false;

  std::vector<SlotDeclaration> slots;  // one per state slot, in any order
  std::optional<ExecutionSemantics> execution;  // none: the model cannot be simulated or run

  // Recorded by the host after expansion; rules leave them alone.
  std::string rule;  // the rule plugin's name
  std::string rule_version;
  DelayBounds delays;

  // The declaration of a state slot; throws sense::Error(internal) for another slot.
  const SlotDeclaration& declaration(std::size_t slot) const;
  // The slots of a role, youngest first (by age, then layout order).
  std::vector<std::size_t> slots_with(SlotRole role) const;
  std::vector<std::size_t> plant_slots() const { return slots_with(SlotRole::plant_state); }
  std::vector<std::size_t> action_slots() const { return slots_with(SlotRole::sent_action); }
  // The packet flag of a slot, if it has one.
  std::optional<std::size_t> flag_of(std::size_t slot) const;
  bool hidden(std::size_t slot) const;  // no observation names it (or no execution semantics)

  // Throws sense::Error describing the first inconsistency with the layout
  // (slots that do not exist or are no state slot, a state slot without its
  // declaration or with two, roles on the wrong grid, observations of the wrong
  // kind of slot, initial codes off the grid).
  void validate(const Layout& layout) const;

  nlohmann::json to_json(const Layout& layout) const;
  // Reads the "ncs" description of a file (this version's, or the slot lists of
  // earlier files) and validates it; throws sense::Error.
  // `recorded`: the delays of the file's metadata (earlier files keep ranges in the description).
  static NcsStructure from_json(const nlohmann::json& j, const Layout& layout,
                                const std::optional<DelayBounds>& recorded, std::string rule);
};

}  // namespace sense
