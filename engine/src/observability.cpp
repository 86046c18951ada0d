#include <sense/observability.hpp>
#include <sense/set.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>

namespace sense {

std::vector<std::size_t> hidden_branching_slots(const NcsModel& m) {
  if (!m.execution) return {};
  std::vector<std::size_t> hidden;
  for (std::size_t f : m.fresh) {
    if (m.hidden(f)) hidden.push_back(f);
  }
  if (hidden.empty()) return {};
  // The steps counted over the step space without some hidden next slots: a
  // slot branches when keeping it counts more steps than leaving out every
  // hidden slot (each current slot G leaves free multiplies both counts alike).
  auto steps_without = [&](const std::vector<std::size_t>& dropped) {
    Space space;
    Space cube;
    for (const SlotRef& r : m.step_space()) {
      const bool drop = r.copy == Copy::next && std::find(dropped.begin(), dropped.end(), r.slot) != dropped.end();
      (drop ? cube : space).push_back(r);
    }
    return Set(m.layout, space, bdd_exist(m.step, m.layout->cube(cube))).count();
  };
  const Count observed = steps_without(hidden);
  std::vector<std::size_t> out;
  for (std::size_t h : hidden) {
    std::vector<std::size_t> others;
    for (std::size_t o : hidden) {
      if (o != h) others.push_back(o);
    }
    if (steps_without(others) > observed) out.push_back(h);
  }
  return out;
}

std::vector<std::size_t> unread_hidden_slots(const NcsModel& m) {
  std::vector<std::size_t> out;
  if (!m.execution) return out;
  for (std::size_t f : m.fresh) {
    if (!m.hidden(f)) continue;
    const bool shifted = std::any_of(m.shift.begin(), m.shift.end(), [&](const auto& s) { return s.first == f; });
    if (shifted) continue;
    // Unread: the step is its own constraint on the slot's current value (C: a valid code)
    // times a relation of everything else: f = (∃ slot. f) ∧ (∃ rest. f).
    Space rest;
    for (const SlotRef& r : m.step_space()) {
      if (!(r.slot == f && r.copy == Copy::current)) rest.push_back(r);
    }
    const bdd without = bdd_exist(m.step, m.layout->cube({{f, Copy::current}}));
    const bdd own = bdd_exist(m.step, m.layout->cube(rest));
    if ((without & own) == m.step) out.push_back(f);
  }
  return out;
}

std::vector<std::size_t> unobservable_slots(const NcsModel& m) {
  std::vector<std::size_t> out = hidden_branching_slots(m);
  const std::vector<std::size_t> unread = unread_hidden_slots(m);
  std::erase_if(out, [&](std::size_t s) { return std::find(unread.begin(), unread.end(), s) != unread.end(); });
  return out;
}

std::optional<std::string> unobservable_state_warning(const NcsModel& m) {
  const std::vector<std::size_t> slots = unobservable_slots(m);
  if (slots.empty()) return std::nullopt;
  std::vector<std::string> names;
  for (std::size_t s : slots) names.push_back(m.layout->slot(s).name);
  return fmt::format(
      "the controller reads state its remote controller cannot observe: under rule '{}' the next {} {} not "
      "determined by what it received and sent (a nondeterministic abstraction, or unobserved delays). A remote "
      "controller must act on every state consistent with what it saw, which this synthesis does not ensure "
      "(simulate shows whether it holds); rule 'information' synthesizes controllers of what the controller knows",
      m.rule.empty() ? "?" : m.rule, fmt::join(names, ", "), names.size() == 1 ? "is" : "are");
}

}  // namespace sense
