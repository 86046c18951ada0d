#pragma once
// A reader of HOA v1, the Hanoi Omega-Automata format
// (https://adl.github.io/hoaf/), into a deterministic, complete OmegaAutomaton.
//
// Read: the header items HOA: v1 (first), States: (optional: the count then
// comes from the body), Start:, AP:, Alias:, Acceptance: (Inf, Fin, their
// negated forms Inf(!m) / Fin(!m), t, f, &, |, parentheses; at most 64 sets),
// acc-name: (checked against Acceptance: for Buchi, co-Buchi, all, none,
// generalized-(co-)Buchi, Rabin and Streett, by its set count for parity,
// otherwise ignored), tool:, name:, properties:, and any header whose name
// starts in lower case (ignored, as HOA allows). The body: State: lines with an
// optional name and acceptance marks, explicit labels (boolean expressions
// over AP numbers and aliases), implicit labels (2^|AP| edges in letter order),
// state labels (HOA's sugar for a label on every outgoing edge), state-based
// and transition-based marks mixed. Comments /* */ (nested) are whitespace.
//
// Refused, each with one line "SOURCE:LINE: what is wrong": several initial
// states, conjunctions of states (alternation), two overlapping edges of a
// state that differ in target or marks (nondeterminism), unknown header items
// starting in upper case, more than OmegaAutomaton::max_propositions
// propositions or its table limit, --ABORT--, a second automaton after --END--.
//
// Changed on the way, keeping the language:
// - Negated marks: Inf(!m) / Fin(!m) become Inf(m') / Fin(m') of a fresh mark
//   m' that exactly the transitions without m carry.
// - Completion: letters on which a state has no edge lead to one added state
//   "sink" (added only when needed) whose self-loop rejects every run that
//   reaches it. The loop carries the smallest set M of the condition's marks
//   (searched in order of size, within a bounded number of candidates) for
//   which seeing exactly M infinitely often is rejecting; when there is none
//   (the condition t, say), a fresh mark k is added, the acceptance becomes
//   acc & Fin(k) and the loop carries k. Runs that never reach the sink see
//   no k, so their acceptance is unchanged.
#include <sense/export.hpp>
#include <sense/omega_automaton.hpp>

#include <filesystem>
#include <string_view>

namespace sense {

// The automaton `text` describes; `source` names the text in messages (a file name).
SENSE_API OmegaAutomaton read_hoa(std::string_view text, std::string_view source);
// The automaton in `file`, read whole if at most 16 MiB.
SENSE_API OmegaAutomaton load_hoa(const std::filesystem::path& file);

}  // namespace sense
