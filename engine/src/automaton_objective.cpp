#include <sense/automaton_objective.hpp>
#include <sense/error.hpp>
#include <sense/game.hpp>
#include <sense/parity_game.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <optional>

namespace sense {
namespace {

enum class Sink { none, rejecting, accepting };

// States every letter keeps, with the same marks on every letter: the
// condition decides them once and for all.
std::vector<Sink> sinks_of(const OmegaAutomaton& a) {
  std::vector<Sink> out(a.states(), Sink::none);
  for (std::size_t q = 0; q < a.states(); ++q) {
    bool absorbing = true;
    for (Letter l = 0; l < a.letters() && absorbing; ++l)
      absorbing = a.next(q, l) == q && a.marks(q, l) == a.marks(q, 0);
    if (absorbing) out[q] = a.acceptance().holds(a.marks(q, 0)) ? Sink::accepting : Sink::rejecting;
  }
  return out;
}

// The condition with the marks that only rejecting sinks carry taken out
// (those states are never allowed): Inf of them false, Fin of them true.
AcceptanceCondition without(const AcceptanceCondition& c, MarkSet gone) {
  using Kind = AcceptanceCondition::Kind;
  switch (c.kind) {
    case Kind::inf: return (gone >> c.mark & 1U) != 0 ? AcceptanceCondition::f() : c;
    case Kind::fin: return (gone >> c.mark & 1U) != 0 ? AcceptanceCondition::t() : c;
    case Kind::all_of:
    case Kind::any_of: {
      std::vector<AcceptanceCondition> operands;
      for (const auto& o : c.operands) operands.push_back(without(o, gone));
      return c.kind == Kind::all_of ? AcceptanceCondition::conjunction(std::move(operands))
                                    : AcceptanceCondition::disjunction(std::move(operands));
    }
    default: return c;
  }
}

// The marks of a conjunction of Inf (or of Fin) terms, or nothing.
std::optional<std::vector<unsigned>> conjoined(const AcceptanceCondition& c, AcceptanceCondition::Kind term) {
  if (c.kind == term) return std::vector<unsigned>{c.mark};
  if (c.kind != AcceptanceCondition::Kind::all_of) return std::nullopt;
  std::vector<unsigned> marks;
  for (const auto& o : c.operands) {
    if (o.kind != term) return std::nullopt;
    marks.push_back(o.mark);
  }
  return marks;
}

// The condition as the product plays it: the sinks, the marks carried outside rejecting sinks
// (live) and outside any sink, and the condition without the marks only rejecting sinks carry.
struct Reading {
  std::vector<Sink> sinks;
  MarkSet live = 0, outside_accepting = 0;
  AcceptanceCondition condition;
};

Reading read(const OmegaAutomaton& a) {
  Reading r{sinks_of(a), 0, 0, {}};
  for (std::size_t q = 0; q < a.states(); ++q) {
    for (Letter l = 0; l < a.letters(); ++l) {
      if (r.sinks[q] != Sink::rejecting) r.live |= a.marks(q, l);
      if (r.sinks[q] == Sink::none) r.outside_accepting |= a.marks(q, l);
    }
  }
  const MarkSet all = a.mark_count() >= 64 ? ~MarkSet{0} : (MarkSet{1} << a.mark_count()) - 1;
  r.condition = without(a.acceptance(), all & ~r.live);
  return r;
}

// The mark combinations transitions carry outside the rejecting sinks.
std::vector<MarkSet> live_combinations(const OmegaAutomaton& a, const Reading& r) {
  std::vector<MarkSet> combos;
  for (std::size_t q = 0; q < a.states(); ++q) {
    if (r.sinks[q] == Sink::rejecting) continue;
    for (Letter l = 0; l < a.letters(); ++l) {
      const MarkSet m = a.marks(q, l) & r.live;
      if (std::find(combos.begin(), combos.end(), m) == combos.end()) combos.push_back(m);
    }
  }
  return combos;
}

// Safety, no run, reach, (generalized) Büchi, co-Büchi: the fixed points other than parity.
bool plays_as_fixed_point(const Reading& r) {
  using Kind = AcceptanceCondition::Kind;
  const AcceptanceCondition& c = r.condition;
  return c.kind == Kind::always || c.kind == Kind::never || conjoined(c, Kind::inf) || conjoined(c, Kind::fin);
}

}  // namespace

// Read off its Zielonka tree over them when that tree is a chain (a parity
// condition in disguise: Inf & Fin, one Rabin or Streett pair, parity itself).
// A node is a set of combinations; its child the largest subset the condition
// judges otherwise. A set of combinations seen infinitely often is judged as
// the deepest node that holds it all, so the priority of a combination falls
// with the depth of its deepest node. Nothing when a node has two children
// (memory needed: a generalized condition) or there are too many combinations.
std::optional<std::vector<unsigned>> parity_priorities(const AcceptanceCondition& c,
                                                       const std::vector<MarkSet>& combos) {
  const std::size_t n = combos.size();
  if (n == 0 || n > 12) return std::nullopt;
  const auto accepted = [&](std::uint32_t subset) {
    MarkSet seen = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if ((subset >> i & 1U) != 0) seen |= combos[i];
    }
    return c.holds(seen);
  };
  std::vector<std::size_t> depth(n, 0);
  std::vector<bool> node_accepts;
  std::uint32_t node = (std::uint32_t{1} << n) - 1;
  for (;;) {
    node_accepts.push_back(accepted(node));
    std::vector<std::uint32_t> other;  // nonempty proper subsets judged otherwise
    for (std::uint32_t sub = (node - 1) & node; sub != 0; sub = (sub - 1) & node) {
      if (accepted(sub) != node_accepts.back()) other.push_back(sub);
    }
    std::vector<std::uint32_t> maximal;
    for (std::uint32_t x : other) {
      const bool inside =
          std::any_of(other.begin(), other.end(), [&](std::uint32_t y) { return y != x && (x & y) == x; });
      if (!inside) maximal.push_back(x);
    }
    if (maximal.empty()) break;
    if (maximal.size() > 1) return std::nullopt;
    node = maximal.front();
    for (std::size_t i = 0; i < n; ++i) {
      if ((node >> i & 1U) != 0) depth[i] = node_accepts.size();
    }
  }
  const std::size_t deepest = node_accepts.size() - 1;
  // Depth k gets deepest - k + e, even exactly where its node accepts (acceptance alternates down the chain).
  const std::size_t e = ((deepest % 2 == 0) == node_accepts.front()) ? 0 : 1;
  std::vector<unsigned> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<unsigned>(deepest - depth[i] + e);
  return out;
}

bool plays_directly(const OmegaAutomaton& a) {
  const Reading r = read(a);
  return plays_as_fixed_point(r) || parity_priorities(r.condition, live_combinations(a, r)).has_value();
}

AutomatonObjective automaton_objective(const OmegaAutomaton& a, const AutomatonProduct& product) {
  const Reading reading = read(a);
  const std::vector<Sink>& sinks = reading.sinks;
  const MarkSet live = reading.live, outside_accepting = reading.outside_accepting;
  AutomatonObjective out;
  bdd accepting = bddfalse;
  for (std::size_t q = 0; q < a.states(); ++q) {
    if (sinks[q] == Sink::rejecting) out.rejecting |= product.in_state[q];
    if (sinks[q] == Sink::accepting) accepting |= product.in_state[q];
  }
  const AcceptanceCondition& c = reading.condition;
  const std::string condition = c.to_hoa();
  using Kind = AcceptanceCondition::Kind;
  if (c.kind == Kind::always) {
    out.goal = Acceptance::Goal::stay;
    out.reading = a.acceptance().kind == Kind::always ? "t: safety"
                                                      : condition + " outside the rejecting sinks: safety";
    return out;
  }
  if (c.kind == Kind::never) {
    // No run is accepted: nothing is allowed.
    out.goal = Acceptance::Goal::stay;
    out.rejecting = bddtrue;
    out.reading = "f: no run is accepted";
    return out;
  }
  if (c.kind == Kind::inf && (outside_accepting >> c.mark & 1U) == 0) {
    out.goal = Acceptance::Goal::reach;
    out.targets.emplace_back("accepting", accepting);
    out.reading = condition + ", carried by accepting sinks only: reach them";
    return out;
  }
  if (const auto marks = conjoined(c, Kind::inf)) {
    out.goal = Acceptance::Goal::visit_each;
    for (unsigned m : *marks) out.targets.emplace_back(fmt::format("Inf({})", m), product.marks.at(m));
    out.reading = condition +
        (marks->size() == 1 ? ": Büchi, GF of the marked states" : ": generalized Büchi, GF of each mark's states");
    return out;
  }
  if (const auto marks = conjoined(c, Kind::fin)) {
    bdd marked = bddfalse;
    for (unsigned m : *marks) marked |= product.marks.at(m);
    out.goal = Acceptance::Goal::stay_eventually;
    out.targets.emplace_back(fmt::format("{}-free", condition), !marked);
    out.reading = condition + ": co-Büchi, FG outside the marked states";
    return out;
  }
  // Otherwise a parity game, when the condition is a parity condition on the
  // mark combinations that occur (outside the rejecting sinks).
  const std::vector<MarkSet> combos = live_combinations(a, reading);
  const auto priorities = parity_priorities(c, combos);
  if (!priorities) {
    throw Error(fmt::format("internal: the acceptance condition '{}' is no parity condition on the automaton's "
                            "marks (plays_directly: turn it into a parity automaton first)",
                            condition),
                ErrorCategory::internal);
  }
  const unsigned top = *std::max_element(priorities->begin(), priorities->end());
  std::vector<bdd> by_priority(top + 1, bddfalse);
  for (std::size_t i = 0; i < combos.size(); ++i) {
    bdd exactly = bddtrue;  // the product states whose next transition carries exactly combos[i]
    for (unsigned m = 0; m < a.mark_count(); ++m) {
      if ((live >> m & 1U) == 0) continue;
      exactly &= (combos[i] >> m & 1U) != 0 ? product.marks[m] : !product.marks[m];
    }
    by_priority[(*priorities)[i]] |= exactly;
  }
  out.goal = Acceptance::Goal::parity;
  for (unsigned p = 0; p <= top; ++p) out.targets.emplace_back(fmt::format("priority {}", p), by_priority[p]);
  out.reading = fmt::format("{}: a parity game, priorities 0..{} (max even)", condition, top);
  return out;
}

Acceptance objective_acceptance(const AutomatonObjective& objective, const AutomatonProduct& product) {
  const NcsModel& m = product.model;
  const Space space{{product.memory, Copy::current}, {m.plant_state, Copy::current}};
  Acceptance a;
  a.goal = objective.goal;
  for (const auto& [name, set] : objective.targets) a.targets.emplace_back(name, Set(m.layout, space, set));
  if (objective.rejecting != bddfalse) a.avoid.emplace_back("rejecting", Set(m.layout, space, objective.rejecting));
  return a;
}

SynthesisResult solve_automaton_objective(const Game& game, const AutomatonObjective& objective, const bdd& allowed) {
  const bdd within = allowed & !objective.rejecting;
  std::vector<bdd> targets;
  std::vector<std::string> names;
  for (const auto& [name, set] : objective.targets) {
    targets.push_back(set);
    names.push_back(name);
  }
  switch (objective.goal) {
    case Acceptance::Goal::stay: return solve_safety(game, within);
    case Acceptance::Goal::reach: return solve_reach(game, targets.at(0), within);
    case Acceptance::Goal::visit_each: return solve_recurrence(game, targets, names, within);
    case Acceptance::Goal::stay_eventually: return solve_persistence(game, targets.at(0), within);
    case Acceptance::Goal::parity: return solve_parity(game, targets, within);
  }
  throw Error("internal: unknown objective", ErrorCategory::internal);
}

}  // namespace sense
