#pragma once
// The product of an NCS model with a deterministic ω-automaton (an LTL or
// automaton specification, docs/specs.md "LTL and automata").
//
// The automaton state becomes one more slot of the model, `aut` (role
// memory), placed above every other variable: a set of product states is then
// one BDD per automaton state below a few top nodes, and the BDDs of the
// model keep their order. The automaton reads the label of the measured plant
// state, the model's plant_state slot x:
//   aut' = δ(aut, L(x)),  L(x) = {p : x ∈ S_p},
// so a step from (s, q) takes the automaton transition (q, L(s.x)); its
// acceptance marks are a function of the product state, and the game on the
// product needs nothing but the model's own predecessor. The slot starts at
// the automaton's initial state. The remote controller does not observe it:
// like any hidden slot it follows from what the controller has seen
// (ncs_structure.hpp), which is exact whenever x is observed.
#include <sense/controller.hpp>
#include <sense/export.hpp>
#include <sense/ncs_model.hpp>
#include <sense/omega_automaton.hpp>
#include <sense/set.hpp>

#include <string>
#include <utility>
#include <vector>

namespace sense {

class Context;

struct AutomatonProduct {
  NcsModel model;  // slot `memory` added; every other slot one index further
  std::size_t memory = 0;
  // Per acceptance mark: the product states whose next automaton transition carries it.
  std::vector<bdd> marks;
  // The product states in automaton state q (over the memory slot).
  std::vector<bdd> in_state;
};

// The name of the memory slot.
inline constexpr const char* automaton_slot_name = "aut";

// `propositions`: one plant set per proposition of the automaton, in its AP
// order (named; any layout with the plant's grid, on one slot). Throws
// sense::Error when the model has a slot of the memory's name already or the
// sets lie on another grid.
SENSE_API AutomatonProduct automaton_product(const NcsModel& model, const OmegaAutomaton& automaton,
                                             const std::vector<std::pair<std::string, Set>>& propositions,
                                             Context& context);

// A controller and the model it runs on: `model` itself, or, for a controller
// of an automaton specification, the product of `model` with the automaton
// the controller carries (rebuilt, so verify and simulate check the file's
// automaton, not synthesis's product); the controller moved onto that
// model's layout. Throws sense::Error when it was not made for the model.
struct ControlledModel {
  NcsModel model;
  Controller controller;
};
SENSE_API ControlledModel controlled_model(const Controller& controller, const NcsModel& model, Context& context);

}  // namespace sense
