// The plant abstraction against SCOTS's worked checks and against a
// brute-force computation written independently here, on random plants.
#include <sense/abstraction.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/explicit_system.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

namespace sense {
namespace {

PlantAbstraction abstract_file(const std::string& name, unsigned threads = 2) {
  const Problem p = load_problem(std::string(SENSE_EXAMPLES_DIR) + "/" + name);
  const PluginRegistry registry;
  const auto plant = make_plant(p, registry);
  AbstractionOptions o;
  o.threads = threads;
  return abstract_plant(*plant, p.states, p.inputs, removed_cells(p), o, Context::get());
}

TEST(Abstraction, WorkedChecksOfScots) {
  const PlantAbstraction di = abstract_file("di.toml");
  EXPECT_EQ(di.stats.transitions, 516);
  EXPECT_EQ(di.transitions.count(), 516);
  EXPECT_EQ(di.stats.states, 165u);
  EXPECT_TRUE(di.stats.deterministic);
  const PlantAbstraction robot = abstract_file("robot16.toml");
  EXPECT_EQ(robot.stats.transitions, 1928);
  EXPECT_EQ(robot.transitions.count(), 1928);
  EXPECT_EQ(robot.stats.states, 240u);
  EXPECT_EQ(robot.state_set.count(), 240);
  // Removed cells have no outgoing transitions and are no successors.
  const Set removed = robot.state_set.complement();
  EXPECT_EQ(removed.count(), 16);
  EXPECT_TRUE((robot.transitions.domain().exists({robot.layout->ref("u")}) & removed).is_empty());
  EXPECT_TRUE((robot.transitions.image(robot.state_set) & removed).is_empty());
}

TEST(Abstraction, ObstacleCountsOfTheCaseStudies) {
  EXPECT_EQ(abstract_file("robot64.toml").stats.states, 3440u);
  const Problem vehi = load_problem(std::string(SENSE_EXAMPLES_DIR) + "/vehi.toml");
  const auto removed = removed_cells(vehi);
  EXPECT_EQ(std::count(removed.begin(), removed.end(), true), 25690);
  const Problem two = load_problem(std::string(SENSE_EXAMPLES_DIR) + "/tworobots.toml");
  const auto removed2 = removed_cells(two);
  EXPECT_EQ(std::count(removed2.begin(), removed2.end(), false), 43056);
}

TEST(Abstraction, ThreadCountDoesNotChangeTheResult) {
  const PlantAbstraction one = abstract_file("robot64.toml", 1);
  const PlantAbstraction two = abstract_file("robot64.toml", 2);
  EXPECT_EQ(ExplicitSystem::from_relation(one.transitions), ExplicitSystem::from_relation(two.transitions));
}

// Expression plants and the plugin plants give the same relation.
TEST(Abstraction, ExpressionPlantsEqualPluginPlants) {
  for (const auto& [file, dynamics] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"di.toml", {"x1", "u0"}}, {"robot16.toml", {"u0", "u1"}}}) {
    const Problem p = load_problem(std::string(SENSE_EXAMPLES_DIR) + "/" + file);
    ExpressionPlantSpec spec;
    spec.dynamics = dynamics;
    const auto expr = make_expression_plant(spec, p.states.dimension(), p.inputs.dimension(), p.sampling, file);
    expr->configure(p.sampling, Options());
    AbstractionOptions o;
    const PlantAbstraction a = abstract_plant(*expr, p.states, p.inputs, removed_cells(p), o, Context::get());
    const PlantAbstraction b = abstract_file(file);
    EXPECT_EQ(ExplicitSystem::from_relation(a.transitions), ExplicitSystem::from_relation(b.transitions)) << file;
  }
}

// ---- brute force, independent of the engine's abstraction code ----

struct RandomPlant {
  std::vector<std::vector<double>> a;  // dx_i = sum_k a[i][k] x_k + b[i] u_{i % m} + c[i] + s[i] sin(x_i)
  std::vector<double> b, c, s;
  std::vector<double> growth;  // r_i' = g_i * r_i (0: deterministic)
  std::vector<std::string> expressions, radius;
};

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

RandomPlant random_plant(std::mt19937_64& rng, std::size_t d, std::size_t m, bool deterministic) {
  std::uniform_real_distribution<double> coef(-0.6, 0.6);
  RandomPlant p;
  p.a.assign(d, std::vector<double>(d));
  for (std::size_t i = 0; i < d; ++i) {
    std::string e;
    for (std::size_t k = 0; k < d; ++k) {
      p.a[i][k] = coef(rng);
      e += (k ? " + " : "") + std::string("(") + num(p.a[i][k]) + ")*x" + std::to_string(k);
    }
    p.b.push_back(coef(rng));
    p.c.push_back(coef(rng));
    p.s.push_back(rng() % 2 ? coef(rng) : 0.0);
    e += " + (" + num(p.b[i]) + ")*u" + std::to_string(i % m) + " + (" + num(p.c[i]) + ") + (" + num(p.s[i]) +
        ")*sin(x" + std::to_string(i) + ")";
    p.expressions.push_back(e);
    p.growth.push_back(deterministic ? 0.0 : 1.0 + std::fabs(coef(rng)));
    p.radius.push_back("(" + num(p.growth[i]) + ")*r" + std::to_string(i));
  }
  return p;
}

// My own RK4 and SCOTS rules, straight from CASES.md 0.
ExplicitSystem brute_force(const RandomPlant& p, const Grid& xg, const Grid& ug, const std::vector<bool>& removed,
                           double tau, int nint) {
  const std::size_t d = xg.dimension(), m = ug.dimension();
  auto f = [&](const std::vector<double>& x, const std::vector<double>& u) {
    std::vector<double> out(d);
    for (std::size_t i = 0; i < d; ++i) {
      double v = p.a[i][0] * x[0];
      for (std::size_t k = 1; k < d; ++k) v = v + p.a[i][k] * x[k];
      out[i] = ((v + p.b[i] * u[i % m]) + p.c[i]) + p.s[i] * std::sin(x[i]);
    }
    return out;
  };
  std::vector<Transition> t;
  std::vector<std::uint64_t> xi(d), ui(m), cell(d);
  for (std::uint64_t s = 0; s < xg.points(); ++s) {
    if (removed[s]) continue;
    xg.unflat(s, xi);
    for (std::uint64_t a = 0; a < ug.points(); ++a) {
      ug.unflat(a, ui);
      std::vector<double> x(d), u(m);
      for (std::size_t i = 0; i < d; ++i) x[i] = xg.axis(i).value(xi[i]);
      for (std::size_t j = 0; j < m; ++j) u[j] = ug.axis(j).value(ui[j]);
      const double h = tau / nint;
      for (int step = 0; step < nint; ++step) {
        const auto k0 = f(x, u);
        std::vector<double> y(d);
        for (std::size_t i = 0; i < d; ++i) y[i] = x[i] + h / 2 * k0[i];
        const auto k1 = f(y, u);
        for (std::size_t i = 0; i < d; ++i) y[i] = x[i] + h / 2 * k1[i];
        const auto k2 = f(y, u);
        for (std::size_t i = 0; i < d; ++i) y[i] = x[i] + h * k2[i];
        const auto k3 = f(y, u);
        for (std::size_t i = 0; i < d; ++i) x[i] = x[i] + (h / 6) * (k0[i] + 2 * k1[i] + 2 * k2[i] + k3[i]);
      }
      std::vector<long> lo(d), hi(d);
      bool ok = true;
      for (std::size_t i = 0; i < d && ok; ++i) {
        const Axis& ax = xg.axis(i);
        const double r = p.growth[i] * ax.radius();
        lo[i] = std::lround((((x[i] - r) - ax.z) - ax.first) / ax.eta);
        hi[i] = std::lround((((x[i] + r) + ax.z) - ax.first) / ax.eta);
        ok = lo[i] >= 0 && hi[i] < static_cast<long>(ax.points);
      }
      if (!ok) continue;
      std::vector<std::uint64_t> targets;
      for (std::size_t i = 0; i < d; ++i) cell[i] = static_cast<std::uint64_t>(lo[i]);
      while (true) {
        const std::uint64_t id = xg.flat(cell);
        if (removed[id]) {
          ok = false;
          break;
        }
        targets.push_back(id);
        std::size_t i = 0;
        while (i < d && cell[i] == static_cast<std::uint64_t>(hi[i])) {
          cell[i] = static_cast<std::uint64_t>(lo[i]);
          ++i;
        }
        if (i == d) break;
        ++cell[i];
      }
      if (!ok) continue;
      for (std::uint64_t target : targets) t.push_back({s, a, target});
    }
  }
  return ExplicitSystem::from_transitions(xg.points(), ug.points(), std::move(t));
}

TEST(Abstraction, AgreesWithBruteForceOnRandomPlants) {
  std::mt19937_64 rng(2026);
  int nonempty = 0;
  for (int round = 0; round < 36; ++round) {
    const std::size_t d = 1 + round % 3, m = 1 + (round / 3) % 2;
    const bool deterministic = round % 4 == 0;
    std::vector<double> lb, ub, eta, z, ulb, uub, ueta;
    std::uniform_real_distribution<double> unit(0, 1);
    for (std::size_t i = 0; i < d; ++i) {
      lb.push_back(-1 - unit(rng));
      ub.push_back(1 + unit(rng));
      eta.push_back(0.15 + 0.3 * unit(rng) + (d == 1 ? 0 : 0.15 * d));
      z.push_back(round % 5 == 0 ? 0.02 * unit(rng) : 0.0);
    }
    for (std::size_t j = 0; j < m; ++j) {
      ulb.push_back(-1);
      uub.push_back(1);
      ueta.push_back(0.4 + 0.4 * unit(rng));
    }
    const Grid xg = Grid::from_bounds(lb, ub, eta, z), ug = Grid::from_bounds(ulb, uub, ueta);
    const RandomPlant rp = random_plant(rng, d, m, deterministic);
    std::vector<bool> removed(xg.points(), false);
    for (std::uint64_t s = 0; s < xg.points(); ++s) removed[s] = rng() % 7 == 0;
    ExpressionPlantSpec spec;
    spec.dynamics = rp.expressions;
    if (!deterministic) {
      spec.growth = "radius";
      spec.radius = rp.radius;
    }
    const PlantSettings sampling{0.3, 1 + static_cast<int>(round % 4), {}};
    const auto plant = make_expression_plant(spec, d, m, sampling, "random");
    plant->configure(sampling, Options());
    AbstractionOptions o;
    o.threads = 1 + round % 2;
    const ExplicitSystem expected = brute_force(rp, xg, ug, removed, sampling.tau, sampling.nint);
    for (BulkConstruction how : {BulkConstruction::transitions, BulkConstruction::bounds}) {
      o.construction = how;
      const PlantAbstraction a = abstract_plant(*plant, xg, ug, removed, o, Context::get());
      ASSERT_EQ(ExplicitSystem::from_relation(a.transitions), expected)
          << "round " << round << (how == BulkConstruction::bounds ? " (bounds)" : " (transitions)");
      EXPECT_EQ(a.stats.transitions, expected.transitions());
    }
    nonempty += expected.transitions() > 0;
  }
  EXPECT_GT(nonempty, 20);  // the random plants are not all trivial
}

TEST(Abstraction, NonFiniteDynamicsNameTheStateAndInput) {
  const Grid xg = Grid::from_bounds(std::vector<double>{0}, std::vector<double>{3}, std::vector<double>{1});
  const Grid ug = Grid::from_bounds(std::vector<double>{0}, std::vector<double>{1}, std::vector<double>{1});
  ExpressionPlantSpec spec;
  spec.dynamics = {"sqrt(x0 - 1.5)"};
  spec.one_step_map = true;
  const PlantSettings s{1, 1, {}};
  const auto plant = make_expression_plant(spec, 1, 1, s, "nan");
  try {
    abstract_plant(*plant, xg, ug, std::vector<bool>(4, false), {}, Context::get());
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("at state (0)"), std::string::npos) << m;
    EXPECT_NE(m.find("under input (0)"), std::string::npos) << m;
  }
}

TEST(Abstraction, DimensionMismatchAndHugeGridsAreRefused) {
  const PluginRegistry registry;
  const auto di = registry.create_as<Plant>(PluginKind::plant, "di");
  di->configure({0.3, 5, {}}, Options::validate(di->options(), {}, "di"));
  const Grid three =
      Grid::from_bounds(std::vector<double>{0, 0, 0}, std::vector<double>{1, 1, 1}, std::vector<double>{1, 1, 1});
  const Grid one = Grid::from_bounds(std::vector<double>{0}, std::vector<double>{1}, std::vector<double>{1});
  EXPECT_THROW(abstract_plant(*di, three, one, std::vector<bool>(8, false), {}, Context::get()), Error);
  // 10^10 states: refused with the estimate, before anything is allocated.
  const Grid huge =
      Grid::from_bounds(std::vector<double>{0, 0}, std::vector<double>{1e5, 1e5}, std::vector<double>{1, 1});
  try {
    abstract_plant(*di, huge, one, std::vector<bool>(1, false), {}, Context::get());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs about"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sense
