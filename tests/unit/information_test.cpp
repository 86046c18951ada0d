// Rule `information` against `prolonged` on many small random plants
// (DESIGN.md 4.4): with constant delays and a deterministic plant, the
// initial states that win are the same under both rules for every
// specification; with a nondeterministic plant, information's are a subset
// (prolonged's controllers may read the current state, which the remote
// controller cannot know).
#include <sense/context.hpp>
#include <sense/explicit_system.hpp>
#include <sense/game.hpp>
#include <sense/ncs_model.hpp>
#include <sense/observability.hpp>
#include <sense/synthesis.hpp>

#include "ncs_util.hpp"
#include "random_plants.hpp"
#include "test_util.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace sense {
namespace {

using test::constant;
using test::Density;
using test::expand;
using test::RandomPlant;

Set random_set(std::mt19937_64& rng, const RandomPlant& p, int percent) {
  Set set = Set::empty(p.model.layout, {{0, Copy::current}});
  std::vector<std::uint64_t> idx(p.xg.dimension());
  for (std::uint64_t x = 0; x < p.xg.points(); ++x) {
    if (static_cast<int>(rng() % 100) >= percent) continue;
    p.xg.unflat(x, idx);
    set = set | Set::point(p.model.layout, {{0, Copy::current}}, idx);
  }
  return set;
}

enum class Spec { safety, reach, persistence, recurrence };
const char* name(Spec s) {
  switch (s) {
    case Spec::safety: return "safety";
    case Spec::reach: return "reach";
    case Spec::persistence: return "persistence";
    case Spec::recurrence: return "recurrence";
  }
  return "?";
}

struct Sets {
  Set first, second, avoid;
};

SynthesisResult solve(const NcsModel& m, Spec spec, const Sets& s) {
  const Game game(m);
  const bdd allowed = game.valid() & !game.lift(s.avoid);
  switch (spec) {
    case Spec::safety: return solve_safety(game, allowed);
    case Spec::reach: return solve_reach(game, game.lift(s.first), allowed);
    case Spec::persistence: return solve_persistence(game, game.lift(s.first), allowed);
    case Spec::recurrence:
      return solve_recurrence(game, {game.lift(s.first), game.lift(s.second)}, {"T1", "T2"}, allowed);
  }
  return {};
}

// The plant states whose initial NCS state wins.
std::vector<bool> winning_starts(const NcsModel& m, const RandomPlant& p, const SynthesisResult& r,
                                 const std::optional<std::vector<std::uint64_t>>& u0) {
  std::vector<bool> out(p.xg.points(), false);
  std::vector<std::uint64_t> idx(p.xg.dimension());
  for (std::uint64_t x = 0; x < p.xg.points(); ++x) {
    if (!p.in_set[x]) continue;
    p.xg.unflat(x, idx);
    const bdd init = m.initial(idx, u0.value_or(std::vector<std::uint64_t>{})).function();
    out[x] = init != bddfalse && (init & !r.winning) == bddfalse;
  }
  return out;
}

std::size_t count(const std::vector<bool>& v) { return static_cast<std::size_t>(std::count(v.begin(), v.end(), true)); }

TEST(Information, WinsWhereProlongedWinsOnDeterministicPlantsAndNowhereElse) {
  std::size_t cases = 0, equal = 0, nonempty = 0;
  for (const std::uint64_t seed : {11, 12, 13, 14, 15, 16, 17, 18}) {
    std::mt19937_64 rng(seed);
    for (const auto& [n, mm] : std::vector<std::pair<int, int>>{{1, 1}, {2, 1}, {1, 2}, {2, 2}, {3, 2}}) {
      for (int variant = 0; variant < 3; ++variant) {
        const Density density = variant == 2 ? (seed % 2 ? Density::sparse : Density::dense) : Density::deterministic;
        const RandomPlant p = test::random_plant(
            rng, variant == 1 ? std::vector<std::uint64_t>{3, 2} : std::vector<std::uint64_t>{6}, {3}, density);
        const std::optional<std::vector<std::uint64_t>> u0 = std::vector<std::uint64_t>{1};
        const NcsModel pro = expand(p.model, "prolonged", constant(n, mm), u0);
        const NcsModel info = expand(p.model, "information", constant(n, mm), u0);
        const Sets sets{random_set(rng, p, 40), random_set(rng, p, 40), random_set(rng, p, 15)};
        for (Spec spec : {Spec::safety, Spec::reach, Spec::persistence, Spec::recurrence}) {
          const std::string label = fmt::format("{} ({},{}) variant {} seed {}", name(spec), n, mm, variant, seed);
          const std::vector<bool> wp = winning_starts(pro, p, solve(pro, spec, sets), u0);
          const std::vector<bool> wi = winning_starts(info, p, solve(info, spec, sets), u0);
          ++cases;
          nonempty += count(wi) > 0;
          if (density == Density::deterministic) {
            EXPECT_EQ(wi, wp) << label << ": information " << count(wi) << " starts, prolonged " << count(wp);
            equal += wi == wp;
          } else {
            for (std::size_t x = 0; x < wp.size(); ++x) EXPECT_TRUE(!wi[x] || wp[x]) << label << " start " << x;
          }
        }
      }
    }
  }
  EXPECT_EQ(cases, 8u * 5 * 3 * 4);
  EXPECT_EQ(equal, 8u * 5 * 2 * 4);
  EXPECT_GE(nonempty, cases / 3) << "the random instances are too often lost everywhere";
}

// Where knowing the current state matters: from 0 the plant goes to 1 or 2, then
// to 4 or 5, where only one input keeps it out of 3 (4: input 0, 5: input 1).
// With a sensor delay of one sample the controller learns of 1 or 2 only when
// its action for 4 or 5 must already be sent: prolonged's controller, which
// reads the current state, wins from 0; no remote controller can, and the
// information rule says so. Without sensor delay both win.
RandomPlant branching_plant() {
  const Grid xg = test::box_grid({6}), ug = test::box_grid({2});
  std::vector<Transition> t = {{0, 0, 1}, {0, 0, 2}, {0, 1, 1}, {0, 1, 2}, {1, 0, 4}, {1, 1, 4}, {2, 0, 5},
                               {2, 1, 5}, {4, 0, 4}, {4, 1, 3}, {5, 1, 5}, {5, 0, 3}, {3, 0, 3}, {3, 1, 3}};
  const auto layout = test::plant_layout(xg, ug);
  const ExplicitSystem sys = ExplicitSystem::from_transitions(6, 2, t);
  RandomPlant p{PlantModel{layout,
                           sys.to_relation(layout, 0, 1, 0),
                           Set::all(layout, {{0, Copy::current}}),
                           {},
                           1.0,
                           nullptr,
                           nullptr,
                           nullptr},
                std::vector<bool>(6, true), xg, ug};
  return p;
}

TEST(Information, GivesUpTheStartsThatNeedTheCurrentState) {
  const RandomPlant p = branching_plant();
  const auto& layout = p.model.layout;
  const Sets sets{Set::empty(layout, {{0, Copy::current}}), Set::empty(layout, {{0, Copy::current}}),
                  Set::point(layout, {{0, Copy::current}}, std::vector<std::uint64_t>{3})};
  const std::optional<std::vector<std::uint64_t>> u0 = std::vector<std::uint64_t>{0};
  for (int n : {1, 2}) {
    const NcsModel pro = expand(p.model, "prolonged", constant(n, 1), u0);
    const NcsModel info = expand(p.model, "information", constant(n, 1), u0);
    const std::vector<bool> wp = winning_starts(pro, p, solve(pro, Spec::safety, sets), u0);
    const std::vector<bool> wi = winning_starts(info, p, solve(info, Spec::safety, sets), u0);
    EXPECT_TRUE(wp[0]) << "N = " << n;
    EXPECT_EQ(wi[0], n == 1) << "N = " << n;
    EXPECT_TRUE(wi[4] && !wi[5] && !wi[3]) << "N = " << n;  // u0 = 0 takes 5 into 3
  }
}

// The slots whose next value the remote controller cannot tell from what it observes:
// x1 of prolonged on a nondeterministic plant, the delay codes of time_varying; none for
// information, nor for prolonged on a deterministic plant.
TEST(Information, NamesTheHiddenSlotsAlongWhichAStepBranches) {
  const RandomPlant branching = branching_plant();
  std::mt19937_64 rng(3);
  const RandomPlant deterministic = test::random_plant(rng, {6}, {3}, Density::deterministic);
  const std::vector<std::uint64_t> u0{0};
  auto names = [](const NcsModel& m) {
    std::vector<std::string> out;
    for (std::size_t s : hidden_branching_slots(m)) out.push_back(m.layout->slot(s).name);
    return out;
  };
  EXPECT_EQ(names(expand(branching.model, "prolonged", constant(2, 1), u0)), std::vector<std::string>{"x1"});
  EXPECT_TRUE(names(expand(branching.model, "information", constant(2, 1), u0)).empty());
  EXPECT_TRUE(names(expand(deterministic.model, "prolonged", constant(2, 2), u0)).empty());
  EXPECT_TRUE(names(expand(deterministic.model, "information", constant(3, 2), u0)).empty());
  const std::vector<std::string> tv = names(expand(deterministic.model, "time_varying", {1, 2, 1, 2}, u0));
  EXPECT_NE(std::find(tv.begin(), tv.end(), "dsc1"), tv.end());
  EXPECT_TRUE(unobservable_state_warning(expand(branching.model, "prolonged", constant(2, 1), u0)).has_value());
}

// Up to L lost actions in a row: the environment gets more choices, so the starts that win
// are a subset of the lossless ones, and the model covers the actuator's losses.
TEST(Information, ActuatorLossesOnlyTakeStartsAway) {
  std::size_t shrunk = 0, cases = 0;
  for (const std::uint64_t seed : {41, 42, 43, 44, 45, 46}) {
    std::mt19937_64 rng(seed);
    for (const auto& [n, mm] : std::vector<std::pair<int, int>>{{1, 1}, {2, 1}, {2, 2}}) {
      const RandomPlant p = test::random_plant(rng, {6}, {3}, Density::deterministic);
      const std::optional<std::vector<std::uint64_t>> u0 = std::vector<std::uint64_t>{1};
      const Sets sets{random_set(rng, p, 40), random_set(rng, p, 40), random_set(rng, p, 15)};
      const NcsModel lossless = expand(p.model, "information", constant(n, mm), u0);
      for (std::int64_t losses : {1, 2}) {
        const NcsModel lossy =
            expand(p.model, "information", constant(n, mm), u0, {{"ca_losses", OptionValue{losses}}});
        ASSERT_TRUE(lossy.execution.has_value());
        EXPECT_EQ(lossy.execution->actuator_losses, losses);
        EXPECT_EQ(lossy.action_slots().size(), lossless.action_slots().size() + static_cast<std::size_t>(losses));
        for (Spec spec : {Spec::safety, Spec::reach, Spec::recurrence}) {
          const std::vector<bool> w0 = winning_starts(lossless, p, solve(lossless, spec, sets), u0);
          const std::vector<bool> wl = winning_starts(lossy, p, solve(lossy, spec, sets), u0);
          for (std::size_t x = 0; x < w0.size(); ++x) {
            EXPECT_TRUE(!wl[x] || w0[x]) << name(spec) << " (" << n << "," << mm << ") L " << losses << " start " << x;
          }
          shrunk += count(wl) < count(w0);
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(cases, 6u * 3 * 2 * 3);
  EXPECT_GE(shrunk, 2u) << "losses never cost a start: the test shows nothing";  // 2 of these 108
}

// With losses the environment picks which of the due actions is applied; a branch on which
// the plant leaves the state space is lost for the controller, not a branch the environment
// cannot take. From 0, input 1 leaves the grid: once 1 was sent, a lost successor packet may
// apply it at 0, so (y = 0, w1 = 1, w2 = 0) is losing, while (0, 0, 0) wins by sending 0.
TEST(Information, ABranchThatLeavesTheStateSpaceIsLost) {
  const Grid xg = test::box_grid({3}), ug = test::box_grid({2});
  const std::vector<Transition> t = {{0, 0, 0}, {1, 0, 1}, {1, 1, 1}, {2, 0, 2}, {2, 1, 2}};
  const auto layout = test::plant_layout(xg, ug);
  const ExplicitSystem sys = ExplicitSystem::from_transitions(3, 2, t);
  const PlantModel plant{
      layout, sys.to_relation(layout, 0, 1, 0), Set::all(layout, {{0, Copy::current}}), {}, 1.0, nullptr, nullptr,
      nullptr};
  const NcsModel m =
      expand(plant, "information", constant(1, 1), std::vector<std::uint64_t>{0}, {{"ca_losses", OptionValue{1}}});
  const Game game(m);
  const SynthesisResult r = solve_safety(game, game.valid());
  auto state = [&](std::uint64_t y, std::uint64_t w1, std::uint64_t w2) {
    return Set::point(m.layout, m.state_space(), std::vector<std::uint64_t>{y, w1, w2}).function();
  };
  EXPECT_NE(state(0, 0, 0) & r.winning, bddfalse);
  EXPECT_EQ(state(0, 1, 0) & r.winning, bddfalse);
  EXPECT_EQ(state(0, 0, 1) & r.winning, bddfalse);
  EXPECT_NE(state(1, 1, 1) & r.winning, bddfalse);
}

// The model declares a controller that observes everything but the warm-up
// phase, which follows from the step count.
TEST(Information, TheControllerObservesItsWholeStateButThePhase) {
  std::mt19937_64 rng(5);
  const RandomPlant p = test::random_plant(rng, {5}, {2}, Density::sparse);
  const NcsModel m = expand(p.model, "information", constant(3, 2), std::vector<std::uint64_t>{0});
  ASSERT_TRUE(m.execution.has_value());
  EXPECT_EQ(m.state.size(), 1u + 1u + 4u);  // y, p, w1..w4
  std::size_t hidden = 0;
  for (std::size_t s : m.state) hidden += m.hidden(s);
  EXPECT_EQ(hidden, 1u);
  EXPECT_EQ(m.declaration(m.plant_state).age, 2);
  EXPECT_THROW(expand(p.model, "information", {1, 2, 1, 1}), Error);
}

}  // namespace
}  // namespace sense
