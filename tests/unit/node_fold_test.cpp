// detail::NodeFold keeps its memo right across garbage collections: it holds
// every root it folded, so no index in the memo is freed and reused for another
// function (the codegen defect it replaced: a netlist memo keyed by the nodes of
// dead temporaries). The test drops each function after folding it, makes
// garbage and collects; a fold that did not hold its roots hands the truth table
// of a dead function to the next one that reuses its nodes.
#include <sense/context.hpp>

#include "detail/buddy_internals.hpp"
#include "detail/node_fold.hpp"

#include <gtest/gtest.h>

#include <bitset>
#include <random>

namespace sense {
namespace {

constexpr int vars = 10;
using Table = std::bitset<1 << vars>;  // bit a: the value at assignment a (variable i is bit i of a)

bdd random_function(std::mt19937_64& rng, int first) {
  std::uniform_int_distribution<int> coin(0, 2), cubes(1, 12);
  bdd f = bddfalse;
  for (int c = cubes(rng); c > 0; --c) {
    bdd cube = bddtrue;
    for (int i = 0; i < vars; ++i) {
      const int k = coin(rng);
      if (k == 1) cube &= bdd_ithvar(first + i);
      if (k == 2) cube &= bdd_nithvar(first + i);
    }
    f |= cube;
  }
  return f;
}

Table truth_table(const bdd& f, int first) {
  Table t;
  for (unsigned a = 0; a < t.size(); ++a) {
    bdd r = f;
    for (int i = 0; i < vars; ++i) r = bdd_restrict(r, (a >> i) & 1 ? bdd_ithvar(first + i) : bdd_nithvar(first + i));
    t[a] = r == bddtrue;
  }
  return t;
}

TEST(NodeFold, ItsMemoStaysRightAcrossCollections) {
  const int first = Context::get().allocate_variables(vars);
  Table var_mask[vars];
  for (int i = 0; i < vars; ++i) {
    for (unsigned a = 0; a < var_mask[i].size(); ++a) var_mask[i][a] = (a >> i) & 1;
  }
  auto fold = detail::make_node_fold<Table>([](bool one) { return one ? Table().set() : Table(); },
                                            [&](int node, const Table& low, const Table& high) {
                                              const Table& m = var_mask[bdd_var(node) - first];
                                              return (m & high) | (~m & low);
                                            });
  std::mt19937_64 rng(23);
  for (int round = 0; round < 200; ++round) {
    Table folded, expected;
    {
      const bdd f = random_function(rng, first);
      folded = fold(f);
      expected = truth_table(f, first);
    }  // f is gone: only the fold holds it now
    ASSERT_EQ(folded, expected) << "round " << round;
    for (int g = 0; g < 20; ++g) (void)random_function(rng, first);  // garbage
    bdd_gbc();
  }
  EXPECT_GT(fold.size(), 0u);
}

}  // namespace
}  // namespace sense
