#pragma once
// The explicit oracle of the synthesis tests: the game of a small NCS model as
// plain successor lists over state ids (no BDDs), the fixed points computed on
// it by textbook loops written independently of the engine, and a closed-loop
// check of an engine controller on it.
//
// The explicit game of a model: its valid states (ids), every input grid
// point (action ids) and, per (state, action), the successor ids read off the
// monolithic relation (a successor outside C gets the id `invalid`, which no
// set ever contains). cpre(Z) = the pairs (s, a) with a successor, all of
// whose successors lie in Z.
#include <sense/controller.hpp>
#include <sense/ncs_model.hpp>
#include <sense/set.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace sense::test {

// ---- the explicit game ----

using Bits = std::vector<char>;  // a set of ids

// Successor lists per (node, action); the id n() stands for "outside C".
struct Arena {
  std::vector<std::vector<std::vector<std::size_t>>> succ;
  std::size_t n() const { return succ.size(); }
  std::size_t invalid() const { return succ.size(); }
  // (s, a) ∈ cpre(z)
  bool cpre(const Bits& z, std::size_t s, std::size_t a) const {
    const auto& t = succ[s][a];
    if (t.empty()) return false;
    for (std::size_t x : t) {
      if (x == invalid() || !z[x]) return false;
    }
    return true;
  }
  bool some_cpre(const Bits& z, std::size_t s) const {
    for (std::size_t a = 0; a < succ[s].size(); ++a) {
      if (cpre(z, s, a)) return true;
    }
    return false;
  }
};

struct ExplicitGame {
  Arena arena;
  std::size_t width = 0, action_width = 0;  // components of a state, of an action
  std::size_t x1_offset = 0;
  std::vector<Element> states, actions;
  std::map<Element, std::size_t> id, action_id;
  std::size_t n() const { return states.size(); }
  std::size_t invalid() const { return states.size(); }
  std::size_t state_id(const Element& e) const {
    const auto it = id.find(e);
    return it == id.end() ? invalid() : it->second;
  }
};

inline ExplicitGame explicit_game(const NcsModel& m) {
  ExplicitGame g;
  for (std::size_t slot : m.state) {
    if (slot == m.plant_state) break;
    g.x1_offset += m.layout->slot(slot).grid.dimension();
  }
  g.states = Set(m.layout, m.state_space(), m.valid()).elements();
  for (std::size_t i = 0; i < g.states.size(); ++i) g.id[g.states[i]] = i;
  g.actions = Set::all(m.layout, {{m.input, Copy::current}}).elements();
  for (std::size_t i = 0; i < g.actions.size(); ++i) g.action_id[g.actions[i]] = i;
  g.width = Set::all(m.layout, m.state_space()).axes();
  g.action_width = m.layout->slot(m.input).grid.dimension();
  g.arena.succ.assign(g.n(), std::vector<std::vector<std::size_t>>(g.actions.size()));
  const std::ptrdiff_t w = static_cast<std::ptrdiff_t>(g.width), aw = static_cast<std::ptrdiff_t>(g.action_width);
  for (const Element& e : Set(m.layout, m.full_space(), m.monolithic()).elements()) {
    EXPECT_EQ(e.size(), 2 * g.width + g.action_width);
    const Element s(e.begin(), e.begin() + w), a(e.begin() + w, e.begin() + w + aw), t(e.begin() + w + aw, e.end());
    const std::size_t sid = g.state_id(s);
    if (sid == g.invalid()) {
      ADD_FAILURE() << "a transition from a state outside C";
      continue;
    }
    g.arena.succ[sid][g.action_id.at(a)].push_back(g.state_id(t));
  }
  for (auto& row : g.arena.succ) {
    for (auto& t : row) {
      std::sort(t.begin(), t.end());
      t.erase(std::unique(t.begin(), t.end()), t.end());
    }
  }
  return g;
}

inline Bits operator&(const Bits& a, const Bits& b) {
  Bits out(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out[i] = a[i] && b[i];
  return out;
}
inline Bits minus(const Bits& a, const Bits& b) {
  Bits out(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out[i] = a[i] && !b[i];
  return out;
}
inline std::size_t count(const Bits& a) { return static_cast<std::size_t>(std::count(a.begin(), a.end(), 1)); }
inline bool subset(const Bits& a, const Bits& b) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] && !b[i]) return false;
  }
  return true;
}

// ---- explicit fixed points ----

// νZ. allowed ∩ {s : ∃a (s, a) ∈ cpre(Z)}
inline Bits explicit_safety(const Arena& g, const Bits& allowed) {
  Bits z = allowed;
  for (bool changed = true; changed;) {
    changed = false;
    Bits next(g.n(), 0);
    for (std::size_t s = 0; s < g.n(); ++s) next[s] = z[s] && g.some_cpre(z, s);
    if (next != z) changed = true;
    z = std::move(next);
  }
  return z;
}

// The attractor of `base` inside `within`: μZ. base ∪ (within ∩ {s : ∃a cpre(Z)}).
// `layers` (if given) receives the cumulative sets Z0 = base, Z1, ..., at most max_layers beyond Z0.
inline Bits explicit_attractor(const Arena& g, const Bits& base, const Bits& within,
                               std::vector<Bits>* layers = nullptr, std::size_t max_layers = SIZE_MAX) {
  Bits z = base;
  if (layers) layers->push_back(z);
  for (std::size_t layer = 0; layer < max_layers; ++layer) {
    Bits next = z;
    bool grown = false;
    for (std::size_t s = 0; s < g.n(); ++s) {
      if (!z[s] && within[s] && g.some_cpre(z, s)) next[s] = 1, grown = true;
    }
    if (!grown) break;
    z = std::move(next);
    if (layers) layers->push_back(z);
  }
  return z;
}

// Persistence FG T (staying allowed), by the classic co-Büchi iteration (not the
// engine's μν formula): X := Attr(X ∪ S(X)), with S(X) the states of T from which
// the controller can stay in T ∪ X, S(X) = νY. T ∩ allowed ∩ {s : ∃a cpre(Y ∪ X)}.
inline Bits explicit_persistence(const Arena& g, const Bits& target, const Bits& allowed) {
  Bits x(g.n(), 0);
  for (;;) {
    Bits y = target & allowed;
    for (bool changed = true; changed;) {
      changed = false;
      Bits both = y;
      for (std::size_t s = 0; s < g.n(); ++s) both[s] = both[s] || x[s];
      for (std::size_t s = 0; s < g.n(); ++s) {
        if (y[s] && !g.some_cpre(both, s)) y[s] = 0, changed = true;
      }
    }
    for (std::size_t s = 0; s < g.n(); ++s) y[s] = y[s] || x[s];
    const Bits next = explicit_attractor(g, y, allowed);
    if (next == x) return x;
    x = next;
  }
}

// Büchi GF F (staying allowed) by removing the opponent's attractor of the
// states that cannot force a visit to F, until none are left.
inline Bits explicit_buchi(const Arena& g, const Bits& accepting, const Bits& allowed) {
  Bits w = allowed;
  for (;;) {
    // Player attractor of F ∩ W inside W.
    const Bits r = explicit_attractor(g, accepting & w, w);
    // Losing seeds: W \ R, and states of W without an action that stays in W.
    Bits o(g.n(), 0);
    bool any = false;
    for (std::size_t s = 0; s < g.n(); ++s) {
      if (w[s] && (!r[s] || !g.some_cpre(w, s))) o[s] = 1, any = true;
    }
    if (!any) return w;
    // Opponent attractor of the seeds inside W: every action leaves W \ O or has no successor.
    for (bool changed = true; changed;) {
      changed = false;
      const Bits rest = minus(w, o);
      for (std::size_t s = 0; s < g.n(); ++s) {
        if (rest[s] && !g.some_cpre(rest, s)) o[s] = 1, changed = true;
      }
    }
    w = minus(w, o);
  }
}

// Generalized Büchi ∧k GF Tk by degeneralisation: the product with a counter i
// (i advances when the state lies in T_i), Büchi on the wrap-around (T_{K-1} at i = K-1).
inline Bits explicit_recurrence(const Arena& g, const std::vector<Bits>& targets, const Bits& allowed) {
  const std::size_t k_count = targets.size(), n = g.n();
  Arena p;
  p.succ.assign(n * k_count, {});
  Bits p_allowed(n * k_count, 0), accepting(n * k_count, 0);
  for (std::size_t s = 0; s < n; ++s) {
    for (std::size_t i = 0; i < k_count; ++i) {
      const std::size_t node = s * k_count + i;
      const std::size_t j = targets[i][s] ? (i + 1) % k_count : i;
      p_allowed[node] = allowed[s];
      accepting[node] = i == k_count - 1 && targets[i][s];
      p.succ[node].resize(g.succ[s].size());
      for (std::size_t a = 0; a < g.succ[s].size(); ++a) {
        for (std::size_t t : g.succ[s][a]) p.succ[node][a].push_back(t == g.invalid() ? p.invalid() : t * k_count + j);
      }
    }
  }
  const Bits pw = explicit_buchi(p, accepting, p_allowed);
  Bits out(n, 0);
  for (std::size_t s = 0; s < n; ++s) {
    out[s] = pw[s * k_count];
    for (std::size_t i = 1; i < k_count; ++i) {
      EXPECT_EQ(pw[s * k_count + i], out[s]) << "the product's winning region depends on the counter";
    }
  }
  return out;
}

// Whether a node of `bad` lies on a cycle of the graph restricted to `sub` (iterative Tarjan).
inline bool cycle_through(const std::vector<std::vector<std::size_t>>& adj, const Bits& sub, const Bits& bad) {
  const std::size_t n = adj.size(), none = SIZE_MAX;
  std::vector<std::size_t> index(n, none), low(n, 0), stack;
  std::vector<char> on_stack(n, 0);
  std::size_t counter = 0;
  struct Frame {
    std::size_t v, next;
  };
  for (std::size_t root = 0; root < n; ++root) {
    if (!sub[root] || index[root] != none) continue;
    std::vector<Frame> call{{root, 0}};
    index[root] = low[root] = counter++;
    stack.push_back(root);
    on_stack[root] = 1;
    while (!call.empty()) {
      const std::size_t v = call.back().v;
      if (call.back().next < adj[v].size()) {
        const std::size_t w = adj[v][call.back().next++];
        if (w >= n || !sub[w]) continue;
        if (w == v) {
          if (bad[v]) return true;
          continue;
        }
        if (index[w] == none) {
          index[w] = low[w] = counter++;
          stack.push_back(w);
          on_stack[w] = 1;
          call.push_back({w, 0});
        } else if (on_stack[w]) {
          low[v] = std::min(low[v], index[w]);
        }
        continue;
      }
      call.pop_back();
      if (!call.empty()) low[call.back().v] = std::min(low[call.back().v], low[v]);
      if (low[v] == index[v]) {
        std::size_t size = 0;
        bool has_bad = false;
        for (;;) {
          const std::size_t w = stack.back();
          stack.pop_back();
          on_stack[w] = 0;
          ++size;
          has_bad = has_bad || bad[w];
          if (w == v) break;
        }
        if (size > 1 && has_bad) return true;
      }
    }
  }
  return false;
}

// The valid states of a state BDD as ids (a state outside C is a failure).
inline Bits to_bits(const ExplicitGame& g, const NcsModel& m, const bdd& f) {
  Bits out(g.n(), 0);
  for (const Element& e : Set(m.layout, m.state_space(), f).elements()) {
    const std::size_t s = g.state_id(e);
    if (s == g.invalid()) {
      ADD_FAILURE() << "a state outside C";
      continue;
    }
    out[s] = 1;
  }
  return out;
}

inline bdd state_point(const NcsModel& m, const Element& s) {
  return Set::point(m.layout, m.state_space(), s).function();
}
inline bdd pair_point(const NcsModel& m, const Element& s, const Element& a) {
  Element e = s;
  e.insert(e.end(), a.begin(), a.end());
  return Set::point(m.layout, m.pair_space(), e).function();
}

// ---- controllers ----

struct ExplicitController {
  std::vector<std::vector<std::vector<std::size_t>>> actions;  // [mode][state]: action ids, ascending
  std::vector<Bits> advance;  // [mode]
  std::size_t modes() const { return actions.size(); }
  std::size_t acting(std::size_t k, std::size_t s) const { return advance[k][s] ? (k + 1) % modes() : k; }
};

inline ExplicitController explicit_controller(const ExplicitGame& g, const Controller& c) {
  ExplicitController out;
  const std::ptrdiff_t w = static_cast<std::ptrdiff_t>(g.width);
  for (const ControllerMode& mode : c.modes) {
    std::vector<std::vector<std::size_t>> acts(g.n());
    for (const Element& e :
         Set(c.layout, c.pair_space(), mode.pairs & c.domain).elements()) {  // pairs hold on the domain
      const std::size_t s = g.state_id(Element(e.begin(), e.begin() + w));
      if (s == g.invalid()) {
        ADD_FAILURE() << "a controller pair at a state outside C";
        continue;
      }
      acts[s].push_back(g.action_id.at(Element(e.begin() + w, e.end())));
    }
    for (auto& a : acts) std::sort(a.begin(), a.end());
    out.actions.push_back(std::move(acts));
    Bits adv(g.n(), 0);
    for (const Element& e : Set(c.layout, c.state, mode.advance & c.domain).elements()) {
      const std::size_t s = g.state_id(e);
      if (s == g.invalid()) {
        ADD_FAILURE() << "an advance state outside C";
        continue;
      }
      adv[s] = 1;
    }
    out.advance.push_back(std::move(adv));
  }
  return out;
}

// The closed loop of an (engine) controller, explicitly: actions everywhere in
// the winning set, successors inside it, and the kind's progress condition.
// `targets` are the lifted targets (valid states); for reach the base is target ∩ allowed.
inline void check_closed_loop(const ExplicitGame& g, const ExplicitController& ec, const Bits& win, const Bits& allowed,
                              const std::string& kind, const std::vector<Bits>& targets, const std::string& label) {
  SCOPED_TRACE(label + " (" + kind + ")");
  const Arena& arena = g.arena;
  const std::size_t n = g.n(), k_count = ec.modes();
  EXPECT_TRUE(subset(win, allowed));
  Bits base(n, 0);
  if (kind == "reach") base = targets.at(0) & allowed;
  bool closed = true, defined = true, inside = true;
  for (std::size_t k = 0; k < k_count; ++k) {
    for (std::size_t s = 0; s < n; ++s) {
      if (!win[s]) {
        inside = inside && ec.actions[k][s].empty();
        continue;
      }
      if (!base[s]) defined = defined && !ec.actions[k][s].empty();
      for (std::size_t a : ec.actions[k][s]) {
        const auto& succ = arena.succ[s][a];
        closed = closed && !succ.empty();
        for (std::size_t t : succ) {
          // At the reach target the task is done: any action that stays in C.
          closed = closed && t != g.invalid() && (base[s] || win[t]);
        }
      }
    }
  }
  EXPECT_TRUE(inside) << "pairs outside the winning set";
  EXPECT_TRUE(defined) << "a winning state without an action in some mode";
  EXPECT_TRUE(closed) << "an admissible action without successors or leaving the winning set";
  if (kind == "reach") {
    // Exactly the actions at the base that stay in C.
    bool base_pairs = true;
    for (std::size_t s = 0; s < n; ++s) {
      if (!base[s]) continue;
      std::vector<std::size_t> expected;
      for (std::size_t a = 0; a < g.actions.size(); ++a) {
        if (arena.cpre(Bits(n, 1), s, a)) expected.push_back(a);
      }
      base_pairs = base_pairs && expected == ec.actions[0][s];
    }
    EXPECT_TRUE(base_pairs) << "the target's pairs are not the actions that stay in C";
  }
  for (std::size_t k = 0; k < k_count; ++k) {
    const Bits expected = kind == "recurrence" ? targets.at(k) & win : Bits(n, 0);
    EXPECT_EQ(ec.advance[k], expected) << "advance set of mode " << k;
  }
  if (kind == "recurrence") {
    // The product over (state, mode before advancing); every (s, k) of the domain is initial.
    std::vector<std::vector<std::size_t>> adj(n * k_count);
    for (std::size_t s = 0; s < n; ++s) {
      if (!win[s]) continue;
      for (std::size_t k = 0; k < k_count; ++k) {
        const std::size_t j = ec.acting(k, s);
        for (std::size_t a : ec.actions[j][s]) {
          for (std::size_t t : arena.succ[s][a]) {
            if (t != g.invalid()) adj[s * k_count + k].push_back(t * k_count + j);
          }
        }
      }
    }
    for (std::size_t i = 0; i < k_count; ++i) {
      Bits sub(n * k_count, 0);
      for (std::size_t s = 0; s < n; ++s) {
        for (std::size_t k = 0; k < k_count; ++k) sub[s * k_count + k] = win[s] && !targets[i][s];
      }
      EXPECT_FALSE(cycle_through(adj, sub, sub)) << "a closed-loop cycle avoids target " << i;
    }
    return;
  }
  std::vector<std::vector<std::size_t>> adj(n);
  for (std::size_t s = 0; s < n; ++s) {
    if (!win[s]) continue;
    for (std::size_t a : ec.actions[0][s]) {
      for (std::size_t t : arena.succ[s][a]) adj[s].push_back(t);
    }
  }
  if (kind == "reach") {
    const Bits sub = minus(win, base);
    EXPECT_FALSE(cycle_through(adj, sub, sub)) << "a closed-loop cycle avoids the target";
  } else if (kind == "persistence") {
    EXPECT_FALSE(cycle_through(adj, win, minus(win, targets.at(0)))) << "a closed-loop cycle leaves the target";
  }
}

}  // namespace sense::test
