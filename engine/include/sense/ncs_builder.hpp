#pragma once
// Building blocks for construction rules of the prolonged family (DESIGN.md
// 4.1, 4.2): the NCS layout, the plant step on the current plant state, the
// coherent-chain and channel-initialisation constraints. Rules compose them;
// they live in the engine so that rules never depend on each other.
#include <sense/export.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/options.hpp>

namespace sense {

class Context;

struct NcsLayoutSpec {
  std::size_t state_slots = 1;  // N
  std::size_t input_slots = 1;  // M
  bool flag_current_state = false;  // q1 too (SENSE compat); otherwise q2..qN
  std::uint64_t sc_delay_values = 1;  // > 1: delay slots Ñ1..ÑN with this many values
  std::uint64_t ca_delay_values = 1;  // > 1: delay slots N̂1..N̂M
  // Each input axis right after the same state axis (x1..xN bits of axis i, then
  // a, u1..uM of axis i) instead of all inputs below all states.
  bool interleave_inputs = false;
  // The state axes in this order (a permutation; empty: 0, 1, ...), e.g. 0,2,1,3 for
  // two planar robots so that their x and y axes, which collision sets compare, are adjacent.
  std::vector<std::size_t> state_axis_order;
};

// The `order` option both built-in rules take: "inputs-below" or "interleaved".
SENSE_API OptionSpec order_option();
SENSE_API bool interleaved_order(const Options& options, const char* rule);
// The `axis_order` option both built-in rules take: "" or a permutation "0,2,1,3" of the state axes.
SENSE_API OptionSpec axis_order_option();
SENSE_API std::vector<std::size_t> state_axis_order(const Options& options, const char* rule, std::size_t dimension);

// Rules of the prolonged family hold the applied action in a slot, so an action acts one
// period after it is sent at the earliest: refuses actuator bounds of 0 (rule `information`
// models them: the action applied in the period it is sent), naming the rule.
SENSE_API void require_actuator_delay(const DelayBounds& delays, const char* rule);

// The layout, the slot bookkeeping (state, input, fresh, shift) and the slot
// roles (x_i plant states, q_i their packet flags, u_i sent actions, delay
// codes; ncs_structure.hpp) of an NCS model; C and G are left true, and no
// execution semantics is declared (prolonged_execution declares the usual one). Order (top to bottom): x1..xN interleaved
// bit by bit with their next copies, the q flags, the delay slots, then the
// action a interleaved with u1..uM (or, with interleave_inputs, the input
// axes after the state axes of the same index).
SENSE_API NcsModel ncs_skeleton(const PlantModel& plant, const NcsLayoutSpec& spec, Context& context);

// The closed loop of the prolonged family (DESIGN.md 4.1, docs/rules.md): the
// controller buffers each measurement until it is N-1 samples old and observes
// x_N (its flag q_N while there is none yet) and the actions u1..uM it sent; the
// other slots are hidden (it tracks the states consistent with what it saw).
SENSE_API void prolonged_execution(NcsModel& m);
// The packet flags, in the order of the slots they flag (youngest first).
SENSE_API std::vector<std::size_t> flag_slots(const NcsModel& m);

// F(x1, u, x1') with the plant's input read from slot `u`.
SENSE_API bdd plant_step(const NcsModel& m, const PlantModel& plant, std::size_t u);
// G as models keep it: `g` with valid codes on the action and the fresh next
// slots only. The current slots' codes are C's business; conjoining them here
// as well would multiply G by every other slot's code check (Inver (4,2):
// 4.35 M nodes and 30 s instead of 0.8 M nodes).
SENSE_API bdd step_relation(const NcsModel& m, const bdd& g);
// Exact counts of a prolonged-family model as sums over chains of the explicit
// plant graph (DESIGN.md 4.0), into m.transition_count and m.state_count:
// |R| = |U|^(M-1) Σ_k a_k W_k · state_factor · fresh_factor and |C| = |U|^M
// Σ_k S_k · state_factor, where W_k = 1ᵀA^(k-1)deg, S_k = 1ᵀA^(k-1)1_S, a_k
// the actions allowed while k state slots are filled (1 while the action is
// frozen), state_factor the codes of current slots C leaves free (delay
// slots) and fresh_factor those of fresh slots G leaves free. Leaves the
// counts unset (symbolic counting) without a plant graph or beyond 2^128.
SENSE_API void count_by_chains(NcsModel& m, const PlantModel& plant, bool frozen_action, const Count& state_factor = 1,
                               const Count& fresh_factor = 1);
// π(F)(x_{i+1} -> x_i): some input leads from the older to the newer state (i is 0-based).
SENSE_API bdd chain_link(const NcsModel& m, const PlantModel& plant, std::size_t i);
// x1 lies in the plant's state set (obstacle cells are no states).
SENSE_API bdd in_state_set(const NcsModel& m, const PlantModel& plant);
// [q flag set] for flag k of flag_slots(m).
SENSE_API bdd flag(const NcsModel& m, std::size_t k);
// C of the prolonged family, in parts: [x1 a plant state, flags a suffix, a
// flagged slot in cell 0, valid codes], then one chain link per older slot,
// ¬q(i+1) -> π(F)(x(i+1) -> xi).
SENSE_API std::vector<bdd> chain_valid_parts(const NcsModel& m, const PlantModel& plant);
// [x slot = cell 0] (all index bits zero).
SENSE_API bdd cell_zero(const NcsModel& m, SlotRef x);

}  // namespace sense
