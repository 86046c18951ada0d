// Differential tests of the BDD engine against the explicit engine on many
// small random systems: conversion both ways, counts, image and preimage.
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/explicit_system.hpp>
#include <sense/relation.hpp>

#include "test_util.hpp"

#include <gtest/gtest.h>

#include <random>

namespace sense {
namespace {

struct Case {
  std::vector<std::uint64_t> state_axes;
  std::vector<std::uint64_t> input_axes;
  int max_successors;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << "states";
  for (auto n : c.state_axes) *os << "_" << n;
  *os << "_inputs";
  for (auto n : c.input_axes) *os << "_" << n;
}

class ExplicitBdd : public ::testing::TestWithParam<Case> {};

std::vector<bool> from_set(const Set& s, const Grid& g) {
  std::vector<bool> out(g.points(), false);
  for (const Element& e : s.elements()) out[g.flat(e)] = true;
  return out;
}

TEST_P(ExplicitBdd, RoundTripAndOperatorsAgree) {
  const Case c = GetParam();
  const Grid gx = test::box_grid(c.state_axes), gu = test::box_grid(c.input_axes);
  const auto layout = test::plant_layout(gx, gu);
  const std::size_t x = layout->slot_index("x"), u = layout->slot_index("u");
  std::mt19937_64 rng(gx.points() * 131 + gu.points());
  for (int round = 0; round < 10; ++round) {
    const ExplicitSystem sys = test::random_system(rng, gx.points(), gu.points(), c.max_successors);
    const Relation rel = sys.to_relation(layout, x, u, x);
    EXPECT_EQ(rel.count(), sys.transitions());
    const ExplicitSystem back = ExplicitSystem::from_relation(rel);
    ASSERT_EQ(back, sys);

    // Every transition of the BDD is one of the explicit ones, and vice versa.
    const Set all = rel.as_set();
    std::uint64_t seen = 0;
    all.for_each([&](const Element& e) {
      const std::size_t dx = gx.dimension(), du = gu.dimension();
      const auto succ = sys.successors(gx.flat({e.data(), dx}), gu.flat({e.data() + dx, du}));
      EXPECT_NE(std::find(succ.begin(), succ.end(), gx.flat({e.data() + dx + du, dx})), succ.end());
      ++seen;
      return true;
    });
    EXPECT_EQ(seen, sys.transitions());

    // image / preimage on random sets
    std::vector<bool> pick(gx.points());
    Set s = Set::empty(layout, {layout->ref("x")});
    std::vector<std::uint64_t> idx(gx.dimension());
    for (std::uint64_t id = 0; id < gx.points(); ++id) {
      pick[id] = rng() % 4 == 0;
      if (pick[id]) {
        gx.unflat(id, idx);
        s = s | Set::point(layout, {layout->ref("x")}, idx);
      }
    }
    EXPECT_EQ(from_set(rel.image(s), gx), sys.post(pick));
    EXPECT_EQ(from_set(rel.preimage(s), gx), sys.pre_exists(pick));
    const Set pairs = rel.preimage_pairs(s);
    const std::vector<bool> expected_pairs = sys.pre_pairs(pick);
    std::vector<bool> got_pairs(expected_pairs.size(), false);
    for (const Element& e : pairs.elements()) {
      got_pairs[gx.flat({e.data(), gx.dimension()}) * gu.points() +
                gu.flat({e.data() + gx.dimension(), gu.dimension()})] = true;
    }
    EXPECT_EQ(got_pairs, expected_pairs);
    // domain: pairs with a successor
    std::uint64_t with_successor = 0;
    for (std::uint64_t r = 0; r + 1 < sys.offsets().size(); ++r)
      with_successor += sys.offsets()[r + 1] > sys.offsets()[r];
    EXPECT_EQ(rel.domain().count(), with_successor);
  }
}

INSTANTIATE_TEST_SUITE_P(RandomSystems, ExplicitBdd,
                         ::testing::Values(Case{{3}, {2}, 2}, Case{{5}, {3}, 3}, Case{{4, 3}, {2}, 2},
                                           Case{{7, 5}, {3, 2}, 3}, Case{{2, 3, 3}, {5}, 4}, Case{{16}, {4}, 6},
                                           Case{{9, 9}, {3}, 1}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           std::string name = "s";
                           for (auto n : info.param.state_axes) name += std::to_string(n) + "x";
                           name.back() = '_';
                           name += "u";
                           for (auto n : info.param.input_axes) name += std::to_string(n);
                           return name;
                         });

TEST(ExplicitSystem, ValidatesItsArrays) {
  EXPECT_THROW(ExplicitSystem(2, 1, {0, 1}, {0}), Error);  // too few offsets
  EXPECT_THROW(ExplicitSystem(2, 1, {0, 1, 1}, {2}), Error);  // target out of range
  EXPECT_THROW(ExplicitSystem(2, 1, {0, 2, 1}, {0}), Error);  // not monotone
  EXPECT_NO_THROW(ExplicitSystem(2, 1, {0, 1, 1}, {1}));
  EXPECT_THROW(ExplicitSystem::from_transitions(2, 1, {{0, 1, 0}}), Error);
}

TEST(ExplicitSystem, RefusesWhatCannotFitBeforeAllocating) {
  try {
    ExplicitSystem::from_transitions(std::uint64_t{1} << 40, 1 << 10, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.category(), ErrorCategory::resource);
    EXPECT_NE(std::string(e.what()).find("needs about"), std::string::npos) << e.what();
  }
}

TEST(ExplicitSystem, DeduplicatesTransitions) {
  const ExplicitSystem s = ExplicitSystem::from_transitions(3, 2, {{1, 1, 2}, {1, 1, 2}, {0, 0, 0}, {1, 1, 0}});
  EXPECT_EQ(s.transitions(), 3u);
  const auto succ = s.successors(1, 1);
  EXPECT_EQ(std::vector<std::uint64_t>(succ.begin(), succ.end()), (std::vector<std::uint64_t>{0, 2}));
}

}  // namespace
}  // namespace sense
