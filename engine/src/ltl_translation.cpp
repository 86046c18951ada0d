// The built-in LTL translation (ltl.hpp): negation normal form, the fragment's
// parts, formula progression for the co-safe and safe parts, and the product.
//
// Progression states are monotone boolean functions over "atoms" (literals
// and temporal subformulas of the normal form), held as their minimal DNF:
// the set of minimal terms of a monotone function is unique, so equal
// obligations are one state, and the set of states is finite (functions over
// the finitely many atoms of the formula).
#include <sense/error.hpp>
#include <sense/ltl.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <map>
#include <optional>
#include <tuple>
#include <utility>

namespace sense {
namespace {

// Negation normal form, hash-consed: equal subformulas are one id.
enum class Kind {
  t,
  f,
  literal,
  conjunction,
  disjunction,
  next,
  finally,
  globally,
  until,
  weak_until,
  release,
  strong_release
};

struct NnfNode {
  Kind kind = Kind::t;
  unsigned proposition = 0;  // literal
  bool positive = true;  // literal
  int a = -1, b = -1;  // operands

  auto key() const { return std::make_tuple(kind, proposition, positive, a, b); }
};

using Term = std::vector<int>;  // sorted atom ids, read as their conjunction
using Dnf = std::vector<Term>;  // sorted minimal terms, read as their disjunction

constexpr std::size_t max_component_states = 100000;

class Nnf {
 public:
  explicit Nnf(std::vector<std::string> propositions) : propositions_(std::move(propositions)) {}

  const NnfNode& at(int id) const { return nodes_.at(static_cast<std::size_t>(id)); }
  const std::vector<std::string>& propositions() const { return propositions_; }

  int make(NnfNode n) {
    // Constants fold away so that "true & p" is p and the fragment tests see the real shape.
    if (n.kind == Kind::conjunction || n.kind == Kind::disjunction) {
      const Kind unit = n.kind == Kind::conjunction ? Kind::t : Kind::f;
      const Kind zero = n.kind == Kind::conjunction ? Kind::f : Kind::t;
      if (at(n.a).kind == zero || at(n.b).kind == zero) return constant(zero);
      if (at(n.a).kind == unit) return n.b;
      if (at(n.b).kind == unit) return n.a;
      if (n.a == n.b) return n.a;
      if (n.a > n.b) std::swap(n.a, n.b);
    }
    auto [it, added] = ids_.try_emplace(n.key(), static_cast<int>(nodes_.size()));
    if (added) nodes_.push_back(n);
    return it->second;
  }
  int constant(Kind k) { return make({k, 0, true, -1, -1}); }
  int binary(Kind k, int a, int b) { return make({k, 0, true, a, b}); }
  int unary(Kind k, int a) { return make({k, 0, true, a, -1}); }

  // The normal form of `f` (of its negation when `negated`). Operands are
  // made left to right, so that ids, and the names of states, do not depend
  // on the compiler's order of evaluation.
  int of(const Ltl& f, bool negated) {
    using Op = LtlNode::Op;
    const auto& o = f->operands;
    const auto both = [&](Kind k, bool first_negated, bool second_negated) {
      const int x = of(o[0], first_negated);
      const int y = of(o[1], second_negated);
      return binary(k, x, y);
    };
    switch (f->op) {
      case Op::t: return constant(negated ? Kind::f : Kind::t);
      case Op::f: return constant(negated ? Kind::t : Kind::f);
      case Op::proposition: {
        const auto p = std::find(propositions_.begin(), propositions_.end(), f->name) - propositions_.begin();
        return make({Kind::literal, static_cast<unsigned>(p), !negated, -1, -1});
      }
      case Op::negation: return of(o[0], !negated);
      case Op::conjunction: return both(negated ? Kind::disjunction : Kind::conjunction, negated, negated);
      case Op::disjunction: return both(negated ? Kind::conjunction : Kind::disjunction, negated, negated);
      case Op::implication: return both(negated ? Kind::conjunction : Kind::disjunction, !negated, negated);
      case Op::equivalence:
      case Op::exclusive_or: {
        // a <-> b is (a & b) | (!a & !b); xor is its negation.
        const bool same = (f->op == Op::equivalence) != negated;
        const int matching = both(Kind::conjunction, false, !same);
        const int opposite = both(Kind::conjunction, true, same);
        return binary(Kind::disjunction, matching, opposite);
      }
      case Op::next: return unary(Kind::next, of(o[0], negated));
      case Op::finally: return unary(negated ? Kind::globally : Kind::finally, of(o[0], negated));
      case Op::globally: return unary(negated ? Kind::finally : Kind::globally, of(o[0], negated));
      case Op::until: return both(negated ? Kind::release : Kind::until, negated, negated);
      case Op::release: return both(negated ? Kind::until : Kind::release, negated, negated);
      case Op::weak_until: {
        if (!negated) return both(Kind::weak_until, false, false);
        // !(a W b) = !b U (!a & !b).
        const int not_b = of(o[1], true);
        const int neither = both(Kind::conjunction, true, true);
        return binary(Kind::until, not_b, neither);
      }
      case Op::strong_release:  // !(a M b) = !a W !b
        return both(negated ? Kind::weak_until : Kind::strong_release, negated, negated);
    }
    return constant(Kind::f);
  }

  // Whether `id` uses only the operators of `allowed` (besides literals, constants, & and |).
  bool uses_only(int id, std::initializer_list<Kind> allowed) const {
    const NnfNode& n = at(id);
    switch (n.kind) {
      case Kind::t:
      case Kind::f:
      case Kind::literal: return true;
      case Kind::conjunction:
      case Kind::disjunction: return uses_only(n.a, allowed) && uses_only(n.b, allowed);
      default:
        if (std::find(allowed.begin(), allowed.end(), n.kind) == allowed.end()) return false;
        return uses_only(n.a, allowed) && (n.b < 0 || uses_only(n.b, allowed));
    }
  }
  bool propositional(int id) const { return uses_only(id, {}); }
  bool co_safe(int id) const { return uses_only(id, {Kind::next, Kind::finally, Kind::until, Kind::strong_release}); }
  bool safe(int id) const { return uses_only(id, {Kind::next, Kind::globally, Kind::release, Kind::weak_until}); }

  bool holds(int id, Letter letter) const {  // a propositional node at one letter
    const NnfNode& n = at(id);
    switch (n.kind) {
      case Kind::t: return true;
      case Kind::literal: return ((letter >> n.proposition & 1U) != 0) == n.positive;
      case Kind::conjunction: return holds(n.a, letter) && holds(n.b, letter);
      case Kind::disjunction: return holds(n.a, letter) || holds(n.b, letter);
      default: return false;
    }
  }

  // Top-level operands of a chain of `k` (conjunction or disjunction).
  void flatten(int id, Kind k, std::vector<int>& out) const {
    if (at(id).kind == k) {
      flatten(at(id).a, k, out);
      flatten(at(id).b, k, out);
    } else {
      out.push_back(id);
    }
  }

  std::string text(int id) const {
    const NnfNode& n = at(id);
    const auto wrapped = [&](int sub) {
      const Kind k = at(sub).kind;
      const bool simple = k == Kind::t || k == Kind::f || k == Kind::literal || k == Kind::next || k == Kind::finally ||
          k == Kind::globally;
      return simple ? text(sub) : "(" + text(sub) + ")";
    };
    switch (n.kind) {
      case Kind::t: return "true";
      case Kind::f: return "false";
      case Kind::literal: {
        LtlNode p;
        p.op = LtlNode::Op::proposition;
        p.name = propositions_.at(n.proposition);
        return (n.positive ? "" : "!") + to_string(std::make_shared<const LtlNode>(p));
      }
      case Kind::conjunction: return wrapped(n.a) + " & " + wrapped(n.b);
      case Kind::disjunction: return wrapped(n.a) + " | " + wrapped(n.b);
      case Kind::next: return "X " + wrapped(n.a);
      case Kind::finally: return "F " + wrapped(n.a);
      case Kind::globally: return "G " + wrapped(n.a);
      case Kind::until: return wrapped(n.a) + " U " + wrapped(n.b);
      case Kind::weak_until: return wrapped(n.a) + " W " + wrapped(n.b);
      case Kind::release: return wrapped(n.a) + " R " + wrapped(n.b);
      case Kind::strong_release: return wrapped(n.a) + " M " + wrapped(n.b);
    }
    return "?";
  }

 private:
  std::vector<std::string> propositions_;
  std::vector<NnfNode> nodes_;
  std::map<decltype(NnfNode{}.key()), int> ids_;
};

// Minimal DNF arithmetic over atom ids.
class Progression {
 public:
  explicit Progression(const Nnf& nnf) : nnf_(nnf) {}

  static Dnf yes() { return {Term{}}; }
  static Dnf no() { return {}; }

  Dnf minimal(Dnf d) const {
    for (Term& t : d) {
      std::sort(t.begin(), t.end());
      t.erase(std::unique(t.begin(), t.end()), t.end());
    }
    // A term holding a literal and its complement is false.
    std::erase_if(d, [&](const Term& t) {
      for (int x : t) {
        const NnfNode& n = nnf_.at(x);
        if (n.kind != Kind::literal || !n.positive) continue;
        for (int y : t) {
          const NnfNode& m = nnf_.at(y);
          if (m.kind == Kind::literal && !m.positive && m.proposition == n.proposition) return true;
        }
      }
      return false;
    });
    std::sort(d.begin(), d.end(),
              [](const Term& x, const Term& y) { return x.size() != y.size() ? x.size() < y.size() : x < y; });
    d.erase(std::unique(d.begin(), d.end()), d.end());
    Dnf out;
    for (const Term& t : d) {
      const bool absorbed = std::any_of(out.begin(), out.end(), [&](const Term& kept) {
        return std::includes(t.begin(), t.end(), kept.begin(), kept.end());
      });
      if (!absorbed) out.push_back(t);
    }
    std::sort(out.begin(), out.end());
    return out;
  }
  Dnf either(Dnf x, const Dnf& y) const {
    x.insert(x.end(), y.begin(), y.end());
    return minimal(std::move(x));
  }
  Dnf both(const Dnf& x, const Dnf& y) const {
    Dnf out;
    for (const Term& s : x) {
      for (const Term& t : y) {
        Term u = s;
        u.insert(u.end(), t.begin(), t.end());
        out.push_back(std::move(u));
      }
    }
    return minimal(std::move(out));
  }

  // The formula as an obligation: & and | become the DNF, the rest are atoms.
  Dnf of(int id) const {
    const NnfNode& n = nnf_.at(id);
    switch (n.kind) {
      case Kind::t: return yes();
      case Kind::f: return no();
      case Kind::conjunction: return both(of(n.a), of(n.b));
      case Kind::disjunction: return either(of(n.a), of(n.b));
      default: return {Term{id}};
    }
  }

  // What remains of formula `id` after reading `letter`.
  Dnf step(int id, Letter letter) {
    const auto key = std::make_pair(id, letter);
    if (auto it = memo_.find(key); it != memo_.end()) return it->second;
    const NnfNode& n = nnf_.at(id);
    Dnf out;
    switch (n.kind) {
      case Kind::t: out = yes(); break;
      case Kind::f: out = no(); break;
      case Kind::literal: out = nnf_.holds(id, letter) ? yes() : no(); break;
      case Kind::conjunction: out = both(step(n.a, letter), step(n.b, letter)); break;
      case Kind::disjunction: out = either(step(n.a, letter), step(n.b, letter)); break;
      case Kind::next: out = of(n.a); break;
      case Kind::finally: out = either(step(n.a, letter), {Term{id}}); break;
      case Kind::globally: out = both(step(n.a, letter), {Term{id}}); break;
      case Kind::until:  // b | (a & X(a U b))
      case Kind::weak_until: out = either(step(n.b, letter), both(step(n.a, letter), {Term{id}})); break;
      case Kind::release:  // b & (a | X(a R b))
      case Kind::strong_release: out = both(step(n.b, letter), either(step(n.a, letter), {Term{id}})); break;
    }
    memo_.emplace(key, out);
    return out;
  }
  Dnf step(const Dnf& d, Letter letter) {
    Dnf out = no();
    for (const Term& t : d) {
      Dnf term = yes();
      for (int atom : t) term = both(term, step(atom, letter));
      out = either(std::move(out), term);
    }
    return out;
  }

  std::string text(const Dnf& d) const {
    if (d.empty()) return "false";
    std::string out;
    for (const Term& t : d) {
      if (!out.empty()) out += " | ";
      std::string term;
      for (int atom : t) term += (term.empty() ? "" : " & ") + nnf_.text(atom);
      if (term.empty()) term = "true";
      out += d.size() > 1 && t.size() > 1 ? "(" + term + ")" : term;
    }
    return out;
  }

 private:
  const Nnf& nnf_;
  std::map<std::pair<int, Letter>, Dnf> memo_;
};

// One factor of the product: a deterministic automaton without acceptance of
// its own but marks (global numbers) and dead states (a violation or a
// co-safe obligation that can no longer be met).
struct Component {
  std::size_t states = 1;
  std::vector<std::uint32_t> next;  // state * letters + letter
  std::vector<MarkSet> marks;
  std::vector<bool> dead;
  std::vector<std::string> names;
  AcceptanceCondition condition;
};

// A progression automaton of `root`; `discharged`: the mark of the co-safe
// part's accepting state (none for the safe part).
Component progression_component(const Nnf& nnf, int root, std::size_t letters, std::optional<unsigned> discharged) {
  Progression p(nnf);
  Component c;
  std::map<Dnf, std::uint32_t> ids;
  std::vector<Dnf> states;
  const auto id_of = [&](Dnf d) {
    auto [it, added] = ids.try_emplace(d, static_cast<std::uint32_t>(states.size()));
    if (added) {
      if (states.size() >= max_component_states)
        throw Error(fmt::format("the formula's progression automaton has more than {} states: give an HOA file",
                                max_component_states));
      states.push_back(std::move(d));
    }
    return it->second;
  };
  id_of(p.of(root));
  for (std::size_t q = 0; q < states.size(); ++q) {
    for (Letter l = 0; l < letters; ++l) {
      const std::uint32_t target = id_of(p.step(states[q], l));
      c.next.push_back(target);
      const bool done = states[q] == Progression::yes();
      c.marks.push_back(discharged && done ? MarkSet{1} << *discharged : 0);
    }
  }
  c.states = states.size();
  for (const Dnf& d : states) {
    c.dead.push_back(d.empty());
    c.names.push_back(p.text(d));
  }
  c.condition = discharged ? AcceptanceCondition::Inf(*discharged) : AcceptanceCondition::t();
  return c;
}

// One state: transitions marked `mark` on the letters where `marked` holds.
Component mark_component(std::size_t letters, unsigned mark, const std::function<bool(Letter)>& marked,
                         AcceptanceCondition condition) {
  Component c;
  for (Letter l = 0; l < letters; ++l) {
    c.next.push_back(0);
    c.marks.push_back(marked(l) ? MarkSet{1} << mark : 0);
  }
  c.dead = {false};
  c.names = {""};
  c.condition = std::move(condition);
  return c;
}

// G(P | F q): waiting (state 1) from a letter where neither P nor q holds
// until one where q does; Inf of the transitions taken while not waiting.
Component response_component(const Nnf& nnf, int otherwise, int response, std::size_t letters, unsigned mark) {
  Component c;
  c.states = 2;
  for (std::uint32_t q = 0; q < 2; ++q) {
    for (Letter l = 0; l < letters; ++l) {
      const bool answered = nnf.holds(response, l);
      const bool waiting = !answered && (q == 1 || !nnf.holds(otherwise, l));
      c.next.push_back(waiting ? 1 : 0);
      c.marks.push_back(q == 0 ? MarkSet{1} << mark : 0);
    }
  }
  c.dead = {false, false};
  c.names = {"", "waiting for " + nnf.text(response)};
  c.condition = AcceptanceCondition::Inf(mark);
  return c;
}

[[noreturn]] void refuse(const Nnf& nnf, int part, const Ltl& formula) {
  throw Error(fmt::format("'{}' is outside the LTL fragment sense translates (co-safe and safe formulas, GF p, FG p, "
                          "G(p -> F q) and conjunctions of them): give a deterministic automaton as an HOA file "
                          "instead (e.g. Spot's `ltl2tgba -D -P '{}'`)",
                          nnf.text(part), to_string(formula)),
              ErrorCategory::usage);
}

}  // namespace

OmegaAutomaton translate_ltl(const Ltl& formula) {
  const std::vector<std::string> aps = propositions_of(formula);
  if (aps.size() > OmegaAutomaton::max_propositions)
    throw Error(fmt::format("the formula names {} propositions, more than the {} sense supports", aps.size(),
                            OmegaAutomaton::max_propositions),
                ErrorCategory::usage);
  Nnf nnf(aps);
  const int root = nnf.of(formula, false);
  const std::size_t letters = std::size_t{1} << aps.size();

  // Sort the conjuncts into the fragment's parts.
  std::vector<int> conjuncts;
  nnf.flatten(root, Kind::conjunction, conjuncts);
  int co_safe = nnf.constant(Kind::t), safe = nnf.constant(Kind::t);
  std::vector<Component> components;
  unsigned marks = 0;
  for (int c : conjuncts) {
    const NnfNode& n = nnf.at(c);
    if (nnf.safe(c)) {
      safe = nnf.binary(Kind::conjunction, safe, c);
    } else if (nnf.co_safe(c)) {
      co_safe = nnf.binary(Kind::conjunction, co_safe, c);
    } else if (n.kind == Kind::finally && nnf.at(n.a).kind == Kind::globally && nnf.propositional(nnf.at(n.a).a)) {
      const int p = nnf.at(n.a).a;
      const unsigned m = marks++;
      components.push_back(mark_component(
          letters, m, [&](Letter l) { return !nnf.holds(p, l); }, AcceptanceCondition::Fin(m)));
    } else if (n.kind == Kind::globally) {
      // G(P1 | ... | F q): GF q when no P, G(!P -> F q) otherwise.
      std::vector<int> parts;
      nnf.flatten(n.a, Kind::disjunction, parts);
      std::optional<int> eventually;
      int otherwise = nnf.constant(Kind::f);
      for (int part : parts) {
        const NnfNode& pn = nnf.at(part);
        if (!eventually && pn.kind == Kind::finally && nnf.propositional(pn.a)) {
          eventually = pn.a;
        } else if (nnf.propositional(part)) {
          otherwise = nnf.binary(Kind::disjunction, otherwise, part);
        } else {
          refuse(nnf, c, formula);
        }
      }
      if (!eventually) refuse(nnf, c, formula);
      const unsigned m = marks++;
      if (nnf.at(otherwise).kind == Kind::f) {
        const int q = *eventually;
        components.push_back(mark_component(
            letters, m, [&](Letter l) { return nnf.holds(q, l); }, AcceptanceCondition::Inf(m)));
      } else {
        components.push_back(response_component(nnf, otherwise, *eventually, letters, m));
      }
    } else {
      refuse(nnf, c, formula);
    }
  }
  if (nnf.at(co_safe).kind != Kind::t) components.push_back(progression_component(nnf, co_safe, letters, marks++));
  if (nnf.at(safe).kind != Kind::t || components.empty())
    components.push_back(progression_component(nnf, safe, letters, std::nullopt));

  std::vector<AcceptanceCondition> conditions;
  for (const Component& c : components) conditions.push_back(c.condition);
  AcceptanceCondition acceptance = AcceptanceCondition::conjunction(std::move(conditions));

  // The product over the reachable tuples; every tuple with a dead part is one
  // rejecting sink, whose loop carries a Fin mark when no mark set rejects.
  std::map<std::vector<std::uint32_t>, std::uint32_t> ids;
  std::vector<std::vector<std::uint32_t>> tuples;
  std::optional<std::uint32_t> sink;
  struct Edge {
    std::uint32_t target;
    MarkSet marks;
  };
  std::vector<Edge> edges;
  const auto id_of = [&](const std::vector<std::uint32_t>& tuple) -> std::uint32_t {
    for (std::size_t i = 0; i < components.size(); ++i) {
      if (components[i].dead[tuple[i]]) {
        if (!sink) {
          sink = static_cast<std::uint32_t>(tuples.size());
          tuples.emplace_back();  // the sink has no tuple
        }
        return *sink;
      }
    }
    auto [it, added] = ids.try_emplace(tuple, static_cast<std::uint32_t>(tuples.size()));
    if (added) {
      if (tuples.size() * letters >= OmegaAutomaton::max_table_entries)
        throw Error("the formula's automaton is too large: give an HOA file", ErrorCategory::usage);
      tuples.push_back(tuple);
    }
    return it->second;
  };
  id_of(std::vector<std::uint32_t>(components.size(), 0));
  for (std::size_t q = 0; q < tuples.size(); ++q) {
    const std::vector<std::uint32_t> tuple = tuples[q];
    for (Letter l = 0; l < letters; ++l) {
      if (sink && q == *sink) {
        edges.push_back({*sink, 0});
        continue;
      }
      std::vector<std::uint32_t> next(components.size());
      MarkSet m = 0;
      for (std::size_t i = 0; i < components.size(); ++i) {
        next[i] = components[i].next[tuple[i] * letters + l];
        m |= components[i].marks[tuple[i] * letters + l];
      }
      const std::uint32_t target = id_of(next);
      edges.push_back({target, m});
    }
  }
  MarkSet sink_marks = 0;
  if (sink && acceptance.holds(0)) {
    const unsigned r = marks++;
    acceptance = AcceptanceCondition::conjunction({acceptance, AcceptanceCondition::Fin(r)});
    sink_marks = MarkSet{1} << r;
  }

  OmegaAutomaton out(aps, tuples.size());
  out.set_acceptance(acceptance, marks);
  for (std::size_t q = 0; q < tuples.size(); ++q) {
    std::string name;
    if (sink && q == *sink) {
      name = "rejecting sink";
    } else {
      for (std::size_t i = 0; i < components.size(); ++i) {
        const std::string& part = components[i].names[tuples[q][i]];
        if (!part.empty()) name += (name.empty() ? "" : "; ") + part;
      }
    }
    out.set_state_name(q, name);
    for (Letter l = 0; l < letters; ++l) {
      const Edge& e = edges[q * letters + l];
      out.set_transition(q, l, e.target, sink && q == *sink ? sink_marks : e.marks);
    }
  }
  return out;
}

}  // namespace sense
