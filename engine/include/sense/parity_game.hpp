#pragma once
// Parity games on the partitioned model: the controller picks an action, the
// environment a successor; a run is won when the greatest priority it sees
// infinitely often is even (max-even). Solved symbolically by Zielonka's
// recursive algorithm on the game's own predecessor, with a memoryless
// strategy: a set of pairs every choice of which wins from the winning states.
//
// Used for the acceptance conditions of automaton specifications that no
// Büchi-family fixed point plays (Inf & Fin mixtures, parity, one-pair Rabin
// and Streett conditions), after their translation into priorities
// (automaton_objective.hpp).
#include <sense/export.hpp>
#include <sense/synthesis.hpp>

#include <vector>

namespace sense {

class Game;

// `priorities[p]`: the states of priority p (a partition of the allowed
// states; states outside `allowed` lose, as do states without an action whose
// successors all stay allowed). The result has one mode, the strategy's pairs.
SENSE_API SynthesisResult solve_parity(const Game& game, const std::vector<bdd>& priorities, const bdd& allowed);

}  // namespace sense
