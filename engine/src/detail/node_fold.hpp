#pragma once
// NodeFold: a bottom-up fold over the nodes of BDDs, with one memo shared by
// every root it folds (a netlist shares the nodes of all its outputs).
//
// The rule it keeps (docs/architecture.md, "Raw node indices"): a raw node
// index names the same node only while that node is reachable from a
// referenced root. Once the last handle on a BDD is gone, the next garbage
// collection may free its nodes, and a later operation reuses their indices
// for other functions; a memo keyed by index would then answer for the wrong
// function. (That was codegen's bug: the output functions were temporaries,
// and on a table that collected between two outputs the netlist took nodes of
// the first for the second.) A NodeFold holds a handle on every root it
// folded for as long as it lives, so every index in its memo stays the node
// it was. Node indices also survive table resizes (BuDDy grows the table in
// place and never moves a node) and would not survive reordering, which the
// engine never enables.
#include <sense/bdd.hpp>

#include <cstddef>
#include <unordered_map>
#include <utility>
#include <vector>

namespace sense::detail {

// leaf(bool) -> V for the constants; combine(int node, const V& low, const V& high) -> V
// for an inner node (node is for bdd_var/bdd_low/bdd_high queries, never kept).
// Neither may create BDD nodes: that is not unsafe (the roots are held) but it
// would be slow and nothing needs it.
template <class V, class Leaf, class Combine>
class NodeFold {
 public:
  NodeFold(Leaf leaf, Combine combine) : leaf_(std::move(leaf)), combine_(std::move(combine)) {}

  V operator()(const bdd& root) {
    roots_.push_back(root);
    return visit(root.id());
  }

  // Inner nodes folded so far.
  std::size_t size() const noexcept { return memo_.size(); }

 private:
  V visit(int node) {
    if (node <= 1) return leaf_(node == 1);
    if (const auto it = memo_.find(node); it != memo_.end()) return it->second;
    const V low = visit(bdd_low(node));
    const V high = visit(bdd_high(node));
    V result = combine_(node, low, high);
    memo_.emplace(node, result);
    return result;
  }

  Leaf leaf_;
  Combine combine_;
  std::vector<bdd> roots_;
  std::unordered_map<int, V> memo_;
};

template <class V, class Leaf, class Combine>
NodeFold<V, Leaf, Combine> make_node_fold(Leaf leaf, Combine combine) {
  return NodeFold<V, Leaf, Combine>(std::move(leaf), std::move(combine));
}

}  // namespace sense::detail
