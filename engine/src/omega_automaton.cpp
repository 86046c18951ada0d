#include <sense/error.hpp>
#include <sense/omega_automaton.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <utility>

namespace sense {
namespace {

// Merges operands of the same kind into one list; `unit` is dropped, `zero` absorbs.
AcceptanceCondition flattened(AcceptanceCondition::Kind kind, std::vector<AcceptanceCondition> operands) {
  using Kind = AcceptanceCondition::Kind;
  const Kind unit = kind == Kind::all_of ? Kind::always : Kind::never;
  const Kind zero = kind == Kind::all_of ? Kind::never : Kind::always;
  std::vector<AcceptanceCondition> flat;
  for (auto& operand : operands) {
    if (operand.kind == zero) return {zero, 0, {}};
    if (operand.kind == unit) continue;
    if (operand.kind == kind) {
      for (auto& inner : operand.operands) flat.push_back(std::move(inner));
    } else {
      flat.push_back(std::move(operand));
    }
  }
  if (flat.empty()) return {unit, 0, {}};
  if (flat.size() == 1) return std::move(flat.front());
  return {kind, 0, std::move(flat)};
}

std::string letter_label(Letter letter, std::size_t propositions) {
  if (propositions == 0) return "t";
  std::string out;
  for (std::size_t i = 0; i < propositions; ++i) {
    if (i > 0) out += '&';
    if (!(letter >> i & 1U)) out += '!';
    out += std::to_string(i);
  }
  return out;
}

std::string mark_list(MarkSet marks) {
  if (marks == 0) return {};
  std::string out = " {";
  bool first = true;
  for (unsigned m = 0; m < 64; ++m) {
    if (!(marks >> m & 1U)) continue;
    out += fmt::format("{}{}", first ? "" : " ", m);
    first = false;
  }
  return out + "}";
}

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

AcceptanceCondition AcceptanceCondition::conjunction(std::vector<AcceptanceCondition> operands) {
  return flattened(Kind::all_of, std::move(operands));
}

AcceptanceCondition AcceptanceCondition::disjunction(std::vector<AcceptanceCondition> operands) {
  return flattened(Kind::any_of, std::move(operands));
}

bool AcceptanceCondition::holds(MarkSet infinitely) const {
  switch (kind) {
    case Kind::always: return true;
    case Kind::never: return false;
    case Kind::inf: return (infinitely >> mark & 1U) != 0;
    case Kind::fin: return (infinitely >> mark & 1U) == 0;
    case Kind::all_of:
      return std::all_of(operands.begin(), operands.end(), [&](const auto& o) { return o.holds(infinitely); });
    case Kind::any_of:
      return std::any_of(operands.begin(), operands.end(), [&](const auto& o) { return o.holds(infinitely); });
  }
  return false;
}

MarkSet AcceptanceCondition::marks() const {
  if (kind == Kind::inf || kind == Kind::fin) return MarkSet{1} << mark;
  MarkSet out = 0;
  for (const auto& operand : operands) out |= operand.marks();
  return out;
}

std::string AcceptanceCondition::to_hoa() const {
  switch (kind) {
    case Kind::always: return "t";
    case Kind::never: return "f";
    case Kind::inf: return fmt::format("Inf({})", mark);
    case Kind::fin: return fmt::format("Fin({})", mark);
    case Kind::all_of:
    case Kind::any_of: {
      std::string out;
      for (const auto& operand : operands) {
        if (!out.empty()) out += kind == Kind::all_of ? " & " : " | ";
        const bool group = operand.kind == Kind::all_of || operand.kind == Kind::any_of;
        out += group ? "(" + operand.to_hoa() + ")" : operand.to_hoa();
      }
      return out;
    }
  }
  return "f";
}

OmegaAutomaton::OmegaAutomaton(std::vector<std::string> propositions, std::size_t states)
    : propositions_(std::move(propositions)), states_(states), names_(states) {
  if (propositions_.size() > max_propositions)
    throw Error(fmt::format("an automaton over {} atomic propositions is more than the {} sense supports",
                            propositions_.size(), max_propositions));
  if (states_ == 0) throw Error("an automaton needs at least one state");
  if (states_ > max_table_entries / letters())
    throw Error(fmt::format("an automaton of {} states over {} propositions is too large (at most {} transitions)",
                            states_, propositions_.size(), max_table_entries));
  next_.assign(states_ * letters(), 0);
  marks_.assign(states_ * letters(), 0);
}

std::size_t OmegaAutomaton::index(std::size_t state, Letter letter) const {
  if (state >= states_ || letter >= letters())
    throw Error(fmt::format("automaton transition ({}, {}) out of range", state, letter), ErrorCategory::internal);
  return state * letters() + letter;
}

void OmegaAutomaton::set_initial(std::size_t state) {
  if (state >= states_) throw Error(fmt::format("initial state {} is no state", state), ErrorCategory::internal);
  initial_ = state;
}

void OmegaAutomaton::set_acceptance(AcceptanceCondition condition, unsigned mark_count) {
  if (mark_count > 64) throw Error(fmt::format("{} acceptance sets are more than the 64 sense supports", mark_count));
  if (mark_count < 64 && condition.marks() >> mark_count != 0)  // no shift by 64
    throw Error("the acceptance condition reads a mark beyond its sets", ErrorCategory::internal);
  acceptance_ = std::move(condition);
  mark_count_ = mark_count;
}

void OmegaAutomaton::set_state_name(std::size_t state, std::string name) { names_.at(state) = std::move(name); }

void OmegaAutomaton::set_transition(std::size_t state, Letter letter, std::size_t target, MarkSet marks) {
  if (target >= states_)
    throw Error(fmt::format("transition to state {}: no such state", target), ErrorCategory::internal);
  next_[index(state, letter)] = static_cast<std::uint32_t>(target);
  marks_[index(state, letter)] = marks;
}

std::size_t OmegaAutomaton::add_state(std::string name) {
  if (states_ + 1 > max_table_entries / letters())
    throw Error(fmt::format("an automaton of more than {} transitions is too large", max_table_entries));
  const std::size_t added = states_++;
  names_.push_back(std::move(name));
  for (std::size_t l = 0; l < letters(); ++l) {
    next_.push_back(static_cast<std::uint32_t>(added));
    marks_.push_back(0);
  }
  return added;
}

bool OmegaAutomaton::accepts(std::span<const Letter> prefix, std::span<const Letter> cycle) const {
  if (cycle.empty()) throw Error("a lasso word needs a cycle", ErrorCategory::internal);
  std::size_t q = initial_;
  for (Letter l : prefix) q = next(q, l);
  // Run the cycle until the state at its start repeats; the marks from that
  // first visit on are those seen infinitely often.
  std::map<std::size_t, std::size_t> seen;  // state at a cycle's start -> its round
  std::vector<MarkSet> round_marks;
  while (!seen.contains(q)) {
    seen.emplace(q, round_marks.size());
    MarkSet marks = 0;
    for (Letter l : cycle) {
      marks |= this->marks(q, l);
      q = next(q, l);
    }
    round_marks.push_back(marks);
  }
  MarkSet infinitely = 0;
  for (std::size_t r = seen.at(q); r < round_marks.size(); ++r) infinitely |= round_marks[r];
  return acceptance_.holds(infinitely);
}

std::string OmegaAutomaton::to_hoa(const std::string& name) const {
  std::string out = "HOA: v1\n";
  if (!name.empty()) out += "name: " + quoted(name) + "\n";
  out += fmt::format("States: {}\nStart: {}\nAP: {}", states_, initial_, propositions_.size());
  for (const auto& p : propositions_) out += " " + quoted(p);
  out += fmt::format("\nAcceptance: {} {}\n", mark_count_, acceptance_.to_hoa());
  out += "properties: trans-labels explicit-labels trans-acc deterministic complete\n--BODY--\n";
  for (std::size_t q = 0; q < states_; ++q) {
    out += fmt::format("State: {}", q);
    if (!names_[q].empty()) out += " " + quoted(names_[q]);
    out += "\n";
    // One edge per (target, marks), its label the letters that take it.
    std::map<std::pair<std::size_t, MarkSet>, std::vector<Letter>> edges;
    for (Letter l = 0; l < letters(); ++l) edges[{next(q, l), marks(q, l)}].push_back(l);
    for (const auto& [edge, group] : edges) {
      std::string label;
      if (group.size() == letters()) {
        label = "t";
      } else {
        for (Letter l : group) label += (label.empty() ? "" : " | ") + letter_label(l, propositions_.size());
      }
      out += fmt::format("[{}] {}{}\n", label, edge.first, mark_list(edge.second));
    }
  }
  return out + "--END--\n";
}

}  // namespace sense
