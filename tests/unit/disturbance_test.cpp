// Additive disturbances (PlantSettings::disturbance, docs/problem-file.md): the
// growth bounds that carry one over-approximate every disturbed trajectory
// (sampled: points of a cell, disturbances inside the bound and at its
// corners), the plants that cannot carry one refuse it, and the problem file's
// [disturbance] table is checked.
#include <sense/error.hpp>
#include <sense/plugin/plant.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>

#include "test_util.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace sense {
namespace {

using test::message_of;

std::string problem_text(const std::string& plant, const std::string& states, const std::string& inputs,
                         const std::string& extra) {
  return fmt::format("tau = 0.3\n{}\n[plant]\n{}\n{}\n{}\n", extra, plant, states, inputs);
}

const char* di_grids = "[states]\nlb = [0.6, 0.3]\nub = [3.4, 3.3]\neta = [0.2, 0.3]";
const char* di_inputs = "[inputs]\nlb = [0]\nub = [1]\neta = [0.3]";

// For every input, cells at random and points of each (its centre's box), disturbances
// uniform in the bound and at its corners: the disturbed successor lies in the box
// post(centre) ± r', r' the growth bound of the cell's radius.
void expect_growth_bound_covers(const Problem& p, int samples) {
  const PluginRegistry registry;
  const auto plant = make_plant(p, registry);
  ASSERT_FALSE(plant->deterministic());
  auto e = plant->evaluator();
  const std::size_t d = p.states.dimension(), m = p.inputs.dimension();
  std::mt19937_64 rng(3);
  std::vector<double> r(d), r_next(d), c(d), x(d), w(d), centre_next(d), next(d);
  for (std::size_t i = 0; i < d; ++i) r[i] = p.states.axis(i).eta / 2;
  std::vector<std::uint64_t> idx(d), uidx(m);
  for (std::uint64_t a = 0; a < p.inputs.points(); ++a) {
    p.inputs.unflat(a, uidx);
    const std::vector<double> u = p.inputs.values_of(uidx);
    e->radius_post(r.data(), u.data(), r_next.data());
    for (int s = 0; s < samples; ++s) {
      p.states.unflat(rng() % p.states.points(), idx);
      c = p.states.values_of(idx);
      e->post(c.data(), u.data(), centre_next.data());
      for (std::size_t i = 0; i < d; ++i) {
        x[i] = c[i] + std::uniform_real_distribution<double>(-r[i], r[i])(rng);
        const double b = p.sampling.disturbance[i];
        w[i] = s % 2 ? (rng() & 1 ? b : -b) : std::uniform_real_distribution<double>(-b, b)(rng);
      }
      e->post_disturbed(x.data(), u.data(), w.data(), next.data());
      for (std::size_t i = 0; i < d; ++i) {
        ASSERT_LE(std::abs(next[i] - centre_next[i]), r_next[i] + 1e-9)
            << "axis " << i << ", input " << a << ", sample " << s;
      }
    }
  }
}

TEST(Disturbance, TheDoubleIntegratorsSoundBoundCoversEveryDisturbedTrajectory) {
  expect_growth_bound_covers(
      parse_problem(problem_text("plugin = \"di\"", di_grids, di_inputs, "[disturbance]\nw = [0.02, 0.05]"), "di.toml"),
      2000);
  // Without the disturbance term the same samples leave the undisturbed bound's box.
  const Problem p =
      parse_problem(problem_text("plugin = \"di\"", di_grids, di_inputs, "[disturbance]\nw = [0.02, 0.05]"), "di.toml");
  Problem undisturbed = p;
  undisturbed.sampling.disturbance.clear();
  const PluginRegistry registry;
  const auto bound_plant = make_plant(undisturbed, registry), truth_plant = make_plant(p, registry);
  auto bound = bound_plant->evaluator();  // an evaluator needs its plant alive
  auto truth = truth_plant->evaluator();
  const std::vector<double> r{0.1, 0.15}, u{0.3}, c{1.0, 1.2}, x{1.1, 1.35}, w{0.02, 0.05};
  std::vector<double> r_next(2), centre(2), next(2);
  bound->radius_post(r.data(), u.data(), r_next.data());
  truth->post(c.data(), u.data(), centre.data());
  truth->post_disturbed(x.data(), u.data(), w.data(), next.data());
  EXPECT_GT(std::abs(next[1] - centre[1]), r_next[1]);
}

TEST(Disturbance, TheDcDcAndVehicleBoundsCoverEveryDisturbedTrajectory) {
  expect_growth_bound_covers(
      parse_problem(
          problem_text("plugin = \"dcdc\"", "[states]\nlb = [0.65, 4.95]\nub = [1.65, 5.95]\neta = [0.02, 0.02]",
                       "[inputs]\nlb = [1]\nub = [2]\neta = [1]", "[disturbance]\nw = [0.001, 0.002]"),
          "dcdc.toml"),
      2000);
  expect_growth_bound_covers(
      parse_problem(
          problem_text("plugin = \"vehicle\"", "[states]\nlb = [0, 0, -1.6]\nub = [10, 10, 1.6]\neta = [0.2, 0.2, 0.2]",
                       "[inputs]\nlb = [-1, -1]\nub = [1, 1]\neta = [0.3, 0.3]",
                       "[disturbance]\nw = [0.05, 0.05, 0.02]"),
          "vehicle.toml"),
      300);
}

TEST(Disturbance, AMatrixGrowthBoundOfExpressionsCarriesIt) {
  const Problem p = parse_problem(problem_text("dynamics = [\"x1\", \"u0\"]\ngrowth = \"matrix\"\nmatrix = [[\"0\", "
                                               "\"1\"], [\"0\", \"0\"]]",
                                               di_grids, di_inputs, "[disturbance]\nw = [0.02, 0.05]"),
                                  "expr.toml");
  expect_growth_bound_covers(p, 2000);
}

TEST(Disturbance, PlantsWithoutABoundForItRefuseIt) {
  const PluginRegistry registry;
  const std::string jet = message_of([&] {
    make_plant(
        parse_problem(problem_text("plugin = \"jet\"", "[states]\nlb = [0, 0]\nub = [1, 1]\neta = [0.1, 0.1]",
                                   "[inputs]\nlb = [0.5]\nub = [1]\neta = [0.1]", "[disturbance]\nw = [0.01, 0]"),
                      "jet.toml"),
        registry);
  });
  EXPECT_NE(jet.find("jet.toml: plant 'jet': this plant cannot take a disturbance"), std::string::npos) << jet;
  const std::string none = message_of([&] {
    make_plant(parse_problem(problem_text("plugin = \"di\"\noptions = { growth = \"none\" }", di_grids, di_inputs,
                                          "[disturbance]\nw = [0.01, 0]"),
                             "di.toml"),
               registry);
  });
  EXPECT_NE(none.find("growth = \"none\" has no growth bound to carry the disturbance"), std::string::npos) << none;
  const std::string radius = message_of([&] {
    make_plant(parse_problem(problem_text("dynamics = [\"x1\", \"u0\"]\ngrowth = \"none\"", di_grids, di_inputs,
                                          "[disturbance]\nw = [0.01, 0]"),
                             "expr.toml"),
               registry);
  });
  EXPECT_NE(radius.find("[disturbance] needs plant.growth = \"matrix\""), std::string::npos) << radius;
  // A zero bound is no disturbance: every plant takes it.
  EXPECT_NO_THROW(make_plant(parse_problem(problem_text("plugin = \"di\"\noptions = { growth = \"none\" }", di_grids,
                                                        di_inputs, "[disturbance]\nw = [0, 0]"),
                                           "di.toml"),
                             registry));
}

TEST(Disturbance, TheProblemTableIsChecked) {
  auto error = [](const std::string& table) {
    return message_of([&] { parse_problem(problem_text("plugin = \"di\"", di_grids, di_inputs, table), "p.toml"); });
  };
  EXPECT_NE(error("[disturbance]\nw = [0.1]").find("p.toml: disturbance.w: has 1 values, the state grid has 2"),
            std::string::npos);
  EXPECT_NE(error("[disturbance]\nw = [0.1, -1]").find("disturbance.w[1]: expected a bound >= 0"), std::string::npos);
  EXPECT_NE(error("[disturbance]\nv = [0.1, 1]").find("disturbance.v: unknown key (w)"), std::string::npos);
  EXPECT_NE(error("disturbance = 3").find("disturbance: expected a table"), std::string::npos);
  const Problem p =
      parse_problem(problem_text("plugin = \"di\"", di_grids, di_inputs, "[disturbance]\nw = [0.1, 0.2]"), "p.toml");
  EXPECT_EQ(p.sampling.disturbance, (std::vector<double>{0.1, 0.2}));
}

}  // namespace
}  // namespace sense
