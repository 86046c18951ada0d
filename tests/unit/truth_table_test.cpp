// detail/truth_table: a BDD to its truth table and back, whole and in chunks. The chunked
// construction fills the next chunk on another thread while it makes the last one's BDD
// (chunks of 2^16 entries and more), so the tests run chunk sizes on both sides of that.
#include <sense/context.hpp>

#include "detail/truth_table.hpp"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <vector>

namespace sense {
namespace {

constexpr int vars = 20;

// A random union of cubes over `count` variables from `first`, two thirds of each cube's literals free.
bdd random_function(std::mt19937_64& rng, int first, int count) {
  std::uniform_int_distribution<int> literal(0, 5), cubes(1, 40);
  bdd f = bddfalse;
  for (int c = cubes(rng); c > 0; --c) {
    bdd cube = bddtrue;
    for (int i = 0; i < count; ++i) {
      const int k = literal(rng);
      if (k == 0) cube &= bdd_ithvar(first + i);
      if (k == 1) cube &= bdd_nithvar(first + i);
    }
    f |= cube;
  }
  return f;
}

std::vector<int> variables_from(int first, int count) {
  std::vector<int> v;
  for (int i = 0; i < count; ++i) v.push_back(first + i);
  return v;
}

TEST(TruthTable, ATableAndItsBddAreTheSameFunction) {
  const int first = Context::get().allocate_variables(vars);
  const std::vector<int> sorted = variables_from(first, vars);
  std::mt19937_64 rng(71);
  for (int round = 0; round < 20; ++round) {
    const bdd f = random_function(rng, first, vars);
    const detail::TruthTable table = detail::truth_table_of(f, sorted);
    ASSERT_EQ(detail::bdd_of(table), f) << "round " << round;
    // The same table in chunks: 2^6 (one word), 2^12 (one block), 2^16 and 2^18 (filled ahead on
    // another thread), and the whole table as one chunk.
    for (const int c : {6, 12, 16, 18, vars}) {
      int calls = 0;
      std::uint64_t last = 0;
      const bdd made = detail::bdd_of_chunks(sorted, c, [&](std::uint64_t prefix, detail::TableChunk& chunk) {
        EXPECT_TRUE(chunk.empty()) << "a chunk comes clear";
        if (calls > 0) EXPECT_EQ(prefix, last + 1) << "chunks in order";
        last = prefix;
        ++calls;
        const std::uint64_t size = std::uint64_t{1} << c;
        for (std::uint64_t i = 0; i < size; ++i) {
          if (table.test(prefix * size + i)) chunk.set(i);
        }
      });
      EXPECT_EQ(made, f) << "round " << round << ", chunks of 2^" << c;
      EXPECT_EQ(calls, 1 << (vars - c));
    }
  }
}

// A fill that fails half-way (on the thread ahead, for chunks of 2^16): the error reaches the
// caller and every node the construction held is released (the next collection frees them).
TEST(TruthTable, AFillThatFailsLeavesNoNodeHeld) {
  const int first = Context::get().allocate_variables(vars);
  const std::vector<int> sorted = variables_from(first, vars);
  std::mt19937_64 rng(72);
  const bdd f = random_function(rng, first, vars);
  const detail::TruthTable table = detail::truth_table_of(f, sorted);
  bdd_gbc();
  const int live_before = bdd_getnodenum();
  for (const int c : {12, 16}) {
    EXPECT_THROW(detail::bdd_of_chunks(sorted, c,
                                       [&](std::uint64_t prefix, detail::TableChunk& chunk) {
                                         if (prefix == 5) throw std::runtime_error("fill failed");
                                         const std::uint64_t size = std::uint64_t{1} << c;
                                         for (std::uint64_t i = 0; i < size; ++i) {
                                           if (table.test(prefix * size + i)) chunk.set(i);
                                         }
                                       }),
                 std::runtime_error)
        << "chunks of 2^" << c;
    bdd_gbc();
    EXPECT_EQ(bdd_getnodenum(), live_before) << "chunks of 2^" << c;
  }
}

}  // namespace
}  // namespace sense
