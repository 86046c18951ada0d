#pragma once
// NetlistBuilder: BDDs as a shared multiplexer netlist (codegen).
#include <sense/boolean_netlist.hpp>
#include <sense/error.hpp>

#include "detail/node_fold.hpp"

#include <fmt/format.h>

#include <cstdint>
#include <unordered_map>

namespace sense::detail {

// The netlist of BDDs over the state variables: each BDD node becomes one
// mux on the input its variable encodes (BDD canonicity makes the numbering
// depend on the functions only, not on node ids). The fold holds every
// function it converted: the callers pass temporaries, and a memo keyed by the
// nodes of a dead function would hand its muxes to whatever function reuses
// those nodes after a garbage collection (detail/node_fold.hpp).
class NetlistBuilder {
 public:
  NetlistBuilder(BooleanNetlist& netlist, std::unordered_map<int, std::uint32_t> input_of)
      : input_of_(std::move(input_of)),
        fold_([](bool one) { return one ? BooleanNetlist::one : BooleanNetlist::zero; },
              Combine{&netlist, &input_of_}) {}

  BooleanNetlist::Ref convert(const bdd& f) { return fold_(f); }

 private:
  struct Combine {
    BooleanNetlist* netlist;
    const std::unordered_map<int, std::uint32_t>* input_of;
    BooleanNetlist::Ref operator()(int node, BooleanNetlist::Ref low, BooleanNetlist::Ref high) const {
      const auto in = input_of->find(bdd_var(node));
      if (in == input_of->end()) {
        throw Error(
            fmt::format("internal: a generated function depends on BDD variable {}, which is no input", bdd_var(node)),
            ErrorCategory::internal);
      }
      return netlist->mux(in->second, low, high);
    }
  };
  using Leaf = BooleanNetlist::Ref (*)(bool);

  std::unordered_map<int, std::uint32_t> input_of_;
  detail::NodeFold<BooleanNetlist::Ref, Leaf, Combine> fold_;
};

}  // namespace sense::detail
