#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/layout.hpp>
#include <sense/set.hpp>

#include "test_util.hpp"

#include <gtest/gtest.h>

namespace sense {
namespace {

TEST(Layout, PlantOrderInterleavesNextAboveCurrentMostSignificantFirstInputsBelow) {
  const auto layout = test::plant_layout(test::box_grid({4, 3}), test::box_grid({2}));
  std::vector<std::string> names;
  for (std::size_t i = 0; i < layout->variables().size(); ++i) names.push_back(layout->variable_name(i));
  const std::vector<std::string> expected = {"x'[0].1", "x[0].1",  "x'[0].0", "x[0].0", "x'[1].1",
                                             "x[1].1",  "x'[1].0", "x[1].0",  "u[0].0"};
  EXPECT_EQ(names, expected);
}

TEST(Layout, NcsGroupInterleavesAllSlotsOfADimensionBitByBit) {
  LayoutBuilder b;
  b.grid("X", test::box_grid({4})).grid("U", test::box_grid({2}));
  b.slot("x1", "X", {"x", true}).slot("x2", "X", {"x", true}).slot("u1", "U", {"u", true});
  const auto layout = b.build(Context::get());
  std::vector<std::string> names;
  for (std::size_t i = 0; i < layout->variables().size(); ++i) names.push_back(layout->variable_name(i));
  const std::vector<std::string> expected = {"x1'[0].1", "x1[0].1",  "x2'[0].1", "x2[0].1",  "x1'[0].0",
                                             "x1[0].0",  "x2'[0].0", "x2[0].0",  "u1'[0].0", "u1[0].0"};
  EXPECT_EQ(names, expected);
  // Variables are contiguous and in index order: the order is the layout's.
  for (std::size_t i = 0; i < layout->variables().size(); ++i) {
    EXPECT_EQ(layout->variable(i), layout->first_variable() + static_cast<int>(i));
    EXPECT_EQ(bdd_var2level(layout->variable(i)) - bdd_var2level(layout->first_variable()), static_cast<int>(i));
  }
}

TEST(Layout, AnAxisOrderPermutesTheAxesOfAGroupAndItsGuests) {
  LayoutBuilder b;
  b.grid("X", test::box_grid({2, 2, 2})).grid("U", test::box_grid({2, 2, 2}));
  b.slot("x1", "X", {"x", false}).slot("a", "U", {"u", false});
  b.interleave("x", "u").axis_order("x", {0, 2, 1});
  const auto layout = b.build(Context::get());
  std::vector<std::string> names;
  for (std::size_t i = 0; i < layout->variables().size(); ++i) names.push_back(layout->variable_name(i));
  const std::vector<std::string> expected = {"x1[0].0", "a[0].0", "x1[2].0", "a[2].0", "x1[1].0", "a[1].0"};
  EXPECT_EQ(names, expected);
  ASSERT_EQ(layout->axis_orders().size(), 1u);
  EXPECT_THROW(LayoutBuilder().axis_order("x", {0, 0, 1}), Error);
  LayoutBuilder wrong;
  wrong.grid("X", test::box_grid({2, 2})).slot("x1", "X", {"x", false}).axis_order("x", {0, 2, 1});
  EXPECT_THROW(wrong.build(Context::get()), Error);
}

// The sent actions below the states: the oldest first, each slot's bits together, the action at
// the bottom; interleaved: one group, placed axis by axis with the states.
TEST(Layout, SentActionsGoOldestFirstAndTheActionLast) {
  LayoutBuilder below;
  below.grid("X", test::box_grid({2})).grid("U", test::box_grid({4}));
  below.slot("y", "X", {"x", true}).actions("U", "w", 2, false);
  const auto layout = below.build(Context::get());
  std::vector<std::string> names;
  for (std::size_t i = 0; i < layout->variables().size(); ++i) names.push_back(layout->variable_name(i));
  const std::vector<std::string> expected = {"y'[0].0",  "y[0].0",  "w2'[0].1", "w2[0].1", "w2'[0].0", "w2[0].0",
                                             "w1'[0].1", "w1[0].1", "w1'[0].0", "w1[0].0", "a[0].1",   "a[0].0"};
  EXPECT_EQ(names, expected);
  LayoutBuilder interleaved;
  interleaved.grid("X", test::box_grid({2, 2})).grid("U", test::box_grid({2, 2}));
  interleaved.slot("y", "X", {"x", false}).interleave("x", "u").actions("U", "w", 1, true);
  const auto mixed = interleaved.build(Context::get());
  names.clear();
  for (std::size_t i = 0; i < mixed->variables().size(); ++i) names.push_back(mixed->variable_name(i));
  const std::vector<std::string> axis_by_axis = {"y[0].0", "a[0].0", "w1'[0].0", "w1[0].0",
                                                 "y[1].0", "a[1].0", "w1'[1].0", "w1[1].0"};
  EXPECT_EQ(names, axis_by_axis);
}

TEST(Layout, DomainsMapBitsToVariablesLeastSignificantFirst) {
  const auto layout = test::plant_layout(test::box_grid({5}), test::box_grid({3}));
  const Domain& d = layout->slot(0).domains[0];
  EXPECT_EQ(d.bits, 3);
  EXPECT_EQ(d.size, 5u);
  // Most significant bit on top: bit 2 has the smallest variable index.
  EXPECT_LT(d.current[2], d.current[1]);
  EXPECT_LT(d.current[1], d.current[0]);
  EXPECT_EQ(d.next[2] + 1, d.current[2]);
}

TEST(Layout, PointAndValidCodes) {
  const auto layout = test::plant_layout(test::box_grid({5}), test::box_grid({3}));
  const SlotRef x = layout->ref("x");
  const bdd valid = layout->valid(x);
  for (std::uint64_t k = 0; k < 8; ++k) {
    // Encode the raw code by hand (point() refuses invalid codes).
    bdd code = bddtrue;
    for (int j = 0; j < 3; ++j)
      code &= ((k >> j) & 1) ? bdd_ithvar(layout->slot(0).domains[0].current[j])
                             : bdd_nithvar(layout->slot(0).domains[0].current[j]);
    EXPECT_EQ((code & valid) != bddfalse, k < 5) << k;
    if (k < 5) {
      const std::uint64_t idx[] = {k};
      EXPECT_EQ(layout->point(x, idx), code);
    }
  }
  const std::uint64_t bad[] = {5};
  EXPECT_EQ(layout->point(x, bad), bddfalse);
}

TEST(Layout, IntervalsAreExactForEveryBound) {
  const auto layout = test::plant_layout(test::box_grid({13}), test::box_grid({2}));
  const SlotRef x = layout->ref("x");
  for (std::uint64_t lo = 0; lo < 13; ++lo) {
    for (std::uint64_t hi = 0; hi < 13; ++hi) {
      const bdd in = layout->interval(x, 0, lo, hi);
      for (std::uint64_t k = 0; k < 13; ++k) {
        const std::uint64_t idx[] = {k};
        EXPECT_EQ((layout->point(x, idx) & in) != bddfalse, lo <= k && k <= hi) << lo << " " << hi << " " << k;
      }
    }
  }
}

TEST(Layout, RenamingSwapsCopies) {
  const auto layout = test::plant_layout(test::box_grid({6, 6}), test::box_grid({2}));
  const std::uint64_t idx[] = {4, 1};
  const bdd p = layout->point(layout->ref("x"), idx);
  const Renaming to_next = layout->renaming({{layout->ref("x"), layout->ref("x", Copy::next)}});
  EXPECT_EQ(to_next.apply(p), layout->point(layout->ref("x", Copy::next), idx));
}

// The estimate that refuses a hopeless layout up front (issue 19, finding 8) follows the real
// size of the valid codes: within a factor 4 for every number of interleaved slots tried.
TEST(Layout, TheValidCodesEstimateFollowsTheirSize) {
  for (std::size_t k = 1; k <= 10; ++k) {
    LayoutBuilder b;
    b.grid("X", test::box_grid({3, 5})).grid("F", test::box_grid({4}));
    for (std::size_t i = 1; i <= k; ++i) b.slot("x" + std::to_string(i), "X", {"x", true});
    for (std::size_t i = 1; i <= k; ++i) b.slot("f" + std::to_string(i), "F", {"f", true});
    const auto layout = b.build(Context::get());
    Space state;
    for (std::size_t i = 0; i < layout->slots().size(); ++i) state.push_back({i, Copy::current});
    const double actual = bdd_nodecount(layout->valid(state));
    const double estimate = layout->valid_nodes_estimate(state);
    EXPECT_GE(estimate, actual / 4) << k << " slots";
    EXPECT_LE(estimate, actual * 4) << k << " slots";
  }
}

// Regression (issue 19, finding 8): delays of 30 on a small robot ran out of memory after
// minutes with no word. The layout of 60 slots whose valid codes cannot fit is refused at once.
TEST(Layout, ALayoutWhoseValidCodesCannotFitIsRefused) {
  LayoutBuilder b;
  b.grid("U", test::box_grid({3, 3}));
  for (std::size_t i = 1; i <= 60; ++i) b.slot("u" + std::to_string(i), "U", {"u", true});
  try {
    b.build(Context::get());
    FAIL() << "built";
  } catch (const Error& e) {
    EXPECT_EQ(e.category(), ErrorCategory::resource);
    EXPECT_NE(std::string(e.what()).find("valid codes alone take about"), std::string::npos) << e.what();
  }
}

TEST(Layout, UnknownSlotIsAnError) {
  const auto layout = test::plant_layout(test::box_grid({2}), test::box_grid({2}));
  EXPECT_THROW(layout->slot_index("y"), Error);
  EXPECT_THROW(layout->vars(layout->ref("u", Copy::next)), Error);
}

}  // namespace
}  // namespace sense
