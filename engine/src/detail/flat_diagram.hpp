#pragma once
// A BDD copied into a plain array, evaluated without BuDDy. Batched controller
// queries (controller_queries.hpp) run on several threads; BuDDy is not thread-safe (even reading a node
// through a `bdd` handle changes its reference count), so the queries read this
// copy instead. Index 0 is false, 1 is true.
#include <sense/bdd.hpp>

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace sense::detail {

class FlatDiagram {
 public:
  struct Node {
    int var = -1;  // BDD variable (terminals: -1)
    std::uint32_t low = 0, high = 0;
  };

  FlatDiagram() : nodes_{{}, {}} {}

  explicit FlatDiagram(const bdd& f) : FlatDiagram() {
    std::unordered_map<int, std::uint32_t> index{{bddfalse.id(), 0}, {bddtrue.id(), 1}};
    root_ = copy(f.id(), index);
  }

  std::uint32_t root() const noexcept { return root_; }
  std::size_t size() const noexcept { return nodes_.size(); }  // with the two terminals
  const Node& node(std::uint32_t i) const noexcept { return nodes_[i]; }
  static bool terminal(std::uint32_t i) noexcept { return i < 2; }

  // The value under an assignment of every variable (value_of[var] is 0 or 1).
  bool evaluate(const std::uint8_t* value_of) const noexcept {
    std::uint32_t i = root_;
    while (!terminal(i)) i = value_of[nodes_[i].var] ? nodes_[i].high : nodes_[i].low;
    return i == 1;
  }

 private:
  // Children before parents, without recursion (a BDD may be deep).
  std::uint32_t copy(int root, std::unordered_map<int, std::uint32_t>& index) {
    std::vector<int> stack{root};
    while (!stack.empty()) {
      const int r = stack.back();
      if (index.count(r)) {
        stack.pop_back();
        continue;
      }
      const int lo = ::bdd_low(r), hi = ::bdd_high(r);
      const auto l = index.find(lo), h = index.find(hi);
      if (l != index.end() && h != index.end()) {
        index.emplace(r, static_cast<std::uint32_t>(nodes_.size()));
        nodes_.push_back({::bdd_var(r), l->second, h->second});
        stack.pop_back();
        continue;
      }
      if (l == index.end()) stack.push_back(lo);
      if (h == index.end()) stack.push_back(hi);
    }
    return index.at(root);
  }

  std::vector<Node> nodes_;
  std::uint32_t root_ = 0;
};

}  // namespace sense::detail
