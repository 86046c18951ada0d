#pragma once
// Degeneralization of an Emerson-Lei automaton into a parity automaton, for
// the conditions the product game cannot play as they are (generalized Rabin
// or Streett: their Zielonka tree branches, so a strategy needs more memory
// than the automaton's states give).
//
// The Zielonka tree of a condition over marks: the root is every mark; the
// children of a node are the largest subsets the condition judges otherwise
// than the node. The Zielonka tree automaton runs on the mark sets of the
// transitions: its states are the tree's leaves; reading a set M at leaf l it
// finds the deepest node n on the path to l that contains M, moves to the
// leftmost leaf below n's next child after the one towards l (round robin; l
// itself when n is l) and emits n's depth. The smallest depth emitted
// infinitely often is the deepest node holding every mark seen infinitely
// often, whose judgement is the run's: a parity condition on depths. The
// product of the automaton with it (a state per automaton state and leaf)
// accepts the same words with the condition "parity max even" over one mark
// per priority, which parity_priorities reads back as a chain.
#include <sense/export.hpp>
#include <sense/omega_automaton.hpp>

namespace sense {

// The automaton's product with its condition's Zielonka tree automaton, over the
// same propositions, initial state (initial, leftmost leaf). sense::Error beyond
// 12 marks or 2^16 product states.
SENSE_API OmegaAutomaton parity_automaton(const OmegaAutomaton& automaton);

}  // namespace sense
