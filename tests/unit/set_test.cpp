#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/set.hpp>

#include "test_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

namespace sense {
namespace {

TEST(Set, CountsOnlyValidCodes) {
  const auto layout = test::plant_layout(test::box_grid({5, 3}), test::box_grid({3}));
  const Space x{layout->ref("x")};
  EXPECT_EQ(Set::all(layout, x).count(), 15);  // 32 codes, 15 grid points
  const std::uint64_t p[] = {4, 2};
  const Set one = Set::point(layout, x, p);
  EXPECT_EQ(one.count(), 1);
  EXPECT_EQ(one.complement().count(), 14);
  EXPECT_TRUE((one.complement() & one).is_empty());
  EXPECT_EQ(one.complement().complement(), one);
  const Space xu{layout->ref("x"), layout->ref("u")};
  EXPECT_EQ(Set::all(layout, xu).count(), 45);
  // A raw BDD with invalid codes in it is cut down to the valid ones.
  EXPECT_EQ(Set(layout, x, bddtrue).count(), 15);
}

TEST(Set, CountsAreExactBeyondSixtyFourBits) {
  const std::uint64_t n = (std::uint64_t{1} << 40) + 3;
  LayoutBuilder b;
  b.grid("X", test::box_grid({n, n})).slot("x", "X");
  const auto layout = b.build(Context::get());
  const Count expected = Count(n) * Count(n);
  EXPECT_EQ(Set::all(layout, {layout->ref("x")}).count(), expected);
  EXPECT_GT(expected, Count(std::numeric_limits<std::uint64_t>::max()));
}

TEST(Set, ElementsComeInLexicographicOrder) {
  const auto layout = test::plant_layout(test::box_grid({7, 6}), test::box_grid({3}));
  const Space x{layout->ref("x")};
  const std::uint64_t lo[] = {2, 1}, hi[] = {5, 3};
  const Set box = Set::box(layout, x, lo, hi);
  const auto elements = box.elements();
  ASSERT_EQ(elements.size(), 12u);
  EXPECT_TRUE(std::is_sorted(elements.begin(), elements.end()));
  EXPECT_EQ(elements.front(), (Element{2, 1}));
  EXPECT_EQ(elements.back(), (Element{5, 3}));
  EXPECT_EQ(box.elements(3), (std::vector<Element>{{2, 1}, {2, 2}, {2, 3}}));
  EXPECT_TRUE(box.contains(Element{3, 2}));
  EXPECT_FALSE(box.contains(Element{1, 2}));
}

// Differential test against a brute-force model: random sets of a
// three-component space, all operations compared with std::set.
TEST(Set, AgreesWithBruteForceOnRandomSets) {
  const auto layout = test::plant_layout(test::box_grid({5, 3}), test::box_grid({3}));
  const Space xu{layout->ref("x"), layout->ref("u")};
  std::vector<Element> universe;
  for (std::uint64_t a = 0; a < 5; ++a)
    for (std::uint64_t b = 0; b < 3; ++b)
      for (std::uint64_t c = 0; c < 3; ++c) universe.push_back({a, b, c});
  std::mt19937_64 rng(42);
  for (int round = 0; round < 50; ++round) {
    std::set<Element> a, b;
    Set sa = Set::empty(layout, xu), sb = Set::empty(layout, xu);
    for (const Element& e : universe) {
      if (rng() % 3 == 0) {
        a.insert(e);
        sa = sa | Set::point(layout, xu, e);
      }
      if (rng() % 2 == 0) {
        b.insert(e);
        sb = sb | Set::point(layout, xu, e);
      }
    }
    EXPECT_EQ(sa.count(), a.size());
    EXPECT_EQ(sa.elements(), std::vector<Element>(a.begin(), a.end()));
    std::set<Element> uni = a, inter, diff, comp;
    uni.insert(b.begin(), b.end());
    for (const Element& e : a) (b.count(e) ? inter : diff).insert(e);
    for (const Element& e : universe)
      if (!a.count(e)) comp.insert(e);
    EXPECT_EQ((sa | sb).elements(), std::vector<Element>(uni.begin(), uni.end()));
    EXPECT_EQ((sa & sb).elements(), std::vector<Element>(inter.begin(), inter.end()));
    EXPECT_EQ((sa - sb).elements(), std::vector<Element>(diff.begin(), diff.end()));
    EXPECT_EQ(sa.complement().elements(), std::vector<Element>(comp.begin(), comp.end()));

    // exists u / forall u, over valid input codes only.
    std::set<Element> ex, all;
    for (std::uint64_t p = 0; p < 5; ++p) {
      for (std::uint64_t q = 0; q < 3; ++q) {
        int hits = 0;
        for (std::uint64_t c = 0; c < 3; ++c) hits += static_cast<int>(a.count({p, q, c}));
        if (hits > 0) ex.insert({p, q});
        if (hits == 3) all.insert({p, q});
      }
    }
    const Set se = sa.exists({layout->ref("u")});
    const Set sf = sa.forall({layout->ref("u")});
    EXPECT_EQ(se.space(), Space{layout->ref("x")});
    EXPECT_EQ(se.elements(), std::vector<Element>(ex.begin(), ex.end()));
    EXPECT_EQ(sf.elements(), std::vector<Element>(all.begin(), all.end()));
  }
}

TEST(Set, RenameAndProduct) {
  const auto layout = test::plant_layout(test::box_grid({4, 4}), test::box_grid({2}));
  const Space x{layout->ref("x")};
  const std::uint64_t p[] = {1, 3};
  const Set s = Set::point(layout, x, p);
  const Set primed = s.rename({{layout->ref("x"), layout->ref("x", Copy::next)}});
  EXPECT_EQ(primed.space(), Space{layout->ref("x", Copy::next)});
  EXPECT_EQ(primed.elements(), (std::vector<Element>{{1, 3}}));
  const Set pair = s.product(Set::all(layout, {layout->ref("u")}));
  EXPECT_EQ(pair.space(), (Space{layout->ref("x"), layout->ref("u")}));
  EXPECT_EQ(pair.elements(), (std::vector<Element>{{1, 3, 0}, {1, 3, 1}}));
}

TEST(Set, MismatchedSpacesAreInternalErrors) {
  const auto layout = test::plant_layout(test::box_grid({4}), test::box_grid({2}));
  const Set a = Set::all(layout, {layout->ref("x")});
  const Set b = Set::all(layout, {layout->ref("u")});
  EXPECT_THROW(a | b, Error);
  // A function outside its space is refused.
  EXPECT_THROW(Set(layout, {layout->ref("x")}, bdd_ithvar(layout->slot(1).domains[0].current[0])), Error);
}

}  // namespace
}  // namespace sense
