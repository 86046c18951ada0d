// The synthesis fixed points against explicit-state computations written
// independently of the engine (explicit_oracle.hpp: plain loops over state
// ids, no BDDs), on many small random NCS models; the extracted controllers
// against an explicit closed loop; verify on the engine's controllers, on
// deliberately broken ones and on determinised ones.
#include <sense/automaton_objective.hpp>
#include <sense/automaton_product.hpp>
#include <sense/context.hpp>
#include <sense/controller.hpp>
#include <sense/error.hpp>
#include <sense/explicit_system.hpp>
#include <sense/game.hpp>
#include <sense/ltl.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/synthesis.hpp>
#include <sense/verification.hpp>
#include <sense/zielonka_tree.hpp>

#include "detail/explicit_arena.hpp"
#include "explicit_oracle.hpp"
#include "ncs_util.hpp"
#include "random_plants.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <memory>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace sense {
namespace {

// ---- models: random plants expanded by the rule plugins (as in ncs_test) ----

using namespace sense::test;  // the oracle, expand, constant, registry

struct Instance {
  std::string label;
  RandomPlant plant;
  NcsModel model;
};

// 24 instances per seed: 5 prolonged delay pairs, one time-varying range and 2 information pairs,
// times 3 plant shapes ({5} x {2} without u0, {5} x {3} and {3, 2} x {2} with u0 = {1});
// dense plants for even seeds; for odd seeds variant 1 is deterministic (at most
// one successor per pair: the games of prolonged are deterministic then).
void for_each_instance(std::uint64_t seed, const std::function<void(const Instance&, std::mt19937_64&)>& f) {
  std::mt19937_64 rng(seed);
  struct RuleCase {
    std::string rule;
    DelayBounds d;
    std::map<std::string, OptionValue> options;
  };
  // information with a lost action and with an actuator window: G is a union of parts that
  // the explicit arena stores apart (detail/explicit_arena.hpp); with an actuator delay from 0
  // a part reads the action itself (y' ∈ F(y, a)), which the arena keys by it.
  const std::vector<RuleCase> rules = {{"prolonged", constant(1, 1), {}},
                                       {"prolonged", constant(2, 1), {}},
                                       {"prolonged", constant(1, 2), {}},
                                       {"prolonged", constant(2, 2), {}},
                                       {"prolonged", constant(3, 2), {}},
                                       {"time_varying", {1, 2, 1, 2}, {}},
                                       {"information", constant(2, 1), {}},
                                       {"information", constant(2, 2), {}},
                                       {"information", constant(2, 1), {{"ca_losses", std::int64_t{1}}}},
                                       {"information", {1, 2, 1, 3}, {}},
                                       {"information", constant(1, 0), {{"ca_losses", std::int64_t{1}}}},
                                       {"information", {1, 1, 0, 1}, {}}};
  for (const auto& [rule, d, options] : rules) {
    for (int variant = 0; variant < 3; ++variant) {
      const Density density = seed % 2 == 0 ? Density::dense : variant == 1 ? Density::deterministic : Density::sparse;
      RandomPlant p = random_plant(rng, variant == 2 ? std::vector<std::uint64_t>{3, 2} : std::vector<std::uint64_t>{5},
                                   {variant == 1 ? std::uint64_t{3} : std::uint64_t{2}}, density);
      std::optional<std::vector<std::uint64_t>> u0;
      if (variant != 0) u0 = std::vector<std::uint64_t>{1};
      NcsModel m = expand(p.model, rule, d, u0, options);
      const std::string label = rule + (options.empty() ? "" : " ca_losses=1") + " " + std::to_string(d.sc_min) + ":" +
          std::to_string(d.sc_max) + "," + std::to_string(d.ca_min) + ":" + std::to_string(d.ca_max) + " variant " +
          std::to_string(variant) + " seed " + std::to_string(seed) +
          (density == Density::dense               ? " (dense)"
               : density == Density::deterministic ? " (deterministic)"
                                                   : "");
      const Instance instance{label, std::move(p), std::move(m)};
      f(instance, rng);
    }
  }
}

// ---- sets between the two worlds ----

struct PlantSet {
  Set set;  // over the plant layout's {x}
  Bits ncs;  // the valid NCS states whose x1 lies in it
};

PlantSet random_plant_set(std::mt19937_64& rng, const RandomPlant& p, const ExplicitGame& g, int percent) {
  const std::uint64_t ns = p.xg.points();
  std::vector<bool> chosen(ns, false);
  Set set = Set::empty(p.model.layout, {{0, Copy::current}});
  std::vector<std::uint64_t> idx(p.xg.dimension());
  for (std::uint64_t x = 0; x < ns; ++x) {
    if (static_cast<int>(rng() % 100) >= percent) continue;
    chosen[x] = true;
    p.xg.unflat(x, idx);
    set = set | Set::point(p.model.layout, {{0, Copy::current}}, idx);
  }
  Bits ncs(g.n(), 0);
  const std::ptrdiff_t off = static_cast<std::ptrdiff_t>(g.x1_offset);
  for (std::size_t s = 0; s < g.n(); ++s) {
    const std::span<const std::uint64_t> x1(g.states[s].data() + off, p.xg.dimension());
    ncs[s] = chosen[p.xg.flat(x1)];
  }
  return {set, ncs};
}

// A counterexample path of verify is a run of the (explicit) controller from its domain.
void check_path(const ExplicitGame& g, const ExplicitController& ec, const Bits& domain, const VerificationReport& r) {
  ASSERT_FALSE(r.path.empty()) << r.failure;
  const std::size_t s0 = g.state_id(r.path[0].state);
  ASSERT_NE(s0, g.invalid());
  EXPECT_TRUE(domain[s0]) << "the path starts outside the domain";
  for (std::size_t i = 0; i < r.path.size(); ++i) {
    const ClosedLoopStep& step = r.path[i];
    const bool last = i + 1 == r.path.size();
    if (last && !step.action) {
      EXPECT_FALSE(r.cycle_start.has_value());
      continue;
    }
    ASSERT_TRUE(step.action.has_value()) << "step " << i << " of " << r.path.size();
    const std::size_t s = g.state_id(step.state);
    ASSERT_NE(s, g.invalid()) << "an action at a state outside C";
    ASSERT_LT(step.mode, ec.modes());
    const std::size_t j = ec.acting(step.mode, s);
    const std::size_t a = g.action_id.at(*step.action);
    EXPECT_TRUE(std::binary_search(ec.actions[j][s].begin(), ec.actions[j][s].end(), a)) << "step " << i;
    const auto& succ = g.arena.succ[s][a];
    if (last && !r.cycle_start) {
      EXPECT_TRUE(succ.empty()) << "a last action that has successors";
      continue;
    }
    const ClosedLoopStep& next = last ? r.path.at(*r.cycle_start) : r.path[i + 1];
    EXPECT_EQ(next.mode, j) << "step " << i;
    EXPECT_TRUE(std::binary_search(succ.begin(), succ.end(), g.state_id(next.state))) << "step " << i;
  }
}

struct Tally {
  int cases = 0;
  int nontrivial = 0;  // winning neither empty nor all of the allowed states
  int verified = 0;  // engine controllers that verify
  int broken = 0;  // broken controllers that fail verify
  int one_mode_broken = 0;  // recurrence controllers broken in one mode only
  int determinized = 0;  // determinised controllers that verify
  int nonempty = 0;  // winning sets that are not empty
};

// verify on the engine's controller, on broken copies, and on its determinisations.
void check_controller(const Instance& inst, const Game& game, const ExplicitGame& g, const SynthesisResult& r,
                      const Bits& win, const Bits& allowed, const std::vector<Bits>& targets, const Acceptance& spec,
                      std::mt19937_64& rng, Tally& tally) {
  const NcsModel& m = inst.model;
  // The oracle below names the goals as the specifications that make them.
  const std::string kind = spec.goal == Acceptance::Goal::stay ? "safety"
      : spec.goal == Acceptance::Goal::reach                   ? "reach"
      : spec.goal == Acceptance::Goal::stay_eventually         ? "persistence"
                                                               : "recurrence";
  SCOPED_TRACE(inst.label + " (" + kind + ")");
  const Controller c = test::make_controller(m, r, spec);
  const ExplicitController ec = explicit_controller(g, c);
  check_closed_loop(g, ec, win, allowed, kind, targets, inst.label);

  const VerificationReport ok = verify_controller(c, m);
  EXPECT_TRUE(ok.passed) << ok.failure;
  EXPECT_TRUE(ok.failure.empty());
  EXPECT_TRUE(ok.path.empty());
  tally.verified += ok.passed;
  if (r.winning == bddfalse) return;
  ++tally.nonempty;

  const std::size_t n = g.n(), k_count = c.modes.size();
  Bits base(n, 0);
  if (kind == "reach") base = targets.at(0) & allowed;
  // Domain states in random order; a (state, mode) where the mode acts: not the reach
  // target, and not advancing (for K = 1 the mode stays the same anyway).
  std::vector<std::size_t> order;
  for (std::size_t s = 0; s < n; ++s) {
    if (win[s] && !base[s]) order.push_back(s);
  }
  std::shuffle(order.begin(), order.end(), rng);
  auto acting_mode_at = [&](std::size_t s) -> std::optional<std::size_t> {
    const std::size_t first = rng() % k_count;
    for (std::size_t i = 0; i < k_count; ++i) {
      const std::size_t k = (first + i) % k_count;
      if (k_count == 1 || !ec.advance[k][s]) return k;
    }
    return std::nullopt;
  };
  auto expect_failure = [&](const Controller& broken, const std::string& what, bool liveness) {
    SCOPED_TRACE(what);
    const VerificationReport rep = verify_controller(broken, m);
    EXPECT_FALSE(rep.passed);
    EXPECT_FALSE(rep.failure.empty());
    EXPECT_FALSE(rep.path.empty());
    if (liveness) {
      EXPECT_TRUE(rep.cycle_start.has_value()) << rep.failure;
    }
    check_path(g, explicit_controller(g, broken), win, rep);
    tally.broken += !rep.passed;
  };

  // (a) No action at a domain state in a mode that acts there.
  for (std::size_t s : order) {
    const auto k = acting_mode_at(s);
    if (!k) continue;
    Controller broken = c;
    broken.modes[*k].pairs &= !state_point(m, g.states[s]);
    expect_failure(broken, "actions removed", false);
    break;
  }
  // (b) A pair whose successors leave the winning set (or that has none); for reach
  // the successor that leaves must not be a target (verify stops there).
  bool added = false;
  for (std::size_t s : order) {
    const auto k = acting_mode_at(s);
    if (!k) continue;
    for (std::size_t a = 0; a < g.actions.size() && !added; ++a) {
      if (std::binary_search(ec.actions[*k][s].begin(), ec.actions[*k][s].end(), a)) continue;
      const auto& succ = g.arena.succ[s][a];
      bool leaves = succ.empty();
      for (std::size_t t : succ)
        leaves = leaves || t == g.invalid() || (!win[t] && !(kind == "reach" && targets[0][t]));
      if (!leaves) continue;
      Controller broken = c;
      broken.modes[*k].pairs |= pair_point(m, g.states[s], g.actions[a]);
      expect_failure(broken, "a pair leaving the winning set", false);
      added = true;
    }
    if (added) break;
  }
  // (c) Liveness: at the states from which the controller can stay out of a target
  // (inside the winning set) forever, every mode does so.
  if (kind != "safety") {
    for (std::size_t t = 0; t < targets.size(); ++t) {
      // On the full arena: the winning set reads the history slots.
      const Game full(m, false);
      bdd target_bdd = bddfalse;
      for (const auto& [name, set] : spec.targets) {
        if (kind != "recurrence" || &set == &spec.targets[t].second) target_bdd |= full.lift(set);
      }
      const SynthesisResult trap = solve_safety(full, r.winning & !target_bdd);
      if (trap.winning == bddfalse) continue;
      Controller broken = c;
      for (ControllerMode& mode : broken.modes) mode.pairs = (mode.pairs & !trap.winning) | trap.modes[0].pairs;
      expect_failure(broken, "a controller that stays out of target " + std::to_string(t), true);
      // The same trap in the mode of target t alone, the others intact: that mode never reaches
      // its target and so never advances, which the per-mode check must see in its own pairs.
      for (std::size_t k = 0; kind == "recurrence" && c.modes.size() > 1 && k < c.modes.size(); ++k) {
        if (c.modes[k].target != spec.targets[t].first) continue;
        Controller one = c;
        one.modes[k].pairs = (one.modes[k].pairs & !trap.winning) | trap.modes[0].pairs;
        expect_failure(one, "mode " + std::to_string(k) + " that stays out of its target", true);
        ++tally.one_mode_broken;
      }
      break;
    }
  }

  // Determinisation: one action per (state, mode), a subset of the admissible ones, and still verified.
  for (const DeterminizationPolicy policy :
       {DeterminizationPolicy::first, DeterminizationPolicy::last, DeterminizationPolicy::min,
        DeterminizationPolicy::max, DeterminizationPolicy::random}) {
    SCOPED_TRACE(std::string(to_string(policy)));
    const Controller d = determinize(c, policy, rng());
    EXPECT_TRUE(d.deterministic());
    ASSERT_EQ(d.modes.size(), c.modes.size());
    const ExplicitController ed = explicit_controller(g, d);
    const Grid& ug = m.layout->slot(m.input).grid;
    auto norm = [&](std::size_t a) {
      double sq = 0;
      for (double v : ug.values_of(g.actions[a])) sq += v * v;
      return sq;
    };
    for (std::size_t k = 0; k < k_count; ++k) {
      EXPECT_TRUE((d.pairs_on_domain(k) & !c.pairs_on_domain(k)) == bddfalse) << "mode " << k;
      EXPECT_EQ(game.states_of(d.pairs_on_domain(k)), game.states_of(c.pairs_on_domain(k))) << "mode " << k;
      EXPECT_EQ(d.modes[k].advance, c.modes[k].advance);
      const Count pairs = Set(d.layout, d.pair_space(), d.pairs_on_domain(k)).count();
      EXPECT_EQ(pairs, Set(c.layout, c.state, game.states_of(c.pairs_on_domain(k))).count());
      if (kind != "reach") {
        EXPECT_EQ(pairs, d.domain_size());
      }
      bool one = true, chosen_by_policy = true;
      for (std::size_t s = 0; s < n; ++s) {
        const auto& all = ec.actions[k][s];
        const auto& got = ed.actions[k][s];
        if (all.empty()) {
          one = one && got.empty();
          continue;
        }
        one = one && got.size() == 1;
        if (got.size() != 1) continue;
        std::size_t want = got[0];
        // Action ids are in lexicographic index order; min/max: the extreme norm, ties to the first.
        if (policy == DeterminizationPolicy::first) want = all.front();
        if (policy == DeterminizationPolicy::last) want = all.back();
        if (policy == DeterminizationPolicy::min || policy == DeterminizationPolicy::max) {
          want = all.front();
          for (std::size_t a : all) {
            if (policy == DeterminizationPolicy::min ? norm(a) < norm(want) : norm(a) > norm(want)) want = a;
          }
        }
        chosen_by_policy = chosen_by_policy && want == got[0] && std::binary_search(all.begin(), all.end(), got[0]);
      }
      EXPECT_TRUE(one) << "not exactly one action per state, mode " << k;
      EXPECT_TRUE(chosen_by_policy) << "mode " << k;
    }
    const VerificationReport rep = verify_controller(d, m);
    EXPECT_TRUE(rep.passed) << rep.failure;
    tally.determinized += rep.passed;
  }
}

// ---- the tests ----

TEST(Synthesis, SafetyAgreesWithTheExplicitGame) {
  Tally tally;
  for (const std::uint64_t seed : {101, 102, 103, 104, 105, 106}) {
    for_each_instance(seed, [&](const Instance& inst, std::mt19937_64& rng) {
      const NcsModel& m = inst.model;
      const Game game(m);
      const ExplicitGame g = explicit_game(m);
      const Bits valid(g.n(), 1);
      EXPECT_EQ(to_bits(g, m, game.expand(game.valid())), valid);
      // Avoid sets (odd cases) or a safe set (even cases).
      const bool with_safe = tally.cases % 2 == 0;
      const PlantSet set = random_plant_set(rng, inst.plant, g, with_safe ? 75 : 25);
      EXPECT_EQ(to_bits(g, m, game.expand(game.lift(set.set))), set.ncs) << inst.label;
      const Bits allowed = with_safe ? set.ncs : minus(valid, set.ncs);
      const bdd allowed_bdd = with_safe ? game.valid() & game.lift(set.set) : game.valid() & !game.lift(set.set);
      const SynthesisResult r = solve_safety(game, allowed_bdd);
      const Bits expected = explicit_safety(g.arena, allowed);
      const Bits win = to_bits(g, m, r.winning);
      ASSERT_EQ(win, expected) << inst.label << ": engine " << count(win) << " states, explicit " << count(expected);
      ASSERT_EQ(r.modes.size(), 1u);
      // The maximal controller: every pair of cpre(W) at W.
      bool maximal = true;
      for (std::size_t s = 0; s < g.n(); ++s) {
        for (std::size_t a = 0; a < g.actions.size(); ++a) {
          const bool want = win[s] && g.arena.cpre(win, s, a);
          const bool got = (r.modes[0].pairs & r.winning & pair_point(m, g.states[s], g.actions[a])) != bddfalse;
          maximal = maximal && want == got;
        }
      }
      EXPECT_TRUE(maximal) << inst.label << ": the safety pairs are not cpre(W) at W";
      Acceptance spec{Acceptance::Goal::stay, {}, {}, std::nullopt};
      if (with_safe)
        spec.safe = std::make_pair(std::string("safe"), m.lift(set.set));
      else
        spec.avoid.push_back({"avoid", m.lift(set.set)});
      check_controller(inst, game, g, r, win, allowed, {}, spec, rng, tally);
      ++tally.cases;
      tally.nontrivial += count(win) > 0 && win != allowed;
    });
  }
  EXPECT_EQ(tally.cases, 216);
  EXPECT_GE(tally.nontrivial, 40) << "the random instances are too often trivial";
  EXPECT_EQ(tally.verified, tally.cases);
  EXPECT_EQ(tally.determinized, 5 * tally.nonempty);
  EXPECT_GE(tally.broken, 60);
}

TEST(Synthesis, ReachAgreesWithTheExplicitGame) {
  Tally tally;
  int bounded = 0;
  for (const std::uint64_t seed : {201, 202, 203, 204, 205, 206}) {
    for_each_instance(seed, [&](const Instance& inst, std::mt19937_64& rng) {
      const NcsModel& m = inst.model;
      const Game game(m);
      const ExplicitGame g = explicit_game(m);
      const Bits valid(g.n(), 1);
      const PlantSet target = random_plant_set(rng, inst.plant, g, 30);
      const PlantSet avoid = random_plant_set(rng, inst.plant, g, 20);  // may overlap the target
      const Bits allowed = minus(valid, avoid.ncs);
      const bdd target_bdd = game.lift(target.set), allowed_bdd = game.valid() & !game.lift(avoid.set);
      const SynthesisResult r = solve_reach(game, target_bdd, allowed_bdd);
      std::vector<Bits> layers;
      const Bits expected = explicit_attractor(g.arena, target.ncs & allowed, allowed, &layers);
      const Bits win = to_bits(g, m, r.winning);
      ASSERT_EQ(win, expected) << inst.label << ": engine " << count(win) << " states, explicit " << count(expected);
      EXPECT_EQ(r.statistics.iterations, layers.size() - 1) << inst.label;
      // Layered pairs: a state first reached in layer i keeps cpre(Z_{i-1}); the base every action staying in C.
      ASSERT_EQ(r.modes.size(), 1u);
      bool layered = true;
      for (std::size_t s = 0; s < g.n(); ++s) {
        std::size_t layer = 0;
        while (layer < layers.size() && !layers[layer][s]) ++layer;
        for (std::size_t a = 0; a < g.actions.size(); ++a) {
          const bool want = layer == layers.size() ? false
              : layer == 0                         ? g.arena.cpre(valid, s, a)
                                                   : g.arena.cpre(layers[layer - 1], s, a);
          const bool got = (r.modes[0].pairs & r.winning & pair_point(m, g.states[s], g.actions[a])) != bddfalse;
          layered = layered && want == got;
        }
      }
      EXPECT_TRUE(layered) << inst.label << ": the reach pairs are not the first layer's";
      // Bounded reach: at most h layers beyond the target.
      for (std::size_t h : {std::size_t{0}, std::size_t{1}, std::size_t{2}}) {
        const SynthesisResult rb = solve_reach(game, target_bdd, allowed_bdd, h);
        EXPECT_EQ(to_bits(g, m, rb.winning), layers[std::min(h, layers.size() - 1)]) << inst.label << " horizon " << h;
        bounded += h < layers.size() - 1;
      }
      const Acceptance spec{
          Acceptance::Goal::reach, {{"target", m.lift(target.set)}}, {{"avoid", m.lift(avoid.set)}}, std::nullopt};
      check_controller(inst, game, g, r, win, allowed, {target.ncs}, spec, rng, tally);
      ++tally.cases;
      tally.nontrivial += count(win) > count(target.ncs & allowed) && win != allowed;
    });
  }
  EXPECT_EQ(tally.cases, 216);
  EXPECT_GE(tally.nontrivial, 15) << "the random instances are too often trivial";
  EXPECT_GE(bounded, 30) << "the horizons never cut the reach";
  EXPECT_EQ(tally.verified, tally.cases);
  EXPECT_EQ(tally.determinized, 5 * tally.nonempty);
  EXPECT_GE(tally.broken, 30);
}

TEST(Synthesis, PersistenceAgreesWithTheExplicitGame) {
  Tally tally;
  int beyond_safe = 0;
  for (const std::uint64_t seed : {301, 302, 303, 304, 305, 306}) {
    for_each_instance(seed, [&](const Instance& inst, std::mt19937_64& rng) {
      const NcsModel& m = inst.model;
      const Game game(m);
      const ExplicitGame g = explicit_game(m);
      const Bits valid(g.n(), 1);
      const PlantSet target = random_plant_set(rng, inst.plant, g, 55);
      const PlantSet avoid = random_plant_set(rng, inst.plant, g, 15);
      const Bits allowed = minus(valid, avoid.ncs);
      const SynthesisResult r = solve_persistence(game, game.lift(target.set), game.valid() & !game.lift(avoid.set));
      const Bits expected = explicit_persistence(g.arena, target.ncs, allowed);
      const Bits win = to_bits(g, m, r.winning);
      ASSERT_EQ(win, expected) << inst.label << ": engine " << count(win) << " states, explicit " << count(expected);
      // The winning set contains the safety region inside the target, and lies in the safety region.
      EXPECT_TRUE(subset(explicit_safety(g.arena, target.ncs & allowed), win));
      EXPECT_TRUE(subset(win, explicit_safety(g.arena, allowed)));
      const Acceptance spec{Acceptance::Goal::stay_eventually,
                            {{"target", m.lift(target.set)}},
                            {{"avoid", m.lift(avoid.set)}},
                            std::nullopt};
      check_controller(inst, game, g, r, win, allowed, {target.ncs}, spec, rng, tally);
      ++tally.cases;
      tally.nontrivial += count(win) > 0 && win != allowed;
      // Something won that is not already safe inside the target (the outer iteration matters).
      beyond_safe += count(win) > count(explicit_safety(g.arena, target.ncs & allowed));
    });
  }
  EXPECT_EQ(tally.cases, 216);
  EXPECT_GE(tally.nontrivial, 20) << "the random instances are too often trivial";
  EXPECT_GE(beyond_safe, 5) << "the winning sets are only the safe parts of the target";
  EXPECT_EQ(tally.verified, tally.cases);
  EXPECT_EQ(tally.determinized, 5 * tally.nonempty);
  EXPECT_GE(tally.broken, 40);
}

// Persistence whose winning set needs several rounds of "stay in T, else be attracted into what
// already wins": a chain 0 (T, a self-loop) <- 1 <- 2 (T, to {2, 1}) <- 3 <- 4 (T, to {4, 3})
// <- 5 under input 0 (input 1 leads back to 5), behind a (1,2) network. A round adds the next T state
// (the environment may keep it in T or move it on) and its attractor the state before: four outer
// iterations (the last finds nothing new), on BDDs, on the arena and moving between them, the
// same winning set (the explicit oracle's: everything) and the same controller.
TEST(Synthesis, PersistenceAlternatesStayingInTheTargetAndItsAttractor) {
  const std::vector<std::vector<std::uint64_t>> succ{{0}, {0}, {2, 1}, {2}, {4, 3}, {4}};
  std::vector<Transition> t;
  for (std::uint64_t s = 0; s < succ.size(); ++s) {
    for (std::uint64_t next : succ[s]) t.push_back({s, 0, next});
    t.push_back({s, 1, 5});
  }
  const Grid xg = test::box_grid({6}), ug = test::centred_grid({2});
  const auto layout = test::plant_layout(xg, ug);
  Set states = Set::empty(layout, {{0, Copy::current}}), target_set = states;
  for (std::uint64_t s = 0; s < succ.size(); ++s) {
    const std::uint64_t point[] = {s};
    states = states | Set::point(layout, {{0, Copy::current}}, point);
    if (s % 2 == 0) target_set = target_set | Set::point(layout, {{0, Copy::current}}, point);
  }
  const PlantModel plant{
      layout, ExplicitSystem::from_transitions(6, 2, t).to_relation(layout, 0, 1, 0), states, {}, 1.0, nullptr, nullptr,
      nullptr};
  const NcsModel m = expand(plant, "prolonged", constant(1, 2), std::vector<std::uint64_t>{0}, {});
  const ExplicitGame g = explicit_game(m);
  const Bits all(g.n(), 1);
  Bits target(g.n(), 0);
  for (std::size_t s = 0; s < g.n(); ++s) target[s] = g.states[s][g.x1_offset] % 2 == 0;
  const Bits expected = explicit_persistence(g.arena, target, all);
  ASSERT_EQ(expected, all);
  const Game bdd_game(m, true, GameEngine::bdd), arena_game(m, true, GameEngine::explicit_arena);
  Game moving(m, true, GameEngine::automatic);
  moving.set_arena_threshold(0, 0);
  ASSERT_NE(arena_game.explicit_arena(), nullptr);
  const bdd lifted = bdd_game.lift(target_set);
  const SynthesisResult on_bdds = solve_persistence(bdd_game, lifted, bdd_game.valid());
  EXPECT_EQ(to_bits(g, m, on_bdds.winning), expected);
  EXPECT_EQ(on_bdds.statistics.iterations, 4u);
  for (const Game* other : {&arena_game, static_cast<const Game*>(&moving)}) {
    const SynthesisResult r = solve_persistence(*other, lifted, other->valid());
    EXPECT_EQ(r.winning, on_bdds.winning);
    ASSERT_EQ(r.modes.size(), 1u);
    EXPECT_EQ(r.modes[0].pairs, on_bdds.modes[0].pairs);
    EXPECT_EQ(r.statistics.iterations, on_bdds.statistics.iterations);
    EXPECT_EQ(r.statistics.inner_iterations, on_bdds.statistics.inner_iterations);
  }
}

TEST(Synthesis, RecurrenceAgreesWithTheExplicitGame) {
  Tally tally;
  std::map<std::size_t, int> nontrivial_by_k;
  for (const std::uint64_t seed : {401, 402, 403, 404, 405, 406}) {
    for_each_instance(seed, [&](const Instance& inst, std::mt19937_64& rng) {
      const NcsModel& m = inst.model;
      const Game game(m);
      const ExplicitGame g = explicit_game(m);
      const Bits valid(g.n(), 1);
      const PlantSet avoid = random_plant_set(rng, inst.plant, g, 10);
      const Bits allowed = minus(valid, avoid.ncs);
      const bdd allowed_bdd = game.valid() & !game.lift(avoid.set);
      for (std::size_t k_count = 1; k_count <= 3; ++k_count) {
        std::vector<PlantSet> sets;
        std::vector<Bits> targets;
        std::vector<bdd> target_bdds;
        std::vector<std::string> names;
        Acceptance spec{Acceptance::Goal::visit_each, {}, {{"avoid", m.lift(avoid.set)}}, std::nullopt};
        for (std::size_t k = 0; k < k_count; ++k) {
          sets.push_back(random_plant_set(rng, inst.plant, g, 45));
          targets.push_back(sets.back().ncs);
          target_bdds.push_back(game.lift(sets.back().set));
          names.push_back("t" + std::to_string(k));
          spec.targets.push_back({names.back(), m.lift(sets.back().set)});
        }
        const SynthesisResult r = solve_recurrence(game, target_bdds, names, allowed_bdd);
        {
          // The reduced arena (history slots left out) gives the fixed point of the full one.
          const Game full(m, false);
          EXPECT_FALSE(full.reduced());
          // (Under an actuator delay from 0, a plant whose input changes nothing leaves w1 unread.)
          if (inst.label.rfind("information 1:1,0:", 0) != 0) {
            EXPECT_EQ(game.reduced(), m.plant_slots().size() > 1) << inst.label;
          }
          std::vector<bdd> full_targets;
          for (const PlantSet& t : sets) full_targets.push_back(full.lift(t.set));
          const SynthesisResult rf = solve_recurrence(full, full_targets, names, full.valid() & !full.lift(avoid.set));
          EXPECT_EQ(rf.winning, r.winning) << inst.label << ", K = " << k_count;
        }
        const Bits expected = explicit_recurrence(g.arena, targets, allowed);
        const Bits win = to_bits(g, m, r.winning);
        ASSERT_EQ(win, expected) << inst.label << ", K = " << k_count << ": engine " << count(win)
                                 << " states, explicit " << count(expected);
        ASSERT_EQ(r.modes.size(), k_count);
        for (std::size_t k = 0; k < k_count; ++k) EXPECT_EQ(r.modes[k].target, names[k]);
        // For K = 1 the same as the Büchi game itself; always inside the safety region.
        if (k_count == 1) {
          EXPECT_EQ(win, explicit_buchi(g.arena, targets[0] & allowed, allowed));
        }
        EXPECT_TRUE(subset(win, explicit_safety(g.arena, allowed)));
        check_controller(inst, game, g, r, win, allowed, targets, spec, rng, tally);
        ++tally.cases;
        const bool nontrivial = count(win) > 0 && win != allowed;
        tally.nontrivial += nontrivial;
        nontrivial_by_k[k_count] += nontrivial;
      }
    });
  }
  EXPECT_EQ(tally.cases, 648);
  EXPECT_GE(tally.nontrivial, 50) << "the random instances are too often trivial";
  EXPECT_GE(nontrivial_by_k[1], 20);
  EXPECT_GE(nontrivial_by_k[2], 12);
  EXPECT_GE(nontrivial_by_k[3], 8);
  EXPECT_EQ(tally.verified, tally.cases);
  EXPECT_EQ(tally.determinized, 5 * tally.nonempty);
  EXPECT_GE(tally.broken, 100);
  EXPECT_GE(tally.one_mode_broken, 10) << "too few recurrences broken in one mode of several";
}

// The deterministic shortcut of pre_states (one relational product, no pairs)
// equals the projection of the pairs' pre, on deterministic and other games.
TEST(Synthesis, PreStatesEqualsTheProjectedPre) {
  int deterministic = 0, checked = 0;
  for (const std::uint64_t seed : {501, 503}) {
    for_each_instance(seed, [&](const Instance& inst, std::mt19937_64& rng) {
      const NcsModel& m = inst.model;
      for (const bool reduce : {true, false}) {
        const Game game(m, reduce);
        const bool expect_deterministic = inst.label.find("(deterministic)") != std::string::npos &&
            inst.label.rfind("prolonged", 0) == 0;
        if (expect_deterministic) {
          EXPECT_TRUE(game.deterministic()) << inst.label;
        }
        deterministic += game.deterministic();
        const ExplicitGame g = explicit_game(m);
        for (int round = 0; round < 4; ++round) {
          const PlantSet z = random_plant_set(rng, inst.plant, g, 60);
          const bdd zs = game.lift(z.set);
          EXPECT_EQ(game.pre_states(zs), game.states_of(game.pre(zs))) << inst.label;
          ++checked;
        }
      }
    });
  }
  EXPECT_GE(deterministic, 20);
  EXPECT_GE(checked, 200);
}

// The explicit engine (detail/explicit_arena.hpp) against the BDD engine: its sets, its
// predecessor and its pairs equal the BDD ones, and every fixed point that runs on it gives
// the same winning set, controller and iteration count, on every rule's random games.
TEST(Synthesis, TheExplicitEngineEqualsTheBddEngine) {
  int arenas = 0, split = 0, solved = 0, nontrivial_recurrences = 0, nontrivial_persistences = 0, frontiers = 0,
      keyed_by_action = 0;
  std::uint64_t frontier_states = 0, arena_states = 0;
  for (const std::uint64_t seed : {601, 602, 603}) {
    for_each_instance(seed, [&](const Instance& inst, std::mt19937_64& rng) {
      const NcsModel& m = inst.model;
      for (const bool reduce : {true, false}) {
        const Game bdd_game(m, reduce, GameEngine::bdd);
        ASSERT_EQ(bdd_game.explicit_arena(), nullptr);
        {
          // The shift-register rules fit (but a plant whose inputs change nothing: no slot copies the action).
          const Game probe(m, reduce, GameEngine::automatic);
          if (!probe.explicit_arena()) continue;
        }
        Game explicit_game_(m, reduce, GameEngine::explicit_arena);
        explicit_game_.set_frontier_share(1e9);  // the frontier wherever it exists (the others: where it pays off)
        // Automatic, moving to the arena after the first iteration on BDDs (a fresh game for
        // each solver: once moved, a game's later fixed points start on the arena).
        auto moving = [&] {
          auto g = std::make_unique<Game>(m, reduce, GameEngine::automatic);
          g->set_arena_threshold(0, 0);
          return g;
        };
        const auto mixed_game = moving();
        const Game& mixed = *mixed_game;
        const detail::ExplicitArena* arena = explicit_game_.explicit_arena();
        ++arenas;
        split += arena->parts() > 1;
        keyed_by_action += arena->keyed_by_action();
        EXPECT_EQ(arena->to_bdd(arena->valid()), explicit_game_.valid()) << inst.label;
        const ExplicitGame g = explicit_game(m);
        for (int round = 0; round < 3; ++round) {
          const bdd z = bdd_game.lift(random_plant_set(rng, inst.plant, g, 60).set);
          const bdd care = bdd_game.lift(random_plant_set(rng, inst.plant, g, 70).set);
          const auto zb = arena->from_bdd(z), cb = arena->from_bdd(care);
          EXPECT_EQ(arena->to_bdd(zb), z) << inst.label;
          EXPECT_EQ(arena->to_bdd(arena->pre_states(zb, nullptr)), bdd_game.pre_states(z)) << inst.label;
          EXPECT_EQ(arena->to_bdd(arena->pre_states(zb, &cb)), bdd_game.pre_states(z) & care) << inst.label;
          if (arena->indexes_predecessors()) {
            // The frontier: where z changes on some words, pre changes only on their predecessors.
            detail::ExplicitArena::Bits changed(zb.size()), other = zb;
            for (std::size_t w = 0; w < zb.size(); ++w) {
              if (rng() % 8 == 0) changed[w] = cb[w] | (rng() & 1 ? zb[w] : 0);
              other[w] ^= changed[w];
            }
            const auto around = arena->predecessors_of(changed);
            ASSERT_TRUE(around.has_value()) << inst.label;
            const auto before = arena->pre_states(zb, nullptr), after = arena->pre_states(other, nullptr);
            for (std::size_t w = 0; w < zb.size(); ++w) {
              ASSERT_EQ((before[w] ^ after[w]) & ~(*around)[w], 0u) << inst.label << ": word " << w;
              frontier_states += static_cast<std::uint64_t>(std::popcount((*around)[w] & arena->valid()[w]));
              arena_states += static_cast<std::uint64_t>(std::popcount(arena->valid()[w]));
            }
            ++frontiers;
          }
          const detail::ExplicitArena::Bits* zs[] = {&zb};
          const detail::ExplicitArena::Bits* cs[] = {&cb};
          if (const auto pairs = arena->pairs(zs, cs)) {
            EXPECT_EQ(*pairs, bdd_game.pre_within(z, care)) << inst.label;
            // In chunks of 2^2..2^12 entries: prefixes that fix some bits of every slot.
            for (int c : {2, 5, 12}) EXPECT_EQ(*arena->pairs(zs, cs, c), *pairs) << inst.label << " chunks " << c;
          } else {
            ADD_FAILURE() << inst.label << ": the pairs cannot be made in chunks";
          }
        }
        const bdd allowed = bdd_game.valid() & !bdd_game.lift(random_plant_set(rng, inst.plant, g, 20).set);
        const bdd target = bdd_game.lift(random_plant_set(rng, inst.plant, g, 30).set);
        // Recurrence on the arena makes each mode's pairs from a second pass over its attractor
        // (its rings are not kept), persistence its pairs in one construction: only their pre
        // calls differ.
        auto same = [&](const SynthesisResult& a, const SynthesisResult& b, const char* what, bool same_calls = true) {
          EXPECT_EQ(a.winning, b.winning) << inst.label << " " << what;
          ASSERT_EQ(a.modes.size(), b.modes.size());
          for (std::size_t k = 0; k < a.modes.size(); ++k) {
            EXPECT_EQ(a.modes[k].pairs, b.modes[k].pairs) << what;
            EXPECT_EQ(a.modes[k].advance, b.modes[k].advance) << what;
            EXPECT_EQ(a.modes[k].target, b.modes[k].target) << what;
          }
          EXPECT_EQ(a.statistics.iterations, b.statistics.iterations) << inst.label << " " << what;
          EXPECT_EQ(a.statistics.inner_iterations, b.statistics.inner_iterations) << inst.label << " " << what;
          if (same_calls) {
            EXPECT_EQ(a.statistics.pre_calls, b.statistics.pre_calls) << inst.label << " " << what;
          }
          ++solved;
        };
        const SynthesisResult safety = solve_safety(bdd_game, allowed), reach = solve_reach(bdd_game, target, allowed);
        same(safety, solve_safety(explicit_game_, allowed), "safety");
        same(safety, solve_safety(mixed, allowed), "safety, moving");
        same(reach, solve_reach(explicit_game_, target, allowed), "reach");
        same(reach, solve_reach(mixed, target, allowed), "reach, moving");
        // Every BDD layer narrowed to the last layer's predecessors, or none: the same pairs.
        for (const Game::Narrowing n : {Game::Narrowing::always, Game::Narrowing::never}) {
          Game narrowed(m, reduce, GameEngine::bdd);
          narrowed.set_narrowing(n);
          same(reach, solve_reach(narrowed, target, allowed), "reach, narrowed or not");
        }
        same(solve_reach(bdd_game, target, allowed, 1), solve_reach(explicit_game_, target, allowed, 1), "reach 1");
        same(solve_reach(bdd_game, target, allowed, 2), solve_reach(*moving(), target, allowed, 2), "reach 2, moving");
        const SynthesisResult persistence = solve_persistence(bdd_game, target, allowed);
        same(persistence, solve_persistence(explicit_game_, target, allowed), "persistence", false);
        same(persistence, solve_persistence(*moving(), target, allowed), "persistence, moving", false);
        // Beyond the safe part of the target: the attractor and the outer iterations matter.
        nontrivial_persistences += persistence.winning != solve_safety(bdd_game, target & allowed).winning;
        // Recurrence over one and two targets (and a target that loses everything).
        const bdd second = bdd_game.lift(random_plant_set(rng, inst.plant, g, 40).set);
        for (const std::vector<bdd>& ts :
             {std::vector<bdd>{target}, std::vector<bdd>{target, second}, std::vector<bdd>{bddfalse}}) {
          const std::vector<std::string> names{"a", "b"};
          const std::vector<std::string> used(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(ts.size()));
          const SynthesisResult rec = solve_recurrence(bdd_game, ts, used, allowed);
          same(rec, solve_recurrence(explicit_game_, ts, used, allowed), "recurrence", false);
          same(rec, solve_recurrence(*moving(), ts, used, allowed), "recurrence, moving", false);
          nontrivial_recurrences += rec.winning != bddfalse && rec.statistics.iterations >= 2;
        }
      }
    });
  }
  EXPECT_GE(arenas, 180);  // of 216 games
  EXPECT_GE(split, 20) << "G is too seldom stored as parts";
  EXPECT_GE(keyed_by_action, 20) << "too few arenas key a part of G by the action";
  EXPECT_GE(frontiers, 3 * 150) << "too few arenas index their predecessors";
  // An eighth of the words changed: their predecessors are far from every state.
  EXPECT_LT(frontier_states, arena_states / 2);
  EXPECT_EQ(solved, 16 * arenas);
  EXPECT_GE(nontrivial_persistences, 10) << "the persistences are too seldom more than the safe part of the target";
  EXPECT_GE(nontrivial_recurrences, 40) << "the recurrences are too often decided in one iteration";
}

// Small games (below 2^20 words) move to the arena only when a BDD predecessor takes a
// second: never in these, so their statistics do not depend on the machine's load; with that
// time set to zero they move, and a moved game starts its next fixed point on the arena.
TEST(Synthesis, SmallGamesMoveOnlyWhenTheirBddsAreSlow) {
  int moved = 0;
  for_each_instance(608, [&](const Instance& inst, std::mt19937_64& rng) {
    const NcsModel& m = inst.model;
    {
      const Game shape(m, true, GameEngine::automatic);
      if (!shape.explicit_arena()) return;
    }
    const Game slow_ok(m);
    const ExplicitGame g = explicit_game(m);
    const bdd allowed = slow_ok.valid() & !slow_ok.lift(random_plant_set(rng, inst.plant, g, 20).set);
    const SynthesisResult kept = solve_safety(slow_ok, allowed);
    EXPECT_FALSE(slow_ok.arena_built()) << inst.label;
    EXPECT_EQ(slow_ok.arena_in_use(), nullptr) << inst.label;
    Game eager(m);
    eager.set_arena_threshold(0, 1 << 20, 0);
    const SynthesisResult safety = solve_safety(eager, allowed);
    EXPECT_EQ(safety.winning, kept.winning) << inst.label;
    if (safety.statistics.iterations > 1) {
      EXPECT_NE(eager.arena_in_use(), nullptr) << inst.label;
      moved += eager.arena_in_use() != nullptr;
    }
  });
  EXPECT_GE(moved, 10);
}

// A game the explicit engine cannot play is an error when it is asked for by name.
TEST(Synthesis, TheExplicitEngineRefusesWhatItCannotPlay) {
  bool refused = false;
  for_each_instance(607, [&](const Instance& inst, std::mt19937_64&) {
    if (refused) return;
    const Game game(inst.model, true, GameEngine::explicit_arena);
    try {
      game.explicit_arena();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("the explicit engine cannot play this game"), std::string::npos);
      refused = true;
    }
  });
  EXPECT_TRUE(refused) << "every random game fits the explicit arena: the refusal is untested";
  EXPECT_EQ(parse_game_engine("bdd"), GameEngine::bdd);
  EXPECT_THROW(parse_game_engine("fast"), Error);
}

// The explicit oracles themselves, on a hand-made three-state game.
TEST(Synthesis, ExplicitOraclesOnAFixedGame) {
  // 0 -a0-> 1, 0 -a1-> {0, 2}, 1 -a0-> 0, 1 -a1-> 2, 2 -a0-> 2, 2 -a1-> 3 (outside C).
  Arena g;
  g.succ = {{{1}, {0, 2}}, {{0}, {2}}, {{2}, {3}}};
  const Bits all{1, 1, 1};
  EXPECT_EQ(explicit_safety(g, all), (Bits{1, 1, 1}));
  EXPECT_EQ(explicit_safety(g, Bits{1, 1, 0}), (Bits{1, 1, 0}));
  EXPECT_EQ(explicit_attractor(g, Bits{0, 0, 1}, all), (Bits{1, 1, 1}));
  EXPECT_EQ(explicit_attractor(g, Bits{0, 0, 1}, Bits{1, 0, 1}), (Bits{0, 0, 1}));
  EXPECT_EQ(explicit_buchi(g, Bits{0, 1, 0}, all), (Bits{1, 1, 0}));
  EXPECT_EQ(explicit_buchi(g, Bits{0, 0, 1}, all), (Bits{1, 1, 1}));
  EXPECT_EQ(explicit_recurrence(g, {Bits{1, 0, 0}, Bits{0, 1, 0}}, all), (Bits{1, 1, 0}));
  EXPECT_EQ(explicit_recurrence(g, {Bits{0, 1, 0}, Bits{0, 0, 1}}, all), (Bits{0, 0, 0}));
  EXPECT_EQ(explicit_persistence(g, Bits{0, 0, 1}, all), (Bits{1, 1, 1}));
  EXPECT_EQ(explicit_persistence(g, Bits{1, 1, 0}, all), (Bits{1, 1, 0}));
  EXPECT_EQ(explicit_persistence(g, Bits{0, 1, 0}, all), (Bits{0, 0, 0}));
  const std::vector<std::vector<std::size_t>> cycle{{1}, {0}, {2}};
  EXPECT_TRUE(cycle_through(cycle, all, Bits{1, 0, 0}));
  EXPECT_TRUE(cycle_through(cycle, all, Bits{0, 0, 1}));
  EXPECT_FALSE(cycle_through(cycle, Bits{1, 0, 0}, Bits{1, 0, 0}));
  EXPECT_FALSE(cycle_through(cycle, Bits{1, 1, 1}, Bits{0, 0, 0}));
}

// ---- automaton specifications: the product game against an explicit product ----

// The explicit product of the game with the automaton, built here from the
// game's arena and the labels (independently of automaton_product): node
// s * |Q| + q; from (s, q) under a the automaton reads L(s).
struct ExplicitProduct {
  Arena arena;
  std::vector<Bits> marked;  // per mark: the nodes whose next automaton transition carries it
};

ExplicitProduct explicit_product(const ExplicitGame& g, const OmegaAutomaton& a, const std::vector<Bits>& labels) {
  const std::size_t n = g.n(), nq = a.states();
  ExplicitProduct p;
  p.arena.succ.assign(n * nq, {});
  p.marked.assign(a.mark_count(), Bits(n * nq, 0));
  for (std::size_t s = 0; s < n; ++s) {
    Letter letter = 0;
    for (std::size_t i = 0; i < labels.size(); ++i) letter |= labels[i][s] ? Letter{1} << i : 0;
    for (std::size_t q = 0; q < nq; ++q) {
      const std::size_t node = s * nq + q, next = a.next(q, letter);
      for (unsigned m = 0; m < a.mark_count(); ++m) p.marked[m][node] = (a.marks(q, letter) >> m & 1U) != 0;
      p.arena.succ[node].resize(g.arena.succ[s].size());
      for (std::size_t act = 0; act < g.arena.succ[s].size(); ++act) {
        for (std::size_t t : g.arena.succ[s][act])
          p.arena.succ[node][act].push_back(t == g.invalid() ? p.arena.invalid() : t * nq + next);
      }
    }
  }
  return p;
}

// The winning nodes of the raw condition: Inf-only conjunctions as (generalized)
// Büchi, Fin-only conjunctions as FG outside the marks, t as safety. A single
// Inf(m) that only states looping on every letter with m carry is a co-safe
// goal, met once such a state is reached (as `reach`: whether or not the run
// can go on from there).
Bits explicit_acceptance(const ExplicitProduct& p, const OmegaAutomaton& a) {
  using Kind = AcceptanceCondition::Kind;
  const AcceptanceCondition& c = a.acceptance();
  const Bits all(p.arena.n(), 1);
  if (c.kind == Kind::inf) {
    std::vector<bool> done(a.states(), true), carries(a.states(), false);
    for (std::size_t q = 0; q < a.states(); ++q) {
      for (Letter l = 0; l < a.letters(); ++l) {
        const bool marked = (a.marks(q, l) >> c.mark & 1U) != 0;
        carries[q] = carries[q] || marked;
        done[q] = done[q] && marked && a.next(q, l) == q;
      }
    }
    bool co_safe = true;
    for (std::size_t q = 0; q < a.states(); ++q) co_safe = co_safe && (!carries[q] || done[q]);
    if (co_safe) {
      Bits base(p.arena.n(), 0);
      for (std::size_t node = 0; node < p.arena.n(); ++node) base[node] = done[node % a.states()];
      return explicit_attractor(p.arena, base, all);
    }
  }
  std::vector<const AcceptanceCondition*> terms;
  if (c.kind == Kind::all_of) {
    for (const auto& o : c.operands) terms.push_back(&o);
  } else if (c.kind != Kind::always) {
    terms.push_back(&c);
  }
  if (terms.empty()) return explicit_safety(p.arena, all);
  if (std::all_of(terms.begin(), terms.end(), [](auto* t) { return t->kind == Kind::inf; })) {
    std::vector<Bits> targets;
    for (auto* t : terms) targets.push_back(p.marked[t->mark]);
    return targets.size() == 1 ? explicit_buchi(p.arena, targets[0], all) : explicit_recurrence(p.arena, targets, all);
  }
  Bits outside = all;
  for (auto* t : terms) {
    EXPECT_EQ(t->kind, Kind::fin) << "the oracle plays Inf-only or Fin-only conditions";
    outside = minus(outside, p.marked[t->mark]);
  }
  return explicit_persistence(p.arena, outside, all);
}

// An automaton over the propositions a and b played on m as the pipeline plays
// it; the engine's winning set on the explicit product's nodes, and verify's
// verdict on its controller (none when nothing wins).
struct PlayedAutomaton {
  ExplicitProduct product;  // the test's own
  Bits win;
  std::optional<VerificationReport> report;
  std::string reading;
  Acceptance::Goal goal;
};

PlayedAutomaton play(const NcsModel& m, const ExplicitGame& g, const OmegaAutomaton& automaton, const PlantSet& a,
                     const PlantSet& b) {
  std::vector<std::pair<std::string, Set>> sets;
  std::vector<Bits> labels;
  for (const std::string& p : automaton.propositions()) {
    sets.emplace_back(p, p == "a" ? a.set : b.set);
    labels.push_back(p == "a" ? a.ncs : b.ncs);
  }
  const AutomatonProduct product = automaton_product(m, automaton, sets, Context::get());
  const AutomatonObjective objective = automaton_objective(automaton, product);
  const Game game(product.model);
  const SynthesisResult r = solve_automaton_objective(game, objective, game.valid());
  PlayedAutomaton out{explicit_product(g, automaton, labels), {}, std::nullopt, objective.reading, objective.goal};
  out.win.assign(out.product.arena.n(), 0);
  for (std::size_t s = 0; s < g.n(); ++s) {
    for (std::size_t q = 0; q < automaton.states(); ++q) {
      Element e{q};
      e.insert(e.end(), g.states[s].begin(), g.states[s].end());
      out.win[s * automaton.states() + q] = (r.winning & state_point(product.model, e)) != bddfalse;
    }
  }
  if (r.winning != bddfalse) {
    const Controller c = controller_of(product.model, r, "automaton", objective_acceptance(objective, product));
    out.report = verify_controller(c, product.model);
  }
  return out;
}

// Zielonka's algorithm on an explicit game graph (max-even; owner 0 the
// controller), independent of the engine's symbolic one: the nodes player 0 wins.
struct ExplicitParityGame {
  std::vector<std::vector<std::size_t>> succ;
  std::vector<int> owner;
  std::vector<unsigned> priority;
};

Bits explicit_zielonka_attractor(const ExplicitParityGame& g, const Bits& in, const Bits& target, int player) {
  Bits z = target & in;
  for (bool grown = true; grown;) {
    grown = false;
    for (std::size_t v = 0; v < g.succ.size(); ++v) {
      if (!in[v] || z[v]) continue;
      bool some = false, all = true;
      for (std::size_t w : g.succ[v]) {
        if (!in[w]) continue;
        some = some || z[w];
        all = all && z[w];
      }
      if (g.owner[v] == player ? some : all) z[v] = 1, grown = true;
    }
  }
  return z;
}

Bits explicit_zielonka(const ExplicitParityGame& g, const Bits& in) {  // player 0's winning nodes in the subgame
  if (count(in) == 0) return Bits(in.size(), 0);
  unsigned d = 0;
  for (std::size_t v = 0; v < in.size(); ++v)
    if (in[v]) d = std::max(d, g.priority[v]);
  const int i = static_cast<int>(d % 2);
  Bits top(in.size(), 0);
  for (std::size_t v = 0; v < in.size(); ++v) top[v] = in[v] && g.priority[v] == d;
  const Bits a = explicit_zielonka_attractor(g, in, top, i);
  const Bits w0 = explicit_zielonka(g, minus(in, a));
  const Bits w_opponent = i == 0 ? minus(minus(in, a), w0) : w0;  // the other player's part of the subgame
  if (count(w_opponent) == 0) return i == 0 ? in : Bits(in.size(), 0);
  const Bits b = explicit_zielonka_attractor(g, in, w_opponent, 1 - i);
  const Bits rest = explicit_zielonka(g, minus(in, b));
  if (i == 0) return rest;
  Bits won = rest;
  for (std::size_t v = 0; v < won.size(); ++v) won[v] = won[v] || b[v];
  return won;
}

// The product arena as a parity game: states (player 0) choose a pair with a successor
// (player 1), which chooses the successor; leaving the states loses (node `lost`). The
// nodes of `done` (in an accepting sink: docs/specs.md plays them as reach) are won there.
Bits explicit_parity(const Arena& arena, const std::vector<unsigned>& priority, const Bits& done) {
  const std::size_t n = arena.n(), lost = n;
  ExplicitParityGame g;
  g.succ.assign(n + 1, {});
  g.owner.assign(n + 1, 0);
  g.priority.assign(n + 1, 0);
  g.succ[lost] = {lost};
  g.priority[lost] = 1;
  for (std::size_t s = 0; s < n; ++s) {
    g.priority[s] = done[s] ? 0 : priority[s];
    if (done[s]) {
      g.succ[s] = {s};
      continue;
    }
    for (const auto& targets : arena.succ[s]) {
      if (targets.empty()) continue;
      const std::size_t pair = g.succ.size();
      g.succ.emplace_back();
      g.owner.push_back(1);
      g.priority.push_back(0);
      for (std::size_t t : targets) g.succ[pair].push_back(t == arena.invalid() ? lost : t);
      g.succ[s].push_back(pair);
    }
    if (g.succ[s].empty()) g.succ[s].push_back(lost);
  }
  const Bits won = explicit_zielonka(g, Bits(g.succ.size(), 1));
  return Bits(won.begin(), won.begin() + static_cast<std::ptrdiff_t>(n));
}

// McNaughton-Zielonka on an explicit game whose nodes carry mark sets, for any condition on the
// union of the marks seen infinitely often (the engine plays such conditions through the parity
// automaton of zielonka_tree.hpp; this solver knows nothing of it): player 0's nodes in `in`.
Bits explicit_muller(const ExplicitParityGame& g, const std::vector<MarkSet>& marks,
                     const std::function<bool(MarkSet)>& accepts, const Bits& in) {
  const Bits none(in.size(), 0);
  if (count(in) == 0) return none;
  MarkSet seen = 0;
  for (std::size_t v = 0; v < in.size(); ++v)
    if (in[v]) seen |= marks[v];
  const bool top = accepts(seen);
  const int sigma = top ? 0 : 1;
  std::vector<MarkSet> other, children;  // proper subsets judged otherwise; the largest of them
  for (MarkSet d = (seen - 1) & seen;; d = (d - 1) & seen) {
    if (accepts(d) != top) other.push_back(d);
    if (d == 0) break;
  }
  for (MarkSet d : other) {
    if (std::none_of(other.begin(), other.end(), [&](MarkSet e) { return e != d && (d & e) == d; }))
      children.push_back(d);
  }
  Bits rest = in, opponent = none;
  for (bool changed = true; changed;) {
    changed = false;
    for (MarkSet d : children) {
      Bits outside(in.size(), 0);
      for (std::size_t v = 0; v < in.size(); ++v) outside[v] = rest[v] && (marks[v] & ~d) != 0;
      const Bits sub = minus(rest, explicit_zielonka_attractor(g, rest, outside, sigma));
      const Bits w0 = explicit_muller(g, marks, accepts, sub);
      const Bits w_opponent = sigma == 0 ? minus(sub, w0) : w0;
      if (count(w_opponent) == 0) continue;
      const Bits b = explicit_zielonka_attractor(g, rest, w_opponent, 1 - sigma);
      for (std::size_t v = 0; v < in.size(); ++v) opponent[v] = opponent[v] || b[v];
      rest = minus(rest, b);
      changed = true;
      break;
    }
  }
  return sigma == 0 ? rest : opponent;
}

// The product arena as such a game (as explicit_parity builds it): leaving the states loses.
Bits explicit_emerson_lei(const ExplicitProduct& p, const AcceptanceCondition& condition) {
  const Arena& arena = p.arena;
  const std::size_t n = arena.n(), lost = n;
  const MarkSet lost_mark = MarkSet{1} << 63;
  ExplicitParityGame g;
  std::vector<MarkSet> marks(n + 1, 0);
  g.succ.assign(n + 1, {});
  g.owner.assign(n + 1, 0);
  g.succ[lost] = {lost};
  marks[lost] = lost_mark;
  for (std::size_t s = 0; s < n; ++s) {
    for (std::size_t k = 0; k < p.marked.size(); ++k) marks[s] |= p.marked[k][s] ? MarkSet{1} << k : 0;
    for (const auto& targets : arena.succ[s]) {
      if (targets.empty()) continue;
      const std::size_t pair = g.succ.size();
      g.succ.emplace_back();
      g.owner.push_back(1);
      marks.push_back(0);
      for (std::size_t t : targets) g.succ[pair].push_back(t == arena.invalid() ? lost : t);
      g.succ[s].push_back(pair);
    }
    if (g.succ[s].empty()) g.succ[s].push_back(lost);
  }
  g.priority.assign(g.succ.size(), 0);
  const auto accepts = [&](MarkSet m) { return (m & lost_mark) == 0 && condition.holds(m); };
  const Bits won = explicit_muller(g, marks, accepts, Bits(g.succ.size(), 1));
  return Bits(won.begin(), won.begin() + static_cast<std::ptrdiff_t>(n));
}

// Max-even parity over marks 0..colors-1, one mark a transition: Inf(k) | ... for even k, Fin(k) & ... for odd.
AcceptanceCondition max_even_parity(unsigned colors) {
  AcceptanceCondition c = AcceptanceCondition::f();
  for (unsigned k = 0; k < colors; ++k) {
    c = k % 2 == 0 ? AcceptanceCondition::disjunction({AcceptanceCondition::Inf(k), c})
                   : AcceptanceCondition::conjunction({AcceptanceCondition::Fin(k), c});
  }
  return c;
}

// A random positive condition over marks 0..marks-1, `depth` levels of ∧/∨ at most.
AcceptanceCondition random_condition(std::mt19937_64& rng, unsigned marks, int depth) {
  const unsigned m = static_cast<unsigned>(rng() % marks);
  switch (depth <= 0 ? rng() % 2 : rng() % 4) {
    case 0: return AcceptanceCondition::Inf(m);
    case 1: return AcceptanceCondition::Fin(m);
    case 2: {
      AcceptanceCondition left = random_condition(rng, marks, depth - 1);  // one draw a statement
      return AcceptanceCondition::conjunction({std::move(left), random_condition(rng, marks, depth - 1)});
    }
    default: {
      AcceptanceCondition left = random_condition(rng, marks, depth - 1);
      return AcceptanceCondition::disjunction({std::move(left), random_condition(rng, marks, depth - 1)});
    }
  }
}

// Every transition of an automaton over two propositions: a random target and random marks
// among the first `marks` (one draw a statement: the order of evaluation is the compiler's).
void random_transitions(OmegaAutomaton& a, std::mt19937_64& rng, unsigned marks) {
  for (std::size_t q = 0; q < a.states(); ++q) {
    for (Letter l = 0; l < 4; ++l) {
      const std::size_t target = rng() % a.states();
      const MarkSet m = rng() % (MarkSet{1} << marks);
      a.set_transition(q, l, target, m);
    }
  }
}

TEST(AutomatonSpecification, ParityPrioritiesSayTheCondition) {
  std::mt19937_64 rng(17);
  std::size_t parity = 0, refused = 0;
  for (int round = 0; round < 2000; ++round) {
    const AcceptanceCondition c = random_condition(rng, 3, 3);
    std::vector<MarkSet> combos;
    for (MarkSet m = 0; m < 8; ++m) {
      if (rng() % 2 == 0) combos.push_back(m);
    }
    const auto p = parity_priorities(c, combos);
    if (!p) {
      ++refused;
      continue;
    }
    ++parity;
    for (std::uint32_t subset = 1; subset < (1U << combos.size()); ++subset) {
      MarkSet seen = 0;
      unsigned greatest = 0;
      for (std::size_t i = 0; i < combos.size(); ++i) {
        if ((subset >> i & 1U) == 0) continue;
        seen |= combos[i];
        greatest = std::max(greatest, (*p)[i]);
      }
      ASSERT_EQ(c.holds(seen), greatest % 2 == 0) << c.to_hoa() << ", subset " << subset;
    }
  }
  EXPECT_GT(parity, 500U);
  EXPECT_GT(refused, 100U);
  // Inf & Fin is a parity condition; generalized Büchi over both marks is not.
  const std::vector<MarkSet> all{0, 1, 2, 3};
  EXPECT_TRUE(parity_priorities(
      AcceptanceCondition::conjunction({AcceptanceCondition::Inf(0), AcceptanceCondition::Fin(1)}), all));
  EXPECT_FALSE(parity_priorities(
      AcceptanceCondition::conjunction({AcceptanceCondition::Inf(0), AcceptanceCondition::Inf(1)}), all));
}

// The Zielonka tree's product (zielonka_tree.hpp) of random automata with random conditions over
// up to four marks accepts the same lasso words, and its condition is played directly.
TEST(AutomatonSpecification, TheParityAutomatonOfAConditionAcceptsTheSameWords) {
  std::mt19937_64 rng(23);
  std::size_t words = 0, accepted = 0, degeneralized = 0;
  for (int round = 0; round < 300; ++round) {
    OmegaAutomaton a({"p", "q"}, 1 + rng() % 4);
    // Generalized Rabin and Streett shapes besides random ones.
    const AcceptanceCondition c = round % 3 == 0
        ? AcceptanceCondition::disjunction(
              {AcceptanceCondition::conjunction(
                   {AcceptanceCondition::Fin(0), AcceptanceCondition::Inf(1), AcceptanceCondition::Inf(2)}),
               AcceptanceCondition::conjunction({AcceptanceCondition::Fin(3), AcceptanceCondition::Inf(1)})})
        : round % 3 == 1
        ? AcceptanceCondition::conjunction(
              {AcceptanceCondition::disjunction({AcceptanceCondition::Fin(0), AcceptanceCondition::Inf(1)}),
               AcceptanceCondition::disjunction({AcceptanceCondition::Fin(2), AcceptanceCondition::Inf(3)})})
        : random_condition(rng, 4, 3);
    a.set_acceptance(c, 4);
    random_transitions(a, rng, 4);
    const OmegaAutomaton p = parity_automaton(a);
    ASSERT_TRUE(plays_directly(p)) << p.to_hoa();
    degeneralized += !plays_directly(a);
    for (int w = 0; w < 40; ++w) {
      std::vector<Letter> prefix(rng() % 4), cycle(1 + rng() % 6);
      for (Letter& l : prefix) l = static_cast<Letter>(rng() % 4);
      for (Letter& l : cycle) l = static_cast<Letter>(rng() % 4);
      const bool expected = a.accepts(prefix, cycle);
      ASSERT_EQ(p.accepts(prefix, cycle), expected) << c.to_hoa() << "\n" << a.to_hoa() << "\n" << p.to_hoa();
      ++words;
      accepted += expected;
    }
  }
  EXPECT_GT(degeneralized, 100U);
  EXPECT_GT(accepted, words / 10);
  EXPECT_LT(accepted, words - words / 10);
  EXPECT_THROW(parity_automaton([] {
                 OmegaAutomaton big({"p"}, 1);
                 big.set_acceptance(AcceptanceCondition::Inf(12), 13);
                 return big;
               }()),
               Error);
}

// Random parity automata (3 to 7 priorities; and GF a & FG b through the translator) on random games: the
// symbolic Zielonka's winning set equals the explicit Zielonka's on the explicit product,
// and its controller passes verify.
TEST(AutomatonSpecification, ParityGamesAgreeWithExplicitZielonka) {
  std::size_t cases = 0, nontrivial = 0, verified = 0;
  for (const std::uint64_t seed : {811, 812, 813, 814}) {
    for_each_instance(seed, [&](const Instance& inst, std::mt19937_64& rng) {
      const NcsModel& m = inst.model;
      const ExplicitGame g = explicit_game(m);
      const PlantSet a = random_plant_set(rng, inst.plant, g, 45), b = random_plant_set(rng, inst.plant, g, 45);
      for (int variant = 0; variant < 6; ++variant) {
        std::optional<OmegaAutomaton> automaton;
        if (variant == 0) {
          automaton.emplace(translate_ltl(parse_ltl("G F a & F G b")));
          ASSERT_EQ(automaton->acceptance().to_hoa(), "Inf(0) & Fin(1)");
        } else {
          const unsigned colors = 2 + static_cast<unsigned>(variant);
          automaton.emplace(std::vector<std::string>{"a", "b"}, 1 + rng() % 3);
          automaton->set_acceptance(max_even_parity(colors), colors);
          for (std::size_t q = 0; q < automaton->states(); ++q)
            for (Letter l = 0; l < 4; ++l) {
              // One draw a statement: the order of evaluation of arguments is the compiler's.
              const std::size_t target = rng() % automaton->states();
              const unsigned colour = static_cast<unsigned>(rng() % colors);
              automaton->set_transition(q, l, target, MarkSet{1} << colour);
            }
        }
        const PlayedAutomaton played = play(m, g, *automaton, a, b);
        const ExplicitProduct& ep = played.product;
        std::vector<unsigned> priority(ep.arena.n(), 0);
        for (std::size_t node = 0; node < ep.arena.n(); ++node) {
          if (variant == 0) {  // GF a & FG b: b's violations 3, a's visits 2, the rest 1
            priority[node] = ep.marked[1][node] ? 3 : ep.marked[0][node] ? 2 : 1;
          } else {
            for (unsigned k = 0; k < automaton->mark_count(); ++k)
              if (ep.marked[k][node]) priority[node] = k;
          }
        }
        // A co-safe condition (docs/specs.md: played as reach) is met on reaching an accepting
        // sink (every letter loops with the same marks, which the condition accepts).
        Bits done(ep.arena.n(), 0);
        for (std::size_t q = 0; q < automaton->states() && played.goal == Acceptance::Goal::reach; ++q) {
          bool sink = true;
          for (Letter l = 0; l < 4; ++l)
            sink = sink && automaton->next(q, l) == q && automaton->marks(q, l) == automaton->marks(q, 0);
          if (sink && automaton->acceptance().holds(automaton->marks(q, 0)))
            for (std::size_t s = 0; s < g.n(); ++s) done[s * automaton->states() + q] = 1;
        }
        const Bits expected = explicit_parity(ep.arena, priority, done);
        ASSERT_EQ(played.win, expected) << inst.label << ", variant " << variant << " (" << played.reading
                                        << "): engine " << count(played.win) << ", explicit " << count(expected) << "\n"
                                        << automaton->to_hoa();
        ++cases;
        nontrivial += count(played.win) > 0 && count(played.win) < ep.arena.n();
        if (played.report) {
          EXPECT_TRUE(played.report->passed) << inst.label << ", variant " << variant << ": " << played.report->failure;
          verified += played.report->passed;
        }
      }
    });
  }
  EXPECT_EQ(cases, 4 * 36 * 6U);
  EXPECT_GE(nontrivial, cases / 4) << "the random instances are too often trivial";
  EXPECT_GE(verified, nontrivial);
}

// Generalized Rabin and Streett automata on random games, played through their parity automata:
// the initial automaton state's winning states equal an explicit McNaughton-Zielonka solver's
// on the product with the original automaton, and the controllers verify.
TEST(AutomatonSpecification, GeneralizedConditionsAgreeWithAnExplicitMullerSolver) {
  using C = AcceptanceCondition;
  const std::vector<C> conditions = {
      C::conjunction({C::Fin(0), C::Inf(1), C::Inf(2)}),  // generalized Rabin, one pair
      C::disjunction({C::conjunction({C::Fin(0), C::Inf(1), C::Inf(2)}), C::conjunction({C::Fin(2), C::Inf(0)})}),
      C::conjunction({C::disjunction({C::Fin(0), C::Inf(1)}), C::disjunction({C::Fin(1), C::Inf(2)})}),  // Streett
      C::conjunction({C::Inf(0), C::Inf(1), C::disjunction({C::Fin(2), C::Inf(0)})})};
  std::size_t cases = 0, nontrivial = 0, verified = 0, degeneralized = 0;
  for (const std::uint64_t seed : {821, 822}) {
    for_each_instance(seed, [&](const Instance& inst, std::mt19937_64& rng) {
      const NcsModel& m = inst.model;
      const ExplicitGame g = explicit_game(m);
      const PlantSet a = random_plant_set(rng, inst.plant, g, 50), b = random_plant_set(rng, inst.plant, g, 50);
      for (const C& condition : conditions) {
        OmegaAutomaton automaton({"a", "b"}, 1 + rng() % 2);
        automaton.set_acceptance(condition, 3);
        random_transitions(automaton, rng, 3);
        const OmegaAutomaton parity = parity_automaton(automaton);
        degeneralized += !plays_directly(automaton);
        const PlayedAutomaton played = play(m, g, parity, a, b);
        std::vector<Bits> labels{a.ncs, b.ncs};
        const Bits all = explicit_emerson_lei(explicit_product(g, automaton, labels), condition);
        Bits expected(g.n(), 0), win(g.n(), 0);
        for (std::size_t s = 0; s < g.n(); ++s) {
          expected[s] = all[s * automaton.states() + automaton.initial()];
          win[s] = played.win[s * parity.states() + parity.initial()];
        }
        ASSERT_EQ(win, expected) << inst.label << ", " << condition.to_hoa() << ": engine " << count(win)
                                 << ", explicit " << count(expected) << "\n"
                                 << automaton.to_hoa();
        ++cases;
        nontrivial += count(win) > 0 && count(win) < g.n();
        if (played.report) {
          EXPECT_TRUE(played.report->passed) << inst.label << ": " << played.report->failure;
          verified += played.report->passed;
        }
      }
    });
  }
  EXPECT_EQ(cases, 2 * 36 * conditions.size());
  EXPECT_GE(degeneralized, cases / 3);
  EXPECT_GE(nontrivial, cases / 5) << "the random instances are too often trivial";
  EXPECT_GE(verified, nontrivial);
}

TEST(AutomatonSpecification, ProductGamesAgreeWithTheExplicitProduct) {
  const std::vector<std::string> formulas = {"F a",           "G a",          "G F a",        "F G a",
                                             "G F a & G F b", "F (a & F b)",  "G !b & G F a", "G (a -> F b) & G F a",
                                             "F a & G !b",    "F G a & G !b", "a U b",        "(a W b) & X X !a",
                                             "F G (a | b)",   "G (a | X b)"};
  std::size_t cases = 0, nontrivial = 0, verified = 0;
  for (const std::uint64_t seed : {801, 802}) {
    for_each_instance(seed, [&](const Instance& inst, std::mt19937_64& rng) {
      const NcsModel& m = inst.model;
      const ExplicitGame g = explicit_game(m);
      const PlantSet a = random_plant_set(rng, inst.plant, g, 40), b = random_plant_set(rng, inst.plant, g, 40);
      for (const std::string& text : formulas) {
        const OmegaAutomaton automaton = translate_ltl(parse_ltl(text));
        const PlayedAutomaton played = play(m, g, automaton, a, b);
        const Bits expected = explicit_acceptance(played.product, automaton);
        ASSERT_EQ(played.win, expected) << inst.label << ", " << text << " (" << played.reading << "): engine "
                                        << count(played.win) << " nodes, explicit " << count(expected);
        ++cases;
        nontrivial += count(played.win) > 0 && count(played.win) < g.n() * automaton.states();
        if (played.report) {
          EXPECT_TRUE(played.report->passed) << inst.label << ", " << text << ": " << played.report->failure;
          verified += played.report->passed;
        }
      }
    });
  }
  EXPECT_EQ(cases, 2 * 36 * formulas.size());
  EXPECT_GE(nontrivial, cases / 4) << "the random instances are too often trivial";
  EXPECT_GE(verified, nontrivial);
}

}  // namespace
}  // namespace sense
