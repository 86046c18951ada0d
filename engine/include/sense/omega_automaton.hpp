#pragma once
// OmegaAutomaton: a deterministic, complete ω-automaton over atomic
// propositions, with transition-based Emerson-Lei acceptance (the model HOA v1
// describes). It is the memory of an LTL or automaton specification: the
// product game reads it letter by letter, a letter being the set of
// propositions that hold at the measured plant state.
//
// Letters are bit masks over the propositions (bit i: proposition i holds), so
// the transition function is a table of states × 2^|AP| entries: a
// specification names a handful of sets, and a table answers a step with one
// load, which is what the product construction and simulate need.
//
// Acceptance conditions are positive: Inf(m) / Fin(m) of marks, t, f, ∧, ∨.
// The HOA reader removes negated marks (Inf(!m)) by adding the complementary
// mark, so nothing downstream sees them.
#include <sense/export.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace sense {

using Letter = std::uint32_t;  // bit i: proposition i holds
using MarkSet = std::uint64_t;  // bit m: the transition carries acceptance mark m

// A positive boolean formula over Inf(m) and Fin(m).
struct SENSE_API AcceptanceCondition {
  enum class Kind { always, never, inf, fin, all_of, any_of };

  Kind kind = Kind::always;
  unsigned mark = 0;  // inf, fin
  std::vector<AcceptanceCondition> operands;  // all_of, any_of (at least two)

  static AcceptanceCondition t() { return {Kind::always, 0, {}}; }
  static AcceptanceCondition f() { return {Kind::never, 0, {}}; }
  static AcceptanceCondition Inf(unsigned m) { return {Kind::inf, m, {}}; }
  static AcceptanceCondition Fin(unsigned m) { return {Kind::fin, m, {}}; }
  // Flattened: nested conjunctions merged, t dropped, f absorbing (and dually).
  static AcceptanceCondition conjunction(std::vector<AcceptanceCondition> operands);
  static AcceptanceCondition disjunction(std::vector<AcceptanceCondition> operands);

  // Whether a run whose transitions seen infinitely often carry, in their
  // union, exactly the marks `infinitely` is accepted.
  bool holds(MarkSet infinitely) const;
  // The marks it reads.
  MarkSet marks() const;
  // In HOA syntax: "Inf(0) & (Fin(1) | Inf(2))", "t", "f".
  std::string to_hoa() const;
};

class SENSE_API OmegaAutomaton {
 public:
  // An automaton of `states` states over `propositions`, every transition to
  // state 0 and unmarked until set; at most max_propositions propositions.
  OmegaAutomaton(std::vector<std::string> propositions, std::size_t states);
  static constexpr std::size_t max_propositions = 16;
  static constexpr std::size_t max_table_entries = std::size_t{1} << 26;

  const std::vector<std::string>& propositions() const noexcept { return propositions_; }
  std::size_t states() const noexcept { return states_; }
  std::size_t letters() const noexcept { return std::size_t{1} << propositions_.size(); }
  std::size_t initial() const noexcept { return initial_; }
  const AcceptanceCondition& acceptance() const noexcept { return acceptance_; }
  unsigned mark_count() const noexcept { return mark_count_; }
  // A state's name (HOA's state label), empty when it has none.
  const std::string& state_name(std::size_t state) const { return names_.at(state); }

  std::size_t next(std::size_t state, Letter letter) const { return next_[index(state, letter)]; }
  MarkSet marks(std::size_t state, Letter letter) const { return marks_[index(state, letter)]; }

  void set_initial(std::size_t state);
  void set_acceptance(AcceptanceCondition condition, unsigned mark_count);
  void set_state_name(std::size_t state, std::string name);
  void set_transition(std::size_t state, Letter letter, std::size_t target, MarkSet marks);
  // Adds a state (every transition to itself, unmarked) and returns it.
  std::size_t add_state(std::string name = {});

  // Whether the lasso word prefix·cycle^ω is accepted (cycle not empty).
  bool accepts(std::span<const Letter> prefix, std::span<const Letter> cycle) const;

  // HOA v1 text (explicit labels, transition-based marks), `name` its name line.
  std::string to_hoa(const std::string& name = {}) const;

 private:
  std::size_t index(std::size_t state, Letter letter) const;
  std::vector<std::string> propositions_;
  std::size_t states_ = 0;
  std::size_t initial_ = 0;
  AcceptanceCondition acceptance_;
  unsigned mark_count_ = 0;
  std::vector<std::string> names_;
  std::vector<std::uint32_t> next_;
  std::vector<MarkSet> marks_;
};

}  // namespace sense
