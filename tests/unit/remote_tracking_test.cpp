// One-state tracking of the remote controller (RemoteController::tracking,
// docs/codegen.md "The remote controller in HDL"), against explicit
// enumeration on many small random plants: where the belief is one state,
// "can be 1" and "can be 0" of every fresh bit are exactly whether some
// successor that G allows has that bit 1 (resp. 0), and the netlist's G and C
// are the model's; the models whose belief can branch are named as such.
#include <sense/game.hpp>
#include <sense/ncs_model.hpp>
#include <sense/remote_controller.hpp>
#include <sense/synthesis.hpp>

#include "ncs_util.hpp"
#include "random_plants.hpp"
#include "test_util.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace sense {
namespace {

using test::constant;
using test::Density;
using test::expand;

RemoteController one_state_remote(const NcsModel& m) {
  const Game game(m);
  const SynthesisResult r = solve_safety(game, game.valid());
  const Controller c = test::make_controller(m, r, {Acceptance::Goal::stay, {}, {}, std::nullopt});
  return make_remote_controller(c, m, DeterminizationPolicy::first, 1, RemoteTracking::one_state);
}

// Every (state, action) input and every value of the measured slots' next bits: a measured
// slot's bit can be v if some fresh assignment G allows has it; a hidden slot's bit if some
// assignment with those measured values has it.
void expect_exact_deduction(const RemoteController& r) {
  const std::size_t sa = r.state_bits + r.action_bits;
  ASSERT_LE(sa + r.fresh_bits, 22u) << "too large to enumerate";
  ASSERT_EQ(r.can_be_one.size(), r.fresh_bits);
  std::vector<bool> measured(r.fresh_bits, false);
  for (const RemoteController::Fresh& f : r.fresh) {
    std::size_t bits = 0;
    for (const CodegenAxis& a : r.slots[f.slot].axes) bits += static_cast<std::size_t>(a.bits);
    for (std::size_t j = 0; j < bits; ++j) measured[f.first_bit + j] = f.measured;
  }
  std::vector<bool> in(r.input_bits(), false);
  std::size_t checked = 0;
  const std::uint64_t assignments = std::uint64_t{1} << r.fresh_bits;
  for (std::uint64_t x = 0; x < (std::uint64_t{1} << sa); ++x) {
    for (std::size_t b = 0; b < sa; ++b) in[b] = ((x >> b) & 1) != 0;
    // allowed[f]: G holds with fresh assignment f.
    std::vector<bool> allowed(assignments, false);
    for (std::uint64_t f = 0; f < assignments; ++f) {
      for (std::size_t b = 0; b < r.fresh_bits; ++b) in[sa + b] = ((f >> b) & 1) != 0;
      allowed[f] = r.netlist.evaluate(r.step, in);
      ASSERT_EQ(r.tracking.evaluate(r.tracking_step, in), allowed[f]);
      ASSERT_EQ(r.tracking.evaluate(r.tracking_valid, in), r.netlist.evaluate(r.valid, in));
    }
    std::uint64_t measured_mask = 0;
    for (std::size_t b = 0; b < r.fresh_bits; ++b) measured_mask |= static_cast<std::uint64_t>(measured[b]) << b;
    // The inputs' fresh bits: every pattern of the measured ones (the hidden ones stay 0).
    for (std::uint64_t o = measured_mask;; o = (o - 1) & measured_mask) {
      for (std::size_t b = 0; b < r.fresh_bits; ++b) in[sa + b] = ((o >> b) & 1) != 0;
      for (std::size_t b = 0; b < r.fresh_bits; ++b) {
        bool one = false, zero = false;
        for (std::uint64_t f = 0; f < assignments; ++f) {
          // A hidden bit's deduction fixes the measured bits to o's.
          if (!allowed[f] || (!measured[b] && (f & measured_mask) != o)) continue;
          ((f >> b) & 1 ? one : zero) = true;
        }
        ASSERT_EQ(r.tracking.evaluate(r.can_be_one[b], in), one) << "input " << x << "/" << o << ", fresh bit " << b;
        ASSERT_EQ(r.tracking.evaluate(r.can_be_zero[b], in), zero) << "input " << x << "/" << o << ", fresh bit " << b;
      }
      ++checked;
      if (o == 0) break;
    }
  }
  EXPECT_GT(checked, 0u);
}

TEST(RemoteTracking, DeducesEveryFreshBitExactlyWhereTheBeliefIsOneState) {
  std::mt19937_64 rng(31);
  int one_state = 0;
  for (int seed = 0; seed < 24; ++seed) {
    const Density density = seed % 3 == 0 ? Density::sparse : seed % 3 == 1 ? Density::dense : Density::deterministic;
    const test::RandomPlant p = test::random_plant(rng, {5}, {3}, density);
    const std::vector<std::uint64_t> u0{1};
    const int n = 1 + seed % 3, mm = 1 + (seed / 3) % 2;
    SCOPED_TRACE(fmt::format("seed {}, delays ({}, {})", seed, n, mm));
    const RemoteController info = one_state_remote(expand(p.model, "information", constant(n, mm), u0));
    ASSERT_FALSE(info.not_one_state.has_value()) << *info.not_one_state;
    expect_exact_deduction(info);
    ++one_state;
    // Actuator delays 1..2 with the applied age tracked: the hidden slot h follows the measured y'.
    const RemoteController window = one_state_remote(
        expand(p.model, "information", {n, n, 1, 2}, u0, {{"applied", OptionValue{std::string("tracked")}}}));
    ASSERT_FALSE(window.not_one_state.has_value()) << *window.not_one_state;
    ASSERT_EQ(window.fresh.size(), n > 1 ? 3u : 2u);
    if (window.state_bits + window.action_bits + window.fresh_bits <= 19) expect_exact_deduction(window);
    const RemoteController pro = one_state_remote(expand(p.model, "prolonged", constant(n, 1), u0));
    if (density == Density::deterministic) {
      ASSERT_FALSE(pro.not_one_state.has_value()) << *pro.not_one_state;
      expect_exact_deduction(pro);
      ++one_state;
    }
  }
  EXPECT_GE(one_state, 30);
}

TEST(RemoteTracking, NamesWhyTheBeliefCanHoldSeveralStates) {
  std::mt19937_64 rng(8);
  const test::RandomPlant branching = test::random_plant(rng, {6}, {3}, Density::dense);
  const test::RandomPlant deterministic = test::random_plant(rng, {6}, {3}, Density::deterministic);
  const std::vector<std::uint64_t> u0{1};
  const RemoteController pro = one_state_remote(expand(branching.model, "prolonged", constant(2, 1), u0));
  ASSERT_TRUE(pro.not_one_state.has_value());
  EXPECT_NE(pro.not_one_state->find("a step branches along slot x1"), std::string::npos) << *pro.not_one_state;
  EXPECT_TRUE(pro.tracking.outputs().empty());
  const RemoteController tv = one_state_remote(expand(deterministic.model, "time_varying", {1, 2, 1, 2}, u0));
  ASSERT_TRUE(tv.not_one_state.has_value());
  EXPECT_NE(tv.not_one_state->find("rule 'time_varying'"), std::string::npos) << *tv.not_one_state;
  const RemoteController free_start = one_state_remote(expand(deterministic.model, "information", constant(2, 1)));
  ASSERT_TRUE(free_start.not_one_state.has_value());
  EXPECT_NE(free_start.not_one_state->find("starts at any value"), std::string::npos) << *free_start.not_one_state;
  // Belief-set tracking builds none of it.
  const NcsModel m = expand(deterministic.model, "information", constant(2, 1), u0);
  const Game game(m);
  const Controller c =
      test::make_controller(m, solve_safety(game, game.valid()), {Acceptance::Goal::stay, {}, {}, std::nullopt});
  const RemoteController set = make_remote_controller(c, m, DeterminizationPolicy::first, 1);
  EXPECT_FALSE(set.not_one_state.has_value());
  EXPECT_TRUE(set.tracking.outputs().empty());
}

}  // namespace
}  // namespace sense
