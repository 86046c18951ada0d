#pragma once
// BooleanNetlist: a multi-rooted network of multiplexers over numbered boolean
// inputs, the form in which code generators receive a controller's boolean
// functions (DESIGN.md 7). Each node is `input ? high : low`, made once
// (hash-consed), so a sub-function used by several outputs, or twice by one,
// exists once. Nodes are numbered children first: node i refers only to
// constants and to nodes below i, so emitting them in order never needs a
// forward reference. No BuDDy in here: backends see plain data.
#include <sense/export.hpp>

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace sense {

class SENSE_API BooleanNetlist {
 public:
  // 0 is false, 1 is true, n + 2 is node n.
  using Ref = std::uint32_t;
  static constexpr Ref zero = 0;
  static constexpr Ref one = 1;

  struct Node {
    std::uint32_t input = 0;  // the input it tests
    Ref low = zero;  // its value when the input is 0
    Ref high = zero;  // ... and when it is 1
  };
  struct Output {
    std::string name;
    Ref ref = zero;
  };

  explicit BooleanNetlist(std::size_t inputs = 0) : inputs_(inputs) {}

  static bool is_constant(Ref r) noexcept { return r < 2; }
  static std::size_t node_index(Ref r) noexcept { return r - 2; }
  static Ref node_ref(std::size_t index) noexcept { return static_cast<Ref>(index + 2); }

  // The node `input ? high : low` (an existing one if made before; `low`
  // itself if low == high). Throws sense::Error(internal) for an input out of
  // range or a reference to a node not made yet.
  Ref mux(std::uint32_t input, Ref low, Ref high);
  void add_output(std::string name, Ref ref);

  std::size_t inputs() const noexcept { return inputs_; }
  const std::vector<Node>& nodes() const noexcept { return nodes_; }
  const Node& node(Ref r) const { return nodes_.at(node_index(r)); }
  const std::vector<Output>& outputs() const noexcept { return outputs_; }
  const Output& output(std::string_view name) const;  // throws sense::Error(internal) if absent

  // The value of `r` for the given input values (one per input).
  bool evaluate(Ref r, const std::vector<bool>& values) const;

 private:
  struct KeyHash {
    std::size_t operator()(const Node& n) const noexcept {
      return (static_cast<std::size_t>(n.input) * 0x9E3779B97F4A7C15ull) ^ (static_cast<std::size_t>(n.low) << 21) ^
          n.high;
    }
  };
  struct KeyEqual {
    bool operator()(const Node& a, const Node& b) const noexcept {
      return a.input == b.input && a.low == b.low && a.high == b.high;
    }
  };
  std::size_t inputs_ = 0;
  std::vector<Node> nodes_;
  std::vector<Output> outputs_;
  std::unordered_map<Node, Ref, KeyHash, KeyEqual> made_;
};

}  // namespace sense
