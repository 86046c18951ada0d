// The game's arena (the reduced state without the history slots) as
// specification plugins meet it: sets over the model's full state that only C
// ties to the history are taken as they are (a fixed point's winning set reused
// as the next one's target), others are a plugin's mistake with a clear message.
#include "ncs_util.hpp"
#include "test_util.hpp"

#include <sense/error.hpp>
#include <sense/game.hpp>
#include <sense/synthesis.hpp>

#include <gtest/gtest.h>

namespace sense {
namespace {

TEST(GameArena, AWinningSetIsAUsableTargetOfTheNextFixedPoint) {
  int reduced = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const PlantModel plant = test::small_plant(seed, {6}, {2});
    const NcsModel m = test::expand(plant, "prolonged", test::constant(2, 2), std::vector<std::uint64_t>{0});
    const Game game(m);
    reduced += game.reduced();
    const SynthesisResult safe = solve_safety(game, game.valid());
    // The winning set is over the model's full state (C ∧ f): as a target it means f on the arena.
    const SynthesisResult via_full = solve_reach(game, safe.winning, game.valid());
    const SynthesisResult via_arena = solve_reach(game, game.on_arena(safe.winning, "w"), game.valid());
    EXPECT_EQ(via_full.winning, via_arena.winning) << "seed " << seed;
    const SynthesisResult again = solve_recurrence(game, {safe.winning}, {"W"}, safe.winning);
    EXPECT_EQ(again.winning & !safe.winning, bddfalse) << "seed " << seed;
  }
  EXPECT_GT(reduced, 0);
}

TEST(GameArena, ASetThatReadsTheHistoryIsAPluginErrorNotAnInternalOne) {
  const PlantModel plant = test::small_plant(3, {6}, {2});
  const NcsModel m = test::expand(plant, "prolonged", test::constant(2, 2), std::vector<std::uint64_t>{0});
  const Game game(m);
  ASSERT_TRUE(game.reduced());
  const std::size_t x2 = m.plant_slots().at(1);
  const bdd on_x2 = m.layout->point({x2, Copy::current}, std::vector<std::uint64_t>{1}) & m.valid();
  try {
    solve_reach(game, on_x2, game.valid());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.category(), ErrorCategory::input);
    EXPECT_NE(std::string(e.what()).find("the target reads the history slots (x2)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("writing-a-spec.md"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sense
