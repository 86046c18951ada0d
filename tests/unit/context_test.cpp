#include <sense/bdd.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>

#include <gtest/gtest.h>

namespace sense {
namespace {

TEST(Context, BuddyErrorsBecomeExceptionsInsteadOfExit) {
  Context::get();
  try {
    (void)bdd_ithvar(bdd_varnum() + 1000);
    FAIL() << "no exception";
  } catch (const BddError& e) {
    EXPECT_EQ(e.code(), BDD_VAR);
    EXPECT_EQ(e.category(), ErrorCategory::internal);
  }
}

TEST(Context, InitialisingTwiceIsRefused) {
  Context::get();
  EXPECT_THROW(Context::init(), Error);
}

// f = OR_i (a_i & b_i) with all a's above all b's needs about 2^n nodes.
bdd bad_order_function(int first, int n) {
  bdd f = bddfalse;
  for (int i = 0; i < n; ++i) f |= bdd_ithvar(first + i) & bdd_ithvar(first + n + i);
  return f;
}

TEST(Context, NodeLimitIsARecoverableResourceError) {
  Context& ctx = Context::get();
  const int first = ctx.allocate_variables(40);
  ctx.set_node_limit(static_cast<std::size_t>(bdd_getallocnum()) + 1);
  try {
    const bdd big = bad_order_function(first, 20);
    FAIL() << "no exception, " << bdd_nodecount(big) << " nodes";
  } catch (const BddError& e) {
    EXPECT_EQ(e.code(), BDD_NODENUM);
    EXPECT_EQ(e.category(), ErrorCategory::resource);
    EXPECT_NE(std::string(e.what()).find("node limit"), std::string::npos);
  }
  // The context stays usable: small work under the limit, large work without it.
  const bdd small = bad_order_function(first, 4);
  EXPECT_EQ(bdd_nodecount(small), 30);
  ctx.set_node_limit(0);
  const bdd big = bad_order_function(first, 16);
  EXPECT_GT(bdd_nodecount(big), 1 << 16);
  EXPECT_EQ(bdd_satcountset(big & !big, bdd_ithvar(first)), 0.0);
}

TEST(Context, LimitBelowTheTableIsAUsageError) {
  Context& ctx = Context::get();
  try {
    ctx.set_node_limit(10);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.category(), ErrorCategory::usage);
  }
}

TEST(Context, AllocatesContiguousVariables) {
  Context& ctx = Context::get();
  const int before = ctx.variable_count();
  const int first = ctx.allocate_variables(5);
  EXPECT_EQ(first, before);
  EXPECT_EQ(ctx.allocate_variables(3), before + 5);
  EXPECT_EQ(ctx.variable_count(), before + 8);
  EXPECT_GE(ctx.stats().allocated_nodes, 1u << 16);
}

}  // namespace
}  // namespace sense
