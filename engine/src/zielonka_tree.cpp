#include <sense/error.hpp>
#include <sense/zielonka_tree.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <utility>
#include <vector>

namespace sense {
namespace {

struct TreeNode {
  MarkSet label = 0;
  bool accepting = false;
  std::size_t depth = 0;
  std::size_t parent = 0;  // the root is its own parent
  std::vector<std::size_t> children;
};

// The Zielonka tree of `c` over `marks`, nodes in depth-first order (node 0 the root).
std::vector<TreeNode> zielonka_tree(const AcceptanceCondition& c, MarkSet marks) {
  std::vector<TreeNode> tree{{marks, c.holds(marks), 0, 0, {}}};
  for (std::size_t i = 0; i < tree.size(); ++i) {
    const MarkSet label = tree[i].label;
    const bool accepting = tree[i].accepting;
    std::vector<MarkSet> other;  // proper subsets judged otherwise
    for (MarkSet sub = (label - 1) & label;; sub = (sub - 1) & label) {
      if (c.holds(sub) != accepting) other.push_back(sub);
      if (sub == 0) break;
    }
    for (MarkSet x : other) {
      const bool inside = std::any_of(other.begin(), other.end(), [&](MarkSet y) { return y != x && (x & y) == x; });
      if (inside) continue;
      tree[i].children.push_back(tree.size());
      tree.push_back({x, !accepting, tree[i].depth + 1, i, {}});
    }
  }
  return tree;
}

std::size_t leftmost_leaf(const std::vector<TreeNode>& tree, std::size_t n) {
  while (!tree[n].children.empty()) n = tree[n].children.front();
  return n;
}

// The parity condition "the greatest priority seen infinitely often is even", one mark per
// priority 0..top.
AcceptanceCondition parity_max_even(unsigned top) {
  AcceptanceCondition c = AcceptanceCondition::Inf(0);
  for (unsigned p = 1; p <= top; ++p) {
    c = p % 2 == 0 ? AcceptanceCondition::disjunction({AcceptanceCondition::Inf(p), c})
                   : AcceptanceCondition::conjunction({AcceptanceCondition::Fin(p), c});
  }
  return c;
}

}  // namespace

OmegaAutomaton parity_automaton(const OmegaAutomaton& a) {
  const unsigned k = a.mark_count();
  if (k > 12) {
    throw Error(
        fmt::format("the acceptance condition '{}' over {} marks is too large to turn into a parity "
                    "condition (at most 12 marks); give a deterministic parity automaton (e.g. Spot's "
                    "ltl2tgba -D -P)",
                    a.acceptance().to_hoa(), k));
  }
  MarkSet used = 0;  // a run sees no other marks: the tree over these
  for (std::size_t q = 0; q < a.states(); ++q) {
    for (Letter l = 0; l < a.letters(); ++l) used |= a.marks(q, l);
  }
  const std::vector<TreeNode> tree = zielonka_tree(a.acceptance(), used);
  std::size_t deepest = 0;
  for (const TreeNode& n : tree) deepest = std::max(deepest, n.depth);
  // Depth d gets priority deepest - d + e: even exactly where its node accepts (acceptance
  // alternates with depth), greater for shallower nodes (the smallest depth decides).
  const std::size_t e = ((deepest % 2 == 0) == tree[0].accepting) ? 0 : 1;
  const auto priority = [&](std::size_t node) { return static_cast<unsigned>(deepest - tree[node].depth + e); };
  // One step of the tree automaton from leaf l reading m: the next leaf and the priority.
  const auto step = [&](std::size_t l, MarkSet m) {
    std::size_t n = l, below = l;
    while ((m & ~tree[n].label) != 0) {
      below = n;
      n = tree[n].parent;
    }
    if (n == l) return std::make_pair(l, priority(n));
    const std::vector<std::size_t>& children = tree[n].children;
    const auto at = std::find(children.begin(), children.end(), below);
    const std::size_t next = at + 1 == children.end() ? children.front() : *(at + 1);
    return std::make_pair(leftmost_leaf(tree, next), priority(n));
  };
  // Product states reached from (initial, leftmost leaf), numbered as found.
  std::map<std::pair<std::size_t, std::size_t>, std::size_t> index;
  std::vector<std::pair<std::size_t, std::size_t>> states;
  struct Edge {
    std::size_t from;
    Letter letter;
    std::pair<std::size_t, std::size_t> to;
    unsigned priority;
  };
  std::vector<Edge> edges;
  const auto number = [&](std::pair<std::size_t, std::size_t> s) {
    const auto [it, fresh] = index.emplace(s, states.size());
    if (fresh) {
      states.push_back(s);
      if (states.size() > (std::size_t{1} << 16))
        throw Error(fmt::format("the parity automaton of '{}' would have more than {} states", a.acceptance().to_hoa(),
                                std::size_t{1} << 16));
    }
    return it->second;
  };
  number({a.initial(), leftmost_leaf(tree, 0)});
  for (std::size_t i = 0; i < states.size(); ++i) {
    const auto [q, leaf] = states[i];
    for (Letter l = 0; l < a.letters(); ++l) {
      const auto [next_leaf, p] = step(leaf, a.marks(q, l));
      const std::pair<std::size_t, std::size_t> to{a.next(q, l), next_leaf};
      number(to);
      edges.push_back({i, l, to, p});
    }
  }
  unsigned top = 0;
  for (const Edge& edge : edges) top = std::max(top, edge.priority);
  OmegaAutomaton out(a.propositions(), states.size());
  out.set_acceptance(parity_max_even(top), top + 1);
  out.set_initial(0);
  for (std::size_t i = 0; i < states.size(); ++i) {
    const std::string& name = a.state_name(states[i].first);
    out.set_state_name(
        i, fmt::format("{} / leaf {}", name.empty() ? std::to_string(states[i].first) : name, states[i].second));
  }
  for (const Edge& edge : edges)
    out.set_transition(edge.from, edge.letter, index.at(edge.to), MarkSet{1} << edge.priority);
  return out;
}

}  // namespace sense
