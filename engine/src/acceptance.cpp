#include <sense/acceptance.hpp>
#include <sense/error.hpp>

#include <fmt/format.h>

#include <array>

namespace sense {
namespace {

// Names as files write them; the one place that maps them.
constexpr std::array<std::pair<Acceptance::Goal, std::string_view>, 5> goal_names{{
    {Acceptance::Goal::stay, "stay"},
    {Acceptance::Goal::reach, "reach"},
    {Acceptance::Goal::visit_each, "visit_each"},
    {Acceptance::Goal::stay_eventually, "stay_eventually"},
    {Acceptance::Goal::parity, "parity"},
}};
// The specification kinds controller files wrote before acceptance conditions.
constexpr std::array<std::pair<Acceptance::Goal, std::string_view>, 4> earlier_names{{
    {Acceptance::Goal::stay, "safety"},
    {Acceptance::Goal::reach, "reach"},
    {Acceptance::Goal::visit_each, "recurrence"},
    {Acceptance::Goal::stay_eventually, "persistence"},
}};

}  // namespace

std::string_view to_string(Acceptance::Goal goal) {
  for (const auto& [g, name] : goal_names) {
    if (g == goal) return name;
  }
  return "unknown";
}

Acceptance::Goal acceptance_goal_from(std::string_view name) {
  for (const auto& [g, n] : goal_names) {
    if (n == name) return g;
  }
  for (const auto& [g, n] : earlier_names) {
    if (n == name) return g;
  }
  throw Error(fmt::format("unknown acceptance goal '{}' (stay, reach, visit_each, stay_eventually, parity)", name));
}

std::string Acceptance::property() const {
  if (automaton) {
    const std::string what = automaton->formula.empty() ? std::string("the specification automaton")
                                                        : fmt::format("'{}'", automaton->formula);
    return fmt::format("every run satisfies {} ({})", what, automaton->reading);
  }
  switch (goal) {
    case Goal::stay: return "every run stays allowed";
    case Goal::reach: return "every run reaches the target, allowed until then";
    case Goal::visit_each:
      return fmt::format("every run stays allowed and visits each of its {} target(s) infinitely often",
                         targets.size());
    case Goal::stay_eventually: return "every run stays allowed and eventually in the target forever";
    case Goal::parity: return "every run stays allowed and the greatest priority it visits infinitely often is even";
  }
  return "unknown";
}

}  // namespace sense
