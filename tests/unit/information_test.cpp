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
#include <bit>

#include <cstdint>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <tuple>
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

// A random game over six states: a plant with `inputs` inputs (deterministic, sparse or dense
// by the seed) and its sets (avoid: 15 % of the states; first: 40 % outside avoid; second: 40 %).
struct RandomCase {
  RandomPlant plant;
  Sets sets;
};
RandomCase random_case(std::mt19937_64& rng, std::uint64_t seed, std::uint64_t inputs) {
  const Density density = seed % 3 == 0 ? Density::deterministic : seed % 3 == 1 ? Density::sparse : Density::dense;
  RandomPlant p = test::random_plant(rng, {6}, {inputs}, density);
  const Set avoid = random_set(rng, p, 15);
  Set first = random_set(rng, p, 40) - avoid;
  Set second = random_set(rng, p, 40);
  return {std::move(p), {std::move(first), std::move(second), avoid}};
}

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
// A plant of `states` cells and `inputs` inputs with the transitions t, every cell in the set.
RandomPlant plant_of(std::uint64_t states, std::uint64_t inputs, const std::vector<Transition>& t) {
  const Grid xg = test::box_grid({states}), ug = test::box_grid({inputs});
  const auto layout = test::plant_layout(xg, ug);
  const ExplicitSystem sys = ExplicitSystem::from_transitions(states, inputs, t);
  return RandomPlant{PlantModel{layout,
                                sys.to_relation(layout, 0, 1, 0),
                                Set::all(layout, {{0, Copy::current}}),
                                {},
                                1.0,
                                nullptr,
                                nullptr,
                                nullptr},
                     std::vector<bool>(states, true), xg, ug, t};
}

RandomPlant branching_plant() {
  const std::vector<Transition> t = {{0, 0, 1}, {0, 0, 2}, {0, 1, 1}, {0, 1, 2}, {1, 0, 4}, {1, 1, 4}, {2, 0, 5},
                                     {2, 1, 5}, {4, 0, 4}, {4, 1, 3}, {5, 1, 5}, {5, 0, 3}, {3, 0, 3}, {3, 1, 3}};
  return plant_of(6, 2, t);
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
  const NcsModel m = expand(plant, "information", constant(1, 1), std::vector<std::uint64_t>{0},
                            {{"ca_losses", OptionValue{1}}, {"applied", OptionValue{std::string("any")}}});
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
}

// Sensor delays 1..N: the controller waits until each measurement is N-1 samples old, so the
// model is the constant one of N, the same relation.
TEST(Information, SensorDelayRangesAreTheConstantModelOfTheirBound) {
  std::mt19937_64 rng(9);
  const RandomPlant p = test::random_plant(rng, {5}, {3}, Density::dense);
  const std::vector<std::uint64_t> u0{1};
  for (int n : {1, 2, 3}) {
    for (int low = 1; low <= n; ++low) {
      const NcsModel range = expand(p.model, "information", {low, n, 2, 2}, u0);
      const NcsModel fixed = expand(p.model, "information", constant(n, 2), u0);
      ASSERT_EQ(range.layout->slots().size(), fixed.layout->slots().size());
      EXPECT_EQ(Set(range.layout, range.step_space(), range.step).count(),
                Set(fixed.layout, fixed.step_space(), fixed.step).count())
          << low << ":" << n;
      const Sets sets{random_set(rng, p, 40), random_set(rng, p, 40), random_set(rng, p, 15)};
      EXPECT_EQ(winning_starts(range, p, solve(range, Spec::reach, sets), u0),
                winning_starts(fixed, p, solve(fixed, Spec::reach, sets), u0));
    }
  }
}

// The knowledge game of an actuator delay window, built explicitly from its definition: the
// applied action at the measured state's step is one sent b = c..d steps before it, and the
// newest-wins actuator never goes back to an older action (b' <= b + 1). The controller keeps
// the set B of ages that explain what it observed: B' = {b' in c..d : b' <= b + 1 for some b in
// B with y' ∈ F(y, w(b))}. States (y, phase, sent actions, B), reached from the initial ones.
// With acknowledgements the controller also learns the applied value v (y' ∈ F(y, v)):
// B' = {b' <= b + 1 : b in B with w(b) = v}. With up to L lost actions in a row (losses = L)
// the ages are c..d+L: after age b a newer action that arrived (c..min(b+1, d)) or the same one,
// one older, when every newer one at least d old was lost (b + 1 <= d + L; behind a constant
// delay c = d that is the hold counter: B' = {c} ∪ {b + 1 <= c + L : b in B explaining y'}).
struct KnowledgeState {
  std::uint64_t y = 0;
  int phase = 0;
  std::vector<std::uint64_t> sent;  // newest first
  unsigned ages = 0;  // bit b - c: age b is possible
  auto operator<=>(const KnowledgeState&) const = default;
};

std::vector<bool> knowledge_winning_starts(const RandomPlant& p, int n, int c, int d, std::uint64_t u0, Spec spec,
                                           const std::vector<bool>& target, const std::vector<bool>& avoid,
                                           bool acks = false, int losses = 0,
                                           std::vector<std::pair<KnowledgeState, bool>>* every = nullptr) {
  const std::uint64_t nx = p.xg.points(), nu = p.ug.points();
  std::vector<std::vector<std::vector<std::uint64_t>>> f(nx, std::vector<std::vector<std::uint64_t>>(nu));
  for (const Transition& t : p.transitions) f[t.state][t.input].push_back(t.target);
  for (auto& row : f) {
    for (auto& s : row) {
      std::sort(s.begin(), s.end());
      s.erase(std::unique(s.begin(), s.end()), s.end());
    }
  }
  const int oldest = d + losses;
  const std::size_t depth = static_cast<std::size_t>(n - 1 + oldest);
  const unsigned all_ages = (1u << (oldest - c + 1)) - 1;
  // The ages the action applied next may have after one of age b was applied.
  auto following = [&](int b) {
    unsigned ages = 0;  // a newer action that arrived: c..min(b+1, d) (the one d old surely did, unless lost)
    for (int b2 = c; b2 <= d && b2 <= b + 1; ++b2) ages |= 1u << (b2 - c);
    // or the one of age b, one older, when every newer one at least d old was lost (at most L)
    if (b + 1 <= oldest) ages |= 1u << (b + 1 - c);
    return ages;
  };
  std::map<KnowledgeState, std::size_t> id;
  std::vector<KnowledgeState> states;
  std::vector<std::vector<std::vector<std::size_t>>> succ;  // per state, per action; SIZE_MAX: lost
  auto intern = [&](const KnowledgeState& k) {
    const auto [it, fresh] = id.emplace(k, states.size());
    if (fresh) states.push_back(k);
    return it->second;
  };
  std::vector<std::size_t> start(nx, SIZE_MAX);
  for (std::uint64_t x = 0; x < nx; ++x) {
    if (p.in_set[x]) start[x] = intern({x, 0, std::vector<std::uint64_t>(depth, u0), all_ages});
  }
  for (std::size_t i = 0; i < states.size(); ++i) {
    const KnowledgeState k = states[i];
    std::vector<std::vector<std::size_t>> per_action(nu);
    for (std::uint64_t a = 0; a < nu; ++a) {
      KnowledgeState next = k;
      next.sent.insert(next.sent.begin(), a);
      next.sent.pop_back();
      if (k.phase < n - 1) {  // warm-up: y is x0, the action u0
        if (a != u0) continue;
        next.phase = k.phase + 1;
        per_action[a].push_back(intern(next));
        continue;
      }
      // The action sent n-1+b steps before now; age 0 (n = 1 and b = 0) is the one being chosen.
      auto applied = [&](int b) { return n - 1 + b == 0 ? a : k.sent[static_cast<std::size_t>(n - 1 + b - 1)]; };
      bool lost = false;
      std::vector<std::uint64_t> ys;
      for (int b = c; b <= oldest; ++b) {
        if (!(k.ages >> (b - c) & 1)) continue;
        const auto& image = f[k.y][applied(b)];
        if (image.empty()) lost = true;
        ys.insert(ys.end(), image.begin(), image.end());
      }
      std::sort(ys.begin(), ys.end());
      ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
      if (lost || ys.empty()) {
        per_action[a].push_back(SIZE_MAX);
        continue;
      }
      if (acks) {
        for (std::uint64_t v = 0; v < nu; ++v) {
          unsigned ages = 0;
          for (int b = c; b <= oldest; ++b) {
            if (!(k.ages >> (b - c) & 1) || applied(b) != v) continue;
            ages |= following(b);
          }
          if (!ages) continue;
          for (std::uint64_t y2 : f[k.y][v]) {
            next.y = y2;
            next.ages = ages;
            per_action[a].push_back(intern(next));
          }
        }
        continue;
      }
      for (std::uint64_t y2 : ys) {
        unsigned ages = 0;
        for (int b = c; b <= oldest; ++b) {
          const auto& image = f[k.y][applied(b)];
          if (!(k.ages >> (b - c) & 1) || !std::binary_search(image.begin(), image.end(), y2)) continue;
          ages |= following(b);
        }
        next.y = y2;
        next.ages = ages;
        per_action[a].push_back(intern(next));
      }
    }
    succ.push_back(std::move(per_action));
  }
  // The fixed points on y: safety avoids `avoid`; reach gets to `target` avoiding it.
  const std::size_t count_states = states.size();
  std::vector<char> win(count_states, spec == Spec::safety ? 1 : 0);
  auto controllable = [&](std::size_t s) {
    for (const auto& targets : succ[s]) {
      if (targets.empty()) continue;
      bool all = true;
      for (std::size_t t : targets) all = all && t != SIZE_MAX && win[t];
      if (all) return true;
    }
    return false;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t s = 0; s < count_states; ++s) {
      const bool allowed = !avoid[states[s].y];
      const bool now = spec == Spec::safety ? allowed && controllable(s)
                                            : allowed && (target[states[s].y] || controllable(s));
      if (now != static_cast<bool>(win[s])) {
        win[s] = now;
        changed = true;
      }
    }
  }
  if (every) {  // every knowledge state reached, and whether it wins
    for (std::size_t s = 0; s < count_states; ++s) every->push_back({states[s], win[s] != 0});
  }
  std::vector<bool> out(nx, false);
  for (std::uint64_t x = 0; x < nx; ++x) out[x] = start[x] != SIZE_MAX && win[start[x]];
  return out;
}

std::vector<bool> members(const Set& s, const RandomPlant& p) {
  std::vector<bool> out(p.xg.points(), false);
  std::vector<std::uint64_t> idx(p.xg.dimension());
  for (std::uint64_t x = 0; x < p.xg.points(); ++x) {
    p.xg.unflat(x, idx);
    out[x] = (Set::point(p.model.layout, {{0, Copy::current}}, idx).function() & s.function()) != bddfalse;
  }
  return out;
}

// Actuator delays c..d: with option applied = tracked the model wins exactly where the
// explicit knowledge game does; applied = any (the default: every action of the window, the
// order forgotten) wins a subset, rarely a smaller one.
TEST(Information, TrackedActuatorWindowsAreTheKnowledgeGame) {
  std::size_t cases = 0, won = 0, cover_lost = 0;
  for (std::uint64_t seed = 61; seed < 101; ++seed) {
    std::mt19937_64 rng(seed);
    for (const auto& [n, c, d] : std::vector<std::tuple<int, int, int>>{
             {1, 1, 2}, {2, 1, 2}, {1, 1, 3}, {2, 2, 3}, {1, 1, 4}, {1, 0, 1}, {2, 0, 2}}) {
      const RandomCase game_case = random_case(rng, seed, 2);
      const RandomPlant& p = game_case.plant;
      const Sets& sets = game_case.sets;
      const std::uint64_t u0 = 1;
      const DelayBounds delays{n, n, c, d};
      const NcsModel tracked = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0},
                                      {{"applied", OptionValue{std::string("tracked")}}});
      const NcsModel any = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0});
      ASSERT_EQ(tracked.state.size(), any.state.size() + 1);  // the slot h
      ASSERT_TRUE(hidden_branching_slots(tracked).empty());
      for (Spec spec : {Spec::safety, Spec::reach}) {
        const std::string label = fmt::format("{} n {} ca {}:{} seed {}", name(spec), n, c, d, seed);
        const std::vector<bool> oracle =
            knowledge_winning_starts(p, n, c, d, u0, spec, members(sets.first, p), members(sets.avoid, p));
        const std::vector<bool> wt =
            winning_starts(tracked, p, solve(tracked, spec, sets), std::vector<std::uint64_t>{u0});
        const std::vector<bool> wa = winning_starts(any, p, solve(any, spec, sets), std::vector<std::uint64_t>{u0});
        EXPECT_EQ(wt, oracle) << label << ": tracked " << count(wt) << ", knowledge game " << count(oracle);
        for (std::size_t x = 0; x < wa.size(); ++x) EXPECT_TRUE(!wa[x] || wt[x]) << label << " start " << x;
        ++cases;
        won += count(oracle) > 0;
        cover_lost += count(wa) < count(wt);
      }
    }
  }
  EXPECT_EQ(cases, 40u * 7 * 2);
  EXPECT_GE(won, cases / 3) << "the random instances are too often lost everywhere";
  // The cover rarely costs a start (4 of 1,000 such cases over seeds 61..160; seeds 77 and 93 here).
  EXPECT_GE(cover_lost, 2u) << "the cover never lost a start: the comparison shows nothing";
  RecordProperty("cover_loses_starts", static_cast<int>(cover_lost));
}

// With acks = true (packets carry the input applied before they were taken) the model wins
// exactly where the knowledge game that also learns the applied value does. That is where
// `tracked` wins, no more: the environment may always apply the action whose acknowledgement
// tells least, and that leaves the controller `tracked`'s bound on the applied action's age
// (a smaller bound only removes successors). What the acknowledgement buys is a smaller
// bound on the runs where the network is kinder: a more permissive controller, no new start.
TEST(Information, AcknowledgedActuatorWindowsAreTheKnowledgeGame) {
  std::size_t cases = 0, won = 0, acks_differ = 0;
  for (std::uint64_t seed = 201; seed < 231; ++seed) {
    std::mt19937_64 rng(seed);
    for (const auto& [n, c, d] : std::vector<std::tuple<int, int, int>>{{1, 1, 2}, {1, 1, 3}, {2, 1, 3}, {1, 1, 4}}) {
      const RandomCase game_case = random_case(rng, seed, 3);
      const RandomPlant& p = game_case.plant;
      const Sets& sets = game_case.sets;
      const std::uint64_t u0 = 1;
      const DelayBounds delays{n, n, c, d};
      const NcsModel acked =
          expand(p.model, "information", delays, std::vector<std::uint64_t>{u0}, {{"acks", OptionValue{true}}});
      const NcsModel tracked = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0},
                                      {{"applied", OptionValue{std::string("tracked")}}});
      ASSERT_EQ(acked.state.size(), tracked.state.size() + 1);  // the slot v
      ASSERT_TRUE(acked.execution && acked.execution->acknowledgements);
      ASSERT_TRUE(hidden_branching_slots(acked).empty());
      for (Spec spec : {Spec::safety, Spec::reach}) {
        const std::string label = fmt::format("{} n {} ca {}:{} seed {}", name(spec), n, c, d, seed);
        const std::vector<bool> oracle =
            knowledge_winning_starts(p, n, c, d, u0, spec, members(sets.first, p), members(sets.avoid, p), true);
        const std::vector<bool> wk = winning_starts(acked, p, solve(acked, spec, sets), std::vector<std::uint64_t>{u0});
        const std::vector<bool> wt =
            winning_starts(tracked, p, solve(tracked, spec, sets), std::vector<std::uint64_t>{u0});
        EXPECT_EQ(wk, oracle) << label << ": acks " << count(wk) << ", knowledge game " << count(oracle);
        EXPECT_EQ(wk, wt) << label << ": acks " << count(wk) << ", tracked " << count(wt);
        ++cases;
        won += count(oracle) > 0;
        acks_differ += wk != wt;
      }
    }
  }
  EXPECT_EQ(cases, 30u * 4 * 2);
  EXPECT_GE(won, cases / 3) << "the random instances are too often lost everywhere";
  EXPECT_EQ(acks_differ, 0u);
}

// Up to L lost actions in a row behind an actuator delay c..d: with applied = tracked the slot
// h is the set of ages the applied action may have (behind a constant delay the hold lengths),
// and the model wins exactly where the explicit knowledge game does (with acks too, the game
// that also learns the applied value); applied = any (the named cover information/ca_losses:
// any of the due actions each step) wins a subset, and the test counts the starts it gives up.
TEST(Information, LostActionsTrackedAreTheKnowledgeGame) {
  std::size_t cases = 0, won = 0, cover_lost = 0, starts_given_up = 0, starts_won = 0;
  for (std::uint64_t seed = 301; seed < 331; ++seed) {
    std::mt19937_64 rng(seed);
    for (const auto& [n, c, d, losses] : std::vector<std::tuple<int, int, int, int>>{{1, 1, 1, 1},
                                                                                     {2, 1, 1, 1},
                                                                                     {1, 1, 1, 2},
                                                                                     {2, 1, 1, 2},
                                                                                     {1, 0, 0, 1},
                                                                                     {1, 0, 0, 2},
                                                                                     {1, 2, 2, 1},
                                                                                     {1, 1, 1, 3},
                                                                                     {1, 1, 2, 1},
                                                                                     {2, 1, 2, 1},
                                                                                     {1, 0, 1, 1},
                                                                                     {1, 1, 2, 2},
                                                                                     {1, 1, 3, 1}}) {
      const RandomCase game_case = random_case(rng, seed, 2);
      const RandomPlant& p = game_case.plant;
      const Sets& sets = game_case.sets;
      const std::uint64_t u0 = 1;
      const DelayBounds delays{n, n, c, d};
      const OptionValue l{std::int64_t{losses}};
      const NcsModel tracked = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0},
                                      {{"ca_losses", l}, {"applied", OptionValue{std::string("tracked")}}});
      const NcsModel acked = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0},
                                    {{"ca_losses", l}, {"acks", OptionValue{true}}});
      const NcsModel any = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0}, {{"ca_losses", l}});
      ASSERT_EQ(tracked.state.size(), any.state.size() + 1);  // the slot h
      // h: the set of offsets 1..W-1 the applied action may have, W = d - c + L + 1.
      ASSERT_EQ(tracked.layout->slot(tracked.layout->slot_index("h")).grid.points(),
                std::uint64_t{1} << (d - c + losses));
      ASSERT_TRUE(hidden_branching_slots(tracked).empty());
      ASSERT_TRUE(hidden_branching_slots(acked).empty());
      for (Spec spec : {Spec::safety, Spec::reach}) {
        const std::string label = fmt::format("{} n {} ca {}:{} L {} seed {}", name(spec), n, c, d, losses, seed);
        const std::vector<bool> target = members(sets.first, p), bad = members(sets.avoid, p);
        std::vector<std::pair<KnowledgeState, bool>> every;
        const std::vector<bool> oracle =
            knowledge_winning_starts(p, n, c, d, u0, spec, target, bad, false, losses, &every);
        const SynthesisResult rt = solve(tracked, spec, sets);
        const std::vector<bool> wt = winning_starts(tracked, p, rt, std::vector<std::uint64_t>{u0});
        EXPECT_EQ(wt, oracle) << label << ": tracked " << count(wt) << ", knowledge game " << count(oracle);
        // Not only the starts: every knowledge state the game reaches is the model's state (y, the
        // phase, h = the ages 1..L it cannot rule out, the sent actions), winning alike.
        std::size_t differ = 0;
        for (const auto& [k, wins] : every) {
          std::vector<std::uint64_t> code{k.y};
          if (n > 1) code.push_back(static_cast<std::uint64_t>(k.phase));
          code.push_back(k.ages >> 1);
          code.insert(code.end(), k.sent.begin(), k.sent.end());
          const bdd state = Set::point(tracked.layout, tracked.state_space(), code).function();
          differ += ((state & rt.winning) != bddfalse) != wins;
        }
        EXPECT_EQ(differ, 0u) << label << ": of " << every.size() << " knowledge states";
        const std::vector<bool> acked_oracle =
            knowledge_winning_starts(p, n, c, d, u0, spec, target, bad, true, losses);
        const std::vector<bool> wk = winning_starts(acked, p, solve(acked, spec, sets), std::vector<std::uint64_t>{u0});
        EXPECT_EQ(wk, acked_oracle) << label << ": acks " << count(wk) << ", knowledge game " << count(acked_oracle);
        const std::vector<bool> wa = winning_starts(any, p, solve(any, spec, sets), std::vector<std::uint64_t>{u0});
        for (std::size_t x = 0; x < wa.size(); ++x) EXPECT_TRUE(!wa[x] || wt[x]) << label << " start " << x;
        ++cases;
        won += count(oracle) > 0;
        cover_lost += count(wa) < count(wt);
        starts_given_up += count(wt) - count(wa);
        starts_won += count(wt);
      }
    }
  }
  EXPECT_EQ(cases, 30u * 13 * 2);
  EXPECT_GE(won, cases / 3) << "the random instances are too often lost everywhere";
  EXPECT_GE(cover_lost, 2u) << "the cover never lost a start: the comparison shows nothing";
  std::cout << fmt::format("ca_losses cover: {} of {} cases lose starts, {} of {} winning starts given up\n",
                           cover_lost, cases, starts_given_up, starts_won);
  RecordProperty("cover_loses_starts", static_cast<int>(cover_lost));
}

// Where the exact loss counter wins and the cover cannot: the delay-free loop with up to one
// lost action in a row. From A (u0 = 0 applied before) the controller sends 1: delivered, the
// plant goes to C, where only input 1 moves it on; held, input 0 takes it to B, where only 2
// does. At C it sends 1 again. At B it has seen a hold, so the next action is delivered: it
// sends 2. The cover lets the environment hold again at B (apply the 1 sent at A, which B has
// no successor for), and no first action escapes both branches.
TEST(Information, TheExactLossCounterKnowsAHoldIsFollowedByADelivery) {
  const RandomPlant p =
      plant_of(4, 3, {{0, 0, 1}, {0, 1, 2}, {0, 2, 2}, {1, 2, 3}, {2, 1, 3}, {3, 0, 3}, {3, 1, 3}, {3, 2, 3}});
  const auto& layout = p.model.layout;
  const std::vector<std::uint64_t> u0{0};
  const Set none = Set::empty(layout, {{0, Copy::current}});
  const Sets sets{none, none, none};
  const std::vector<bool> empty(4, false);
  for (const std::string applied : {"tracked", "any"}) {
    const NcsModel m = expand(p.model, "information", constant(1, 0), u0,
                              {{"ca_losses", OptionValue{std::int64_t{1}}}, {"applied", OptionValue{applied}}});
    const std::vector<bool> w = winning_starts(m, p, solve(m, Spec::safety, sets), u0);
    EXPECT_EQ(w, (std::vector<bool>{applied == "tracked", false, false, true})) << applied;
  }
  EXPECT_EQ(knowledge_winning_starts(p, 1, 0, 0, 0, Spec::safety, empty, empty, false, 1),
            (std::vector<bool>{true, false, false, true}));
}

// The knowledge game of lost measurements (at most K in a row), built explicitly: the
// controller holds y, the newest measurement at least N-1 samples old, c = 0..K samples
// older than that, and its belief of the state N-1 samples old is B = F^c(y) under the
// actions applied since. The applied action is one sent N-1+c-i+ca_min+j steps before now at
// step i after y's, j an offset 0..ca_max-ca_min+L: with `how` = any, each step any of them
// (the cover of applied = any); with `tracked`, the newest-wins actuator with at most L lost
// actions in a row (following_offsets). The controller then knows the set J of offsets
// possible at y's step (all at the start), which the belief follows.
// One step under action a: the paths of c+1 steps from y; an action along which some path
// reaches a state where the input applied has no successor is unavailable; the measurement of
// the path's end y' arrives (c' = 0, J' the offsets that may follow the last offset of a path
// ending at y'; with acks the packet also tells the input v' applied at that last step, and
// only paths applying it count) or, with c < K, is lost (y, J, v kept, c' = c + 1). Safety: B
// never meets the avoid set; reach: B inside the target at some step.
enum class Applied { any, tracked };

struct LossyKnowledge {
  std::uint64_t y = 0;
  int phase = 0, c = 0;
  std::vector<std::uint64_t> sent;  // newest first
  unsigned offsets = 0;  // J, bit j
  std::uint64_t acked = 0;  // v
  auto operator<=>(const LossyKnowledge&) const = default;
};

// The ends of the paths of `steps` plant steps from y (the lossy and freshest knowledge games):
// step 0 applies any offset of `first` (bit j), and after offset j the next step any of
// following(j); offset j at step i applies input(i, j). Each end: the state, the last step's
// offset and its input; dead: some path reaches a state without a successor under its input.
struct OffsetEnd {
  std::uint64_t x;
  int offset;
  std::uint64_t input;
  auto operator<=>(const OffsetEnd&) const = default;
};

std::set<OffsetEnd> offset_paths(const std::vector<std::vector<std::vector<std::uint64_t>>>& f, std::uint64_t y,
                                 unsigned first, int width, int steps, const std::function<unsigned(int)>& following,
                                 const std::function<std::uint64_t(int, int)>& input, bool& dead) {
  std::set<std::pair<std::uint64_t, int>> at;  // (state before step i, offset applied at step i)
  for (int j = 0; j < width; ++j) {
    if (first >> j & 1) at.insert({y, j});
  }
  std::set<OffsetEnd> ends;
  dead = false;
  for (int i = 0; i < steps; ++i) {
    std::set<std::pair<std::uint64_t, int>> next;
    ends.clear();
    for (const auto& [x, j] : at) {
      const std::uint64_t u = input(i, j);
      const auto& succ = f[x][u];
      if (succ.empty()) dead = true;
      for (std::uint64_t t : succ) {
        ends.insert({t, j, u});
        for (int j2 = 0; j2 < width; ++j2) {
          if (following(j) >> j2 & 1) next.insert({t, j2});
        }
      }
    }
    at = std::move(next);
  }
  return ends;
}

// The offsets that may follow offset j under `how` (offsets 0..width-1, spread = ca_max -
// ca_min of them within the delays): tracked, the newest-wins actuator applies a newer action
// that arrived (0..min(j+1, spread): the one of offset spread surely did unless lost) or keeps
// the one of offset j, one older, when every action newer than it and at least ca_max old was
// lost (j+1 <= width-1: at most L of them in a row).
unsigned following_offsets(Applied how, int width, int spread, int j) {
  if (how == Applied::any) return (1u << width) - 1;
  unsigned out = (1u << (std::min(j + 1, spread) + 1)) - 1;
  if (j + 1 < width) out |= 1u << (j + 1);
  return out;
}

std::vector<bool> lossy_knowledge_winning_starts(const RandomPlant& p, int n, int losses, int ca_min, int ca_max,
                                                 std::uint64_t u0, Spec spec, const std::vector<bool>& target,
                                                 const std::vector<bool>& avoid, Applied how = Applied::any,
                                                 bool acks = false, int actuator_losses = 0) {
  const std::uint64_t nx = p.xg.points(), nu = p.ug.points();
  std::vector<std::vector<std::vector<std::uint64_t>>> f(nx, std::vector<std::vector<std::uint64_t>>(nu));
  for (const Transition& t : p.transitions) f[t.state][t.input].push_back(t.target);
  const int width = ca_max - ca_min + 1 + actuator_losses;  // offsets 0..width-1
  const unsigned all_offsets = (1u << width) - 1;
  const std::size_t depth = static_cast<std::size_t>(n - 1 + ca_max + actuator_losses + losses);
  auto following = [&](int j) { return following_offsets(how, width, ca_max - ca_min, j); };
  // `current`: the action being chosen, which acts at once with an actuator delay of 0 (age 0).
  auto paths = [&](const LossyKnowledge& k, int steps, bool& dead, std::uint64_t current) {
    return offset_paths(
        f, k.y, k.offsets, width, steps, following,
        [&](int i, int j) {
          const int age = n - 1 + k.c - i + ca_min + j;
          return age == 0 ? current : k.sent[static_cast<std::size_t>(age - 1)];
        },
        dead);
  };
  std::map<LossyKnowledge, std::size_t> id;
  std::vector<LossyKnowledge> states;
  std::vector<std::vector<std::vector<std::size_t>>> succ;
  auto intern = [&](const LossyKnowledge& k) {
    const auto [it, fresh] = id.emplace(k, states.size());
    if (fresh) states.push_back(k);
    return it->second;
  };
  std::vector<std::size_t> start(nx, SIZE_MAX);
  for (std::uint64_t x = 0; x < nx; ++x) {
    if (p.in_set[x]) start[x] = intern({x, 0, 0, std::vector<std::uint64_t>(depth, u0), all_offsets, u0});
  }
  std::vector<char> meets_avoid, inside_target;
  for (std::size_t i = 0; i < states.size(); ++i) {
    const LossyKnowledge k = states[i];
    bool dead = false;
    std::vector<bool> belief(nx, false);
    if (k.phase < n - 1 || k.c == 0) {
      belief[k.y] = true;
    } else {
      for (const OffsetEnd& e : paths(k, k.c, dead, u0)) belief[e.x] = true;
    }
    bool meets = false, inside = true;
    for (std::uint64_t x = 0; x < nx; ++x) {
      if (!belief[x]) continue;
      meets = meets || avoid[x];
      inside = inside && target[x];
    }
    meets_avoid.push_back(meets);
    inside_target.push_back(inside);
    std::vector<std::vector<std::size_t>> per_action(nu);
    for (std::uint64_t a = 0; a < nu; ++a) {
      LossyKnowledge next = k;
      next.sent.insert(next.sent.begin(), a);
      next.sent.pop_back();
      if (k.phase < n - 1) {
        if (a != u0) continue;
        next.phase = k.phase + 1;
        per_action[a].push_back(intern(next));
        continue;
      }
      const std::set<OffsetEnd> ends = paths(k, k.c + 1, dead, a);
      if (dead || ends.empty()) {
        per_action[a].push_back(SIZE_MAX);
        continue;
      }
      // Arrivals: per (y', v') with acks, per y' without, the offsets that may follow.
      std::map<std::pair<std::uint64_t, std::uint64_t>, unsigned> arrived;
      for (const OffsetEnd& e : ends) arrived[{e.x, acks ? e.input : k.acked}] |= following(e.offset);
      for (const auto& [seen, offsets] : arrived) {
        next.y = seen.first;
        next.acked = seen.second;
        next.c = 0;
        next.offsets = how == Applied::any ? all_offsets : offsets;
        per_action[a].push_back(intern(next));
      }
      if (k.c < losses) {
        next.y = k.y;
        next.acked = k.acked;
        next.offsets = k.offsets;
        next.c = k.c + 1;
        per_action[a].push_back(intern(next));
      }
    }
    succ.push_back(std::move(per_action));
  }
  std::vector<char> win(states.size(), spec == Spec::safety ? 1 : 0);
  auto controllable = [&](std::size_t s) {
    for (const auto& targets : succ[s]) {
      if (targets.empty()) continue;
      bool all = true;
      for (std::size_t t : targets) all = all && t != SIZE_MAX && win[t];
      if (all) return true;
    }
    return false;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t s = 0; s < states.size(); ++s) {
      const bool allowed = !meets_avoid[s];
      const bool now = spec == Spec::safety ? allowed && controllable(s)
                                            : allowed && (inside_target[s] || controllable(s));
      if (now != static_cast<bool>(win[s])) {
        win[s] = now;
        changed = true;
      }
    }
  }
  std::vector<bool> out(nx, false);
  for (std::uint64_t x = 0; x < nx; ++x) out[x] = start[x] != SIZE_MAX && win[start[x]];
  return out;
}

// Lost measurements (option sc_losses = K): the model wins exactly where the explicit
// knowledge game does, on random plants of every density, with constant and time-varying
// actuator delays; more losses never win more; the hidden plant state x is read by no step.
TEST(Information, LostMeasurementsAreTheKnowledgeGame) {
  std::size_t cases = 0, won = 0, losses_cost = 0;
  for (std::uint64_t seed = 301; seed < 331; ++seed) {
    std::mt19937_64 rng(seed);
    for (const auto& [n, k, c, d] : std::vector<std::tuple<int, int, int, int>>{{1, 1, 1, 1},
                                                                                {2, 1, 1, 1},
                                                                                {1, 2, 1, 1},
                                                                                {2, 1, 1, 2},
                                                                                {1, 2, 2, 2},
                                                                                {1, 1, 0, 1},
                                                                                {1, 1, 0, 0},
                                                                                {2, 1, 0, 0}}) {
      const RandomCase game_case = random_case(rng, seed, 2);
      const RandomPlant& p = game_case.plant;
      const Sets& sets = game_case.sets;
      const std::uint64_t u0 = 1;
      const DelayBounds delays{n, n, c, d};
      const NcsModel lossy = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0},
                                    {{"sc_losses", OptionValue{std::int64_t{k}}}});
      const NcsModel reliable = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0});
      ASSERT_TRUE(lossy.execution && lossy.execution->sensor_losses == k);
      const std::size_t x = lossy.layout->slot_index("x");
      ASSERT_EQ(lossy.plant_state, x);
      EXPECT_EQ(unread_hidden_slots(lossy), std::vector<std::size_t>{x});
      EXPECT_TRUE(unobservable_slots(lossy).empty());
      for (Spec spec : {Spec::safety, Spec::reach}) {
        const std::string label = fmt::format("{} n {} K {} ca {}:{} seed {}", name(spec), n, k, c, d, seed);
        const std::vector<bool> oracle =
            lossy_knowledge_winning_starts(p, n, k, c, d, u0, spec, members(sets.first, p), members(sets.avoid, p));
        const std::vector<bool> wl = winning_starts(lossy, p, solve(lossy, spec, sets), std::vector<std::uint64_t>{u0});
        const std::vector<bool> wr =
            winning_starts(reliable, p, solve(reliable, spec, sets), std::vector<std::uint64_t>{u0});
        EXPECT_EQ(wl, oracle) << label << ": model " << count(wl) << ", knowledge game " << count(oracle);
        for (std::size_t s = 0; s < wl.size(); ++s) EXPECT_TRUE(!wl[s] || wr[s]) << label << " start " << s;
        ++cases;
        won += count(oracle) > 0;
        losses_cost += count(wl) < count(wr);
      }
    }
  }
  EXPECT_EQ(cases, 30u * 8 * 2);
  EXPECT_GE(won, cases / 3) << "the random instances are too often lost everywhere";
  EXPECT_GE(losses_cost, 1u) << "losses never cost a start: the comparison shows nothing";
  RecordProperty("losses_cost_starts", static_cast<int>(losses_cost));
}

// Lost measurements with the actuator tracked (applied = tracked, or acks): the model follows
// the offsets along the lost steps and wins exactly where the explicit knowledge game does, for
// actuator delay windows (newest wins) and for lost actions behind a constant delay (the hold
// counter); applied = any wins a subset, and the test counts where it gives starts up.
TEST(Information, LostMeasurementsWithATrackedActuatorAreTheKnowledgeGame) {
  std::size_t cases = 0, won = 0, cover_lost = 0;
  for (std::uint64_t seed = 425; seed < 453; ++seed) {
    std::mt19937_64 rng(seed);
    for (const auto& [n, k, c, d, l] : std::vector<std::tuple<int, int, int, int, int>>{{1, 1, 1, 2, 0},
                                                                                        {2, 1, 1, 2, 0},
                                                                                        {1, 2, 1, 2, 0},
                                                                                        {1, 1, 0, 1, 0},
                                                                                        {1, 1, 1, 3, 0},
                                                                                        {1, 1, 1, 1, 1},
                                                                                        {2, 1, 1, 1, 1},
                                                                                        {1, 1, 0, 0, 1},
                                                                                        {1, 2, 1, 1, 1},
                                                                                        {1, 1, 1, 1, 2},
                                                                                        {1, 1, 1, 2, 1}}) {
      const RandomCase game_case = random_case(rng, seed, 2);
      const RandomPlant& p = game_case.plant;
      const Sets& sets = game_case.sets;
      const std::uint64_t u0 = 1;
      const DelayBounds delays{n, n, c, d};
      const std::map<std::string, OptionValue> lossy{{"sc_losses", OptionValue{std::int64_t{k}}},
                                                     {"ca_losses", OptionValue{std::int64_t{l}}}};
      auto with = [&](const std::string& key, OptionValue value) {
        std::map<std::string, OptionValue> v = lossy;
        v.emplace(key, std::move(value));
        return v;
      };
      const NcsModel tracked = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0},
                                      with("applied", OptionValue{std::string("tracked")}));
      const NcsModel acked =
          expand(p.model, "information", delays, std::vector<std::uint64_t>{u0}, with("acks", OptionValue{true}));
      const NcsModel any = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0}, lossy);
      ASSERT_EQ(tracked.state.size(), any.state.size() + 1);  // the slot h
      ASSERT_EQ(acked.state.size(), any.state.size() + 2);  // h and v
      const std::size_t x = tracked.layout->slot_index("x");
      for (const NcsModel* m : {&tracked, &acked}) {
        const std::vector<std::size_t> unread = unread_hidden_slots(*m);
        EXPECT_NE(std::find(unread.begin(), unread.end(), x), unread.end());
        EXPECT_TRUE(unobservable_slots(*m).empty());
      }
      const Applied how = Applied::tracked;
      for (Spec spec : {Spec::safety, Spec::reach}) {
        const std::string label = fmt::format("{} n {} K {} ca {}:{} L {} seed {}", name(spec), n, k, c, d, l, seed);
        const std::vector<bool> target = members(sets.first, p), bad = members(sets.avoid, p);
        const std::vector<bool> oracle =
            lossy_knowledge_winning_starts(p, n, k, c, d, u0, spec, target, bad, how, false, l);
        const std::vector<bool> acked_oracle =
            lossy_knowledge_winning_starts(p, n, k, c, d, u0, spec, target, bad, how, true, l);
        const std::vector<bool> wt =
            winning_starts(tracked, p, solve(tracked, spec, sets), std::vector<std::uint64_t>{u0});
        const std::vector<bool> wk = winning_starts(acked, p, solve(acked, spec, sets), std::vector<std::uint64_t>{u0});
        const std::vector<bool> wa = winning_starts(any, p, solve(any, spec, sets), std::vector<std::uint64_t>{u0});
        EXPECT_EQ(wt, oracle) << label << ": tracked " << count(wt) << ", knowledge game " << count(oracle);
        EXPECT_EQ(wk, acked_oracle) << label << ": acks " << count(wk) << ", knowledge game " << count(acked_oracle);
        for (std::size_t s = 0; s < wa.size(); ++s) EXPECT_TRUE(!wa[s] || wt[s]) << label << " start " << s;
        ++cases;
        won += count(oracle) > 0;
        cover_lost += count(wa) < count(wt);
      }
    }
  }
  EXPECT_EQ(cases, 28u * 11 * 2);
  EXPECT_GE(won, cases / 3) << "the random instances are too often lost everywhere";
  // The cover rarely costs a start (11 of 4,000 such cases over seeds 401..600; seeds 425 and 434
  // here, windows and holds both). Seed 452: a hold right after a delivery matters (the chain's
  // offsets after offset 0 include 1).
  EXPECT_GE(cover_lost, 2u) << "applied = any never lost a start: the comparison shows nothing";
  RecordProperty("cover_loses_starts", static_cast<int>(cover_lost));
}

// A knowledge state of the freshest measurement's game, its belief of the current state, and
// whether it wins.
struct FreshestKnowledge {
  std::uint64_t y = 0;
  int e = 0;
  std::vector<std::uint64_t> sent;
  unsigned offsets = 0;
  std::uint64_t acked = 0;
  std::vector<bool> belief;
  bool wins = false;
  std::vector<bool> keeps_winning;  // per action: every successor wins (safety: the admissible ones)
};

// The knowledge game of the freshest measurement (option measurement = freshest), explicitly:
// the controller holds y, the newest measurement it has, e samples old (x0 at age 0 to start),
// and believes the current state is in B = F^e(y) (each step any input of its actuator window).
// Under action a the plant goes e+1 steps from y (an action along which some path has no
// successor is unavailable); a measurement of age e' in sc_min-1..min(e, N-1) arrives (y' after
// e+1-e' of those steps) or, with e+1 <= N-1+K, none does (y kept, e+1). Safety: B never meets
// the avoid set; reach: B inside the target at some step.
std::vector<bool> freshest_knowledge_winning_starts(const RandomPlant& p, int sc_min, int n, int losses, int ca_min,
                                                    int ca_max, std::uint64_t u0, Spec spec,
                                                    const std::vector<bool>& target, const std::vector<bool>& avoid,
                                                    Applied how = Applied::any, int actuator_losses = 0,
                                                    bool acks = false,
                                                    std::vector<FreshestKnowledge>* every = nullptr) {
  const std::uint64_t nx = p.xg.points(), nu = p.ug.points();
  std::vector<std::vector<std::vector<std::uint64_t>>> f(nx, std::vector<std::vector<std::uint64_t>>(nu));
  for (const Transition& t : p.transitions) f[t.state][t.input].push_back(t.target);
  const int oldest = n - 1 + losses;
  const std::size_t depth = static_cast<std::size_t>(oldest + ca_max + actuator_losses);
  const int width = ca_max - ca_min + 1 + actuator_losses;
  const unsigned all_offsets = (1u << width) - 1;
  struct State {
    std::uint64_t y = 0;
    int e = 0;
    std::vector<std::uint64_t> sent;
    unsigned offsets = 0;  // J: the offsets possible at y's step
    std::uint64_t acked = 0;  // v: with acks, the input applied before y was taken
    auto operator<=>(const State&) const = default;
  };
  auto following = [&](int j) { return following_offsets(how, width, ca_max - ca_min, j); };
  // The ends of the paths `steps` steps after y, with the inputs of state k's sent list.
  auto paths = [&](const State& k, int steps, bool& dead, std::uint64_t current) {
    return offset_paths(
        f, k.y, k.offsets, width, steps, following,
        [&](int i, int j) {
          const int age = k.e - i + ca_min + j;  // 0: the action being chosen, acting at once (actuator delay 0)
          return age == 0 ? current : k.sent[static_cast<std::size_t>(age - 1)];
        },
        dead);
  };
  std::map<State, std::size_t> id;
  std::vector<State> states;
  auto intern = [&](const State& k) {
    const auto [it, fresh] = id.emplace(k, states.size());
    if (fresh) states.push_back(k);
    return it->second;
  };
  std::vector<std::size_t> start(nx, SIZE_MAX);
  for (std::uint64_t x = 0; x < nx; ++x) {
    if (p.in_set[x]) start[x] = intern({x, 0, std::vector<std::uint64_t>(depth, u0), all_offsets, u0});
  }
  std::vector<std::vector<std::vector<std::size_t>>> succ;
  std::vector<char> meets_avoid, inside_target;
  std::vector<std::vector<bool>> beliefs;
  for (std::size_t i = 0; i < states.size(); ++i) {
    const State k = states[i];
    bool dead = false;
    std::vector<bool> belief(nx, false);
    belief[k.y] = k.e == 0;
    if (k.e > 0) {
      for (const OffsetEnd& end : paths(k, k.e, dead, u0)) belief[end.x] = true;
    }
    bool meets = false, inside = true;
    for (std::uint64_t x = 0; x < nx; ++x) {
      if (!belief[x]) continue;
      meets = meets || avoid[x];
      inside = inside && target[x];
    }
    meets_avoid.push_back(meets);
    beliefs.push_back(belief);
    inside_target.push_back(inside);
    std::vector<std::vector<std::size_t>> per_action(nu);
    for (std::uint64_t a = 0; a < nu; ++a) {
      paths(k, k.e + 1, dead, a);
      if (dead) {
        per_action[a].push_back(SIZE_MAX);
        continue;
      }
      State next = k;
      next.sent.insert(next.sent.begin(), a);
      next.sent.pop_back();
      for (int fresh = sc_min - 1; fresh <= std::min(k.e, n - 1); ++fresh) {
        bool unused = false;
        // y' (with acks: and the input its packet acknowledges) and the offsets that may follow.
        std::map<std::pair<std::uint64_t, std::uint64_t>, unsigned> arrived;
        for (const OffsetEnd& end : paths(k, k.e + 1 - fresh, unused, a))
          arrived[{end.x, acks ? end.input : k.acked}] |= following(end.offset);
        for (const auto& [seen, offsets] : arrived) {
          next.y = seen.first;
          next.acked = seen.second;
          next.e = fresh;
          next.offsets = how == Applied::any ? all_offsets : offsets;
          per_action[a].push_back(intern(next));
        }
      }
      if (k.e + 1 <= oldest) {
        next.y = k.y;
        next.e = k.e + 1;
        next.offsets = k.offsets;
        next.acked = k.acked;
        per_action[a].push_back(intern(next));
      }
      if (per_action[a].empty()) per_action[a].push_back(SIZE_MAX);
    }
    succ.push_back(std::move(per_action));
  }
  std::vector<char> win(states.size(), spec == Spec::safety ? 1 : 0);
  auto controllable = [&](std::size_t s) {
    for (const auto& targets : succ[s]) {
      bool all = true;
      for (std::size_t t : targets) all = all && t != SIZE_MAX && win[t];
      if (all) return true;
    }
    return false;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t s = 0; s < states.size(); ++s) {
      const bool allowed = !meets_avoid[s];
      const bool now = spec == Spec::safety ? allowed && controllable(s)
                                            : allowed && (inside_target[s] || controllable(s));
      if (now != static_cast<bool>(win[s])) {
        win[s] = now;
        changed = true;
      }
    }
  }
  if (every) {  // every knowledge state reached, its belief, and whether it wins
    for (std::size_t s = 0; s < states.size(); ++s) {
      const State& k = states[s];
      std::vector<bool> keeps(nu, false);
      for (std::uint64_t a = 0; a < nu; ++a) {
        keeps[a] = !succ[s][a].empty();
        for (std::size_t t : succ[s][a]) keeps[a] = keeps[a] && t != SIZE_MAX && win[t];
      }
      every->push_back({k.y, k.e, k.sent, k.offsets, k.acked, beliefs[s], win[s] != 0, keeps});
    }
  }
  std::vector<bool> out(nx, false);
  for (std::uint64_t x = 0; x < nx; ++x) out[x] = start[x] != SIZE_MAX && win[start[x]];
  return out;
}

// measurement = freshest: the model wins exactly where that knowledge game does, with sensor
// delay ranges, lost measurements and actuator windows; the current state x is read by no step.
TEST(Information, TheFreshestMeasurementIsTheKnowledgeGame) {
  std::size_t cases = 0, won = 0;
  for (std::uint64_t seed = 401; seed < 431; ++seed) {
    std::mt19937_64 rng(seed);
    for (const auto& [a, n, k, c, d] : std::vector<std::tuple<int, int, int, int, int>>{{1, 1, 0, 1, 1},
                                                                                        {1, 2, 0, 1, 1},
                                                                                        {1, 3, 0, 1, 1},
                                                                                        {2, 3, 0, 1, 1},
                                                                                        {1, 2, 1, 1, 1},
                                                                                        {1, 2, 0, 1, 2},
                                                                                        {1, 2, 0, 0, 1},
                                                                                        {1, 1, 1, 0, 0}}) {
      const RandomCase game_case = random_case(rng, seed, 2);
      const RandomPlant& p = game_case.plant;
      const Sets& sets = game_case.sets;
      const std::uint64_t u0 = 1;
      const DelayBounds delays{a, n, c, d};
      const NcsModel fresh =
          expand(p.model, "information", delays, std::vector<std::uint64_t>{u0},
                 {{"measurement", OptionValue{std::string("freshest")}}, {"sc_losses", OptionValue{std::int64_t{k}}}});
      ASSERT_TRUE(fresh.execution && fresh.execution->measurement == ExecutionSemantics::MeasurementUse::freshest);
      const std::size_t x = fresh.layout->slot_index("x");
      EXPECT_EQ(unread_hidden_slots(fresh), std::vector<std::size_t>{x});
      EXPECT_TRUE(unobservable_slots(fresh).empty());
      for (Spec spec : {Spec::safety, Spec::reach}) {
        const std::string label = fmt::format("{} sc {}:{} K {} ca {}:{} seed {}", name(spec), a, n, k, c, d, seed);
        const std::vector<bool> oracle = freshest_knowledge_winning_starts(
            p, a, n, k, c, d, u0, spec, members(sets.first, p), members(sets.avoid, p));
        const std::vector<bool> wf = winning_starts(fresh, p, solve(fresh, spec, sets), std::vector<std::uint64_t>{u0});
        EXPECT_EQ(wf, oracle) << label << ": model " << count(wf) << ", knowledge game " << count(oracle);
        ++cases;
        won += count(oracle) > 0;
      }
    }
  }
  EXPECT_EQ(cases, 30u * 8 * 2);
  EXPECT_GE(won, cases / 3) << "the random instances are too often lost everywhere";
}

// measurement = freshest with applied = tracked: h follows the actuator from y's step along the
// steps to the arriving measurement, and the model wins exactly where the knowledge game that
// follows the actual offset along each path does (windows, and lost actions behind a constant
// delay), with acks too (the game that also learns the input the arriving packet acknowledges);
// applied = any wins a subset.
TEST(Information, TheFreshestMeasurementWithATrackedActuatorIsTheKnowledgeGame) {
  std::size_t cases = 0, won = 0, cover_lost = 0;
  // Three inputs: with two the cover almost never loses a start here (6 of 3,960 cases over seeds
  // 451..670, windows only); with three 14 of 3,960, seeds 480 (holds) and 482 (a window) here.
  for (std::uint64_t seed = 478; seed < 486; ++seed) {
    std::mt19937_64 rng(seed);
    for (const auto& [a, n, k, c, d, l] : std::vector<std::tuple<int, int, int, int, int, int>>{{1, 2, 0, 1, 2, 0},
                                                                                                {1, 2, 1, 1, 2, 0},
                                                                                                {1, 3, 0, 1, 2, 0},
                                                                                                {2, 3, 0, 1, 2, 0},
                                                                                                {1, 2, 0, 0, 1, 0},
                                                                                                {1, 1, 1, 1, 3, 0},
                                                                                                {1, 2, 0, 1, 1, 1},
                                                                                                {1, 2, 1, 1, 1, 1},
                                                                                                {1, 1, 1, 0, 0, 1},
                                                                                                {1, 2, 0, 1, 2, 1}}) {
      const RandomCase game_case = random_case(rng, seed, 3);
      const RandomPlant& p = game_case.plant;
      const Sets& sets = game_case.sets;
      const std::uint64_t u0 = 1;
      const DelayBounds delays{a, n, c, d};
      const std::map<std::string, OptionValue> options{{"measurement", OptionValue{std::string("freshest")}},
                                                       {"sc_losses", OptionValue{std::int64_t{k}}},
                                                       {"ca_losses", OptionValue{std::int64_t{l}}}};
      std::map<std::string, OptionValue> tracked_options = options, acked_options = options;
      tracked_options.emplace("applied", OptionValue{std::string("tracked")});
      acked_options.emplace("acks", OptionValue{true});
      const NcsModel tracked = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0}, tracked_options);
      const NcsModel acked = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0}, acked_options);
      const NcsModel any = expand(p.model, "information", delays, std::vector<std::uint64_t>{u0}, options);
      ASSERT_EQ(tracked.state.size(), any.state.size() + 1);  // the slot h
      ASSERT_EQ(acked.state.size(), any.state.size() + 2);  // h and v
      EXPECT_TRUE(unobservable_slots(acked).empty());
      const std::size_t x = tracked.layout->slot_index("x");
      const std::vector<std::size_t> unread = unread_hidden_slots(tracked);
      EXPECT_NE(std::find(unread.begin(), unread.end(), x), unread.end());
      EXPECT_TRUE(unobservable_slots(tracked).empty());
      const Applied how = Applied::tracked;
      for (Spec spec : {Spec::safety, Spec::reach}) {
        const std::string label =
            fmt::format("{} sc {}:{} K {} ca {}:{} L {} seed {}", name(spec), a, n, k, c, d, l, seed);
        const std::vector<bool> oracle = freshest_knowledge_winning_starts(
            p, a, n, k, c, d, u0, spec, members(sets.first, p), members(sets.avoid, p), how, l);
        const std::vector<bool> wt =
            winning_starts(tracked, p, solve(tracked, spec, sets), std::vector<std::uint64_t>{u0});
        const std::vector<bool> wa = winning_starts(any, p, solve(any, spec, sets), std::vector<std::uint64_t>{u0});
        EXPECT_EQ(wt, oracle) << label << ": tracked " << count(wt) << ", knowledge game " << count(oracle);
        for (std::size_t s = 0; s < wa.size(); ++s) EXPECT_TRUE(!wa[s] || wt[s]) << label << " start " << s;
        std::vector<FreshestKnowledge> every;
        const std::vector<bool> acked_oracle = freshest_knowledge_winning_starts(
            p, a, n, k, c, d, u0, spec, members(sets.first, p), members(sets.avoid, p), how, l, true, &every);
        // Not only the starts (acknowledgements win no more of them: the environment may apply the
        // action whose acknowledgement tells least): every knowledge state the game reaches wins
        // exactly where all the model's states (y, x, e, h, v, sent) with x in its belief win (h: the
        // largest offset possible in a window, the hold lengths 1..L as bits), and for safety, where
        // it wins, the controller admits exactly the actions after which every successor wins:
        // what the acknowledgement buys, a more permissive controller. (Which input v' says is
        // checked where it shows, by simulate's contradictions in
        // Cli.InformationControllersTrackTheActuatorBehindALossySensor.)
        const SynthesisResult rk = solve(acked, spec, sets);
        Space pair_space = acked.state_space();
        pair_space.push_back({acked.input, Copy::current});
        std::size_t differ = 0, actions_differ = 0;
        for (const FreshestKnowledge& kn : every) {
          const std::uint64_t h = l > 0 ? kn.offsets >> 1 : static_cast<std::uint64_t>(std::bit_width(kn.offsets) - 1);
          bool all_win = true;
          for (std::uint64_t xb = 0; xb < kn.belief.size(); ++xb) {
            if (!kn.belief[xb]) continue;
            std::vector<std::uint64_t> code{kn.y, xb, static_cast<std::uint64_t>(kn.e), h, kn.acked};
            code.insert(code.end(), kn.sent.begin(), kn.sent.end());
            all_win = all_win &&
                (Set::point(acked.layout, acked.state_space(), code).function() & rk.winning) != bddfalse;
            if (spec != Spec::safety || !kn.wins) continue;
            for (std::uint64_t act = 0; act < kn.keeps_winning.size(); ++act) {
              code.push_back(act);
              const bool admitted = (Set::point(acked.layout, pair_space, code).function() & rk.modes.at(0).pairs) !=
                  bddfalse;
              actions_differ += admitted != kn.keeps_winning[act];
              code.pop_back();
            }
          }
          differ += all_win != kn.wins;
        }
        EXPECT_EQ(differ, 0u) << label << ": of " << every.size() << " knowledge states with acks";
        EXPECT_EQ(actions_differ, 0u) << label << ": admissible actions with acks";
        const std::vector<bool> wk = winning_starts(acked, p, rk, std::vector<std::uint64_t>{u0});
        EXPECT_EQ(wk, acked_oracle) << label << ": acks " << count(wk) << ", knowledge game " << count(acked_oracle);
        ++cases;
        won += count(oracle) > 0;
        cover_lost += count(wa) < count(wt);
      }
    }
  }
  EXPECT_EQ(cases, 8u * 10 * 2);
  EXPECT_GE(won, cases / 3) << "the random instances are too often lost everywhere";
  EXPECT_GE(cover_lost, 2u) << "applied = any never lost a start: the comparison shows nothing";
}

// A window of one (constant delays, no losses): the applied action is known without
// acknowledgements, and the option leaves the model as it is.
TEST(Information, AcknowledgementsChangeNothingWithoutAWindow) {
  std::mt19937_64 rng(7);
  const RandomPlant p = test::random_plant(rng, {6}, {2}, Density::sparse);
  const DelayBounds delays{2, 2, 2, 2};
  const NcsModel acked =
      expand(p.model, "information", delays, std::vector<std::uint64_t>{1}, {{"acks", OptionValue{true}}});
  const NcsModel plain = expand(p.model, "information", delays, std::vector<std::uint64_t>{1});
  EXPECT_EQ(acked.state.size(), plain.state.size());
  EXPECT_FALSE(acked.execution->acknowledgements);
}

// An actuator delay of 0: the action acts in the period it is sent. At (1,0) the state is the
// measured cell alone, the delay-free loop SCOTS synthesizes for, and it wins exactly where the
// plant's own game does (the knowledge game of one age, b = 0). At (N,0) the controller holds
// what it holds at (N-1,1) one step later (the first period's action is u0 either way): the
// same starts win, for every specification.
TEST(Information, AnActuatorDelayOfZeroIsThePlantsGameAndMovesADelayAcross) {
  std::size_t cases = 0, won = 0;
  for (std::uint64_t seed = 201; seed < 231; ++seed) {
    std::mt19937_64 rng(seed);
    const RandomCase game_case = random_case(rng, seed, 3);
    const RandomPlant& p = game_case.plant;
    const Sets& sets = game_case.sets;
    const std::vector<std::uint64_t> u0{1};
    const NcsModel plain = expand(p.model, "information", {1, 1, 0, 0}, u0);
    EXPECT_EQ(plain.state.size(), 1u) << "seed " << seed;
    EXPECT_TRUE(plain.shift.empty());
    for (Spec spec : {Spec::safety, Spec::reach}) {
      const std::vector<bool> oracle =
          knowledge_winning_starts(p, 1, 0, 0, u0[0], spec, members(sets.first, p), members(sets.avoid, p));
      EXPECT_EQ(winning_starts(plain, p, solve(plain, spec, sets), u0), oracle) << name(spec) << " seed " << seed;
      won += count(oracle) > 0;
    }
    for (int n : {2, 3}) {
      const NcsModel at_zero = expand(p.model, "information", {n, n, 0, 0}, u0);
      const NcsModel at_one = expand(p.model, "information", constant(n - 1, 1), u0);
      for (Spec spec : {Spec::safety, Spec::reach, Spec::persistence, Spec::recurrence}) {
        EXPECT_EQ(winning_starts(at_zero, p, solve(at_zero, spec, sets), u0),
                  winning_starts(at_one, p, solve(at_one, spec, sets), u0))
            << name(spec) << " (" << n << ",0) against (" << n - 1 << ",1), seed " << seed;
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 30u * 2 * 4);
  EXPECT_GE(won, 20u) << "the random instances are too often lost everywhere";
}

}  // namespace
}  // namespace sense
