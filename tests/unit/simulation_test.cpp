// Closed-loop simulation: the simulator's timing is the model's (with always-
// maximal delays and a deterministic abstraction, the reconstructed states form
// a path of the NCS model, and they are the true states' cells), the network
// respects the bounds, and a broken controller is caught by the check.
#include "ncs_util.hpp"

#include <sense/abstraction.hpp>
#include <sense/context.hpp>
#include <sense/controller.hpp>
#include <sense/error.hpp>
#include <sense/game.hpp>
#include <sense/network.hpp>
#include <sense/plugin/ode_plant.hpp>
#include <sense/simulation.hpp>
#include <sense/synthesis.hpp>

#include <gtest/gtest.h>
#include <fmt/format.h>
#include <unistd.h>

#include <fstream>
#include <random>

namespace sense {
namespace {

// x' = x + u: an exact deterministic abstraction on a unit grid.
class Translation final : public OdePlant<2, 2, Translation> {
 public:
  static constexpr Growth growth = Growth::none;
  static constexpr bool one_step_map = true;
  State step(const State& x, const Input& u) const { return x + u; }
  std::string describe() const override { return "translation"; }
};

// The translation plant, configured, with the simulated plant's and the controller's evaluators.
struct ConfiguredPlant {
  std::unique_ptr<Translation> plant = std::make_unique<Translation>();
  PlantEvaluatorPtr truth;
  ConfiguredPlant() {
    plant->configure({1.0, 1, {}}, Options());
    truth = plant->evaluator();
  }
};

struct LoopParts {
  Grid states, inputs;
  std::vector<bool> removed;
  PlantAbstraction abstraction;
  PlantModel plant;
  NcsModel model;
};

LoopParts make_setup(std::uint64_t w, std::uint64_t h, std::vector<bool> removed, DelayBounds d, const Translation& p) {
  const double lb[] = {0, 0}, ub[] = {static_cast<double>(w - 1), static_cast<double>(h - 1)}, eta[] = {1, 1};
  const double ulb[] = {-1, -1}, uub[] = {1, 1};
  Grid xs = Grid::from_bounds(lb, ub, eta);
  Grid us = Grid::from_bounds(ulb, uub, eta);
  PlantAbstraction a = abstract_plant(p, xs, us, removed, {}, Context::get());
  PlantModel pm = sense::plant_model_of(a, 1.0);
  const std::vector<std::uint64_t> u0 = {1, 1};  // (0, 0)
  NcsModel m = test::expand(pm, "prolonged", d, u0);
  return LoopParts{xs, us, std::move(removed), std::move(a), std::move(pm), std::move(m)};
}

Controller controller_of(const NcsModel& m, const SynthesisResult& r, const Set& obstacles) {
  Controller c = test::make_controller(m, r, {Acceptance::Goal::stay, {}, {}, std::nullopt});
  c.tau = 1.0;
  c.sets = {{"obstacles", obstacles}};
  return c;
}

Element concat(Element a, const Element& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(Simulation, MaximalDelaysFollowAPathOfTheModel) {
  const ConfiguredPlant concrete;
  Translation& plant = *concrete.plant;
  PlantEvaluator* truth = concrete.truth.get();
  std::mt19937_64 rng(2026);
  int simulated = 0;
  for (int instance = 0; instance < 12; ++instance) {
    const std::uint64_t w = 4 + rng() % 4, h = 3 + rng() % 4;
    std::vector<bool> removed(w * h);
    for (std::size_t i = 0; i < removed.size(); ++i) removed[i] = rng() % 10 == 0;
    const DelayBounds d = test::constant(1 + static_cast<int>(rng() % 3), 1 + static_cast<int>(rng() % 3));
    const LoopParts s = make_setup(w, h, removed, d, plant);
    const Game game(s.model);
    const SynthesisResult r = solve_safety(game, game.valid());
    const Controller c = controller_of(s.model, r, s.model.lift(s.abstraction.state_set.complement()));
    const Set relation = s.model.relation().as_set();
    ClosedLoop loop(c, s.model, *truth, {0, 0});
    for (int start = 0; start < 3; ++start) {
      const std::vector<double> x0 = {static_cast<double>(rng() % w), static_cast<double>(rng() % h)};
      if (removed[static_cast<std::size_t>(x0[1]) * w + static_cast<std::size_t>(x0[0])]) continue;
      if (!loop.in_domain(loop.initial_state(x0))) continue;
      Network net(network_bounds(d, *s.model.execution), DelayProfile::max, {}, 0.0, 7);
      SimulationOptions o;
      o.initial = x0;
      o.max_steps = 40;
      o.policy = DeterminizationPolicy::random;
      const SimulationRun run = loop.run(o, net, rng());
      const std::string label =
          fmt::format("{}x{} grid, delays ({},{}), from ({},{})", w, h, d.sc_max, d.ca_max, x0[0], x0[1]);
      ASSERT_FALSE(run.violation) << label << ": " << run.violation->what;
      ASSERT_EQ(run.steps.size(), 41u) << label;
      EXPECT_EQ(run.mismatches, 0u) << label;
      EXPECT_EQ(run.steps[0].ncs_state, loop.initial_state(x0)) << label;
      for (std::size_t k = 0; k + 1 < run.steps.size(); ++k) {
        const SimulationStep& a = run.steps[k];
        const SimulationStep& b = run.steps[k + 1];
        ASSERT_TRUE(a.action) << label;
        ASSERT_TRUE(relation.contains(concat(concat(a.ncs_state, *a.action), b.ncs_state)))
            << label << ": step " << k << " -> " << k + 1 << " is no transition of the model";
        // x1 is the true state's cell (the abstraction is exact for this plant).
        EXPECT_EQ(static_cast<double>(b.ncs_state[0]), b.state[0]) << label;
        EXPECT_EQ(static_cast<double>(b.ncs_state[1]), b.state[1]) << label;
      }
      ++simulated;
    }
  }
  EXPECT_GT(simulated, 10);
}

TEST(Simulation, UniformDelaysStayInTheBoundsAndKeepASafeController) {
  const ConfiguredPlant concrete;
  Translation& plant = *concrete.plant;
  PlantEvaluator* truth = concrete.truth.get();
  std::vector<bool> removed(8 * 6);
  removed[2 * 8 + 4] = removed[3 * 8 + 4] = true;
  const DelayBounds d = test::constant(3, 2);
  const LoopParts s = make_setup(8, 6, removed, d, plant);
  const Game game(s.model);
  const SynthesisResult r = solve_safety(game, game.valid());
  const Controller c = controller_of(s.model, r, s.model.lift(s.abstraction.state_set.complement()));
  ClosedLoop loop(c, s.model, *truth, {0, 0});
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    Network net(network_bounds(d, *s.model.execution), DelayProfile::uniform, {}, 0.0, seed);
    SimulationOptions o;
    o.initial = {1, 1};
    o.max_steps = 100;
    o.policy = DeterminizationPolicy::random;
    const SimulationRun run = loop.run(o, net, seed);
    ASSERT_FALSE(run.violation) << run.violation->what;
    for (const SimulationStep& st : run.steps) {
      if (!st.action) continue;
      EXPECT_LE(*st.sensor_delay, 2.0);
      EXPECT_LE(*st.actuator_delay, 2.0);
      EXPECT_GE(*st.sensor_delay, 0.0);
    }
  }
}

// The 7 x 6 translation arena with its centre cell removed behind time-varying delays (1:2 on
// both channels), its maximal safe controller and their closed loop.
struct TimeVaryingLoop {
  const DelayBounds delays{1, 2, 1, 2};
  ConfiguredPlant concrete;
  NcsModel model;
  Controller controller;
  std::unique_ptr<ClosedLoop> loop;
  TimeVaryingLoop() {
    std::vector<bool> removed(7 * 6);
    removed[3 * 7 + 3] = true;
    const double lb[] = {0, 0}, ub[] = {6, 5}, eta[] = {1, 1}, ulb[] = {-1, -1}, uub[] = {1, 1};
    const Grid xs = Grid::from_bounds(lb, ub, eta), us = Grid::from_bounds(ulb, uub, eta);
    const PlantAbstraction a = abstract_plant(*concrete.plant, xs, us, removed, {}, Context::get());
    model = test::expand(sense::plant_model_of(a, 1.0), "time_varying", delays, std::vector<std::uint64_t>{1, 1});
    const Game game(model);
    controller = controller_of(model, solve_safety(game, game.valid()), model.lift(a.state_set.complement()));
    loop = std::make_unique<ClosedLoop>(controller, model, *concrete.truth, std::vector<double>{0, 0});
  }
};

// time_varying with ranges: the controller cannot see the delays of packets in
// flight; it acts on every state consistent with what it has seen.
TEST(Simulation, TimeVaryingDelaysAreSimulatedWithASetValuedReconstruction) {
  const TimeVaryingLoop setup;
  const NcsModel& model = setup.model;
  const Controller& c = setup.controller;
  PlantEvaluator* truth = setup.concrete.truth.get();
  const DelayBounds d = setup.delays;
  ASSERT_FALSE(model.slots_with(SlotRole::delay_code).empty());
  ClosedLoop& loop = *setup.loop;
  ASSERT_TRUE(loop.in_domain(loop.initial_state({1, 1})));
  std::size_t steps = 0;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    Network net(network_bounds(d, *model.execution), DelayProfile::uniform, {}, 0.0, seed);
    SimulationOptions o;
    o.initial = {1, 1};
    o.max_steps = 60;
    o.policy = DeterminizationPolicy::random;
    const SimulationRun run = loop.run(o, net, seed);
    ASSERT_FALSE(run.violation) << "seed " << seed << ": " << run.violation->what << " at step " << run.violation->step;
    EXPECT_EQ(run.mismatches, 0u);
    steps += run.length;
  }
  EXPECT_EQ(steps, 600u);
  // A model that declares no execution semantics is refused.
  NcsModel silent = model;
  silent.execution.reset();
  EXPECT_THROW(ClosedLoop(c, silent, *truth, {0, 0}), Error);
}

// RemoteSession is the remote controller simulate runs: fed the packets a simulated network
// delivered (time-varying delays, a set-valued belief, random choices with the run's seed), it
// sends the same actions, in the same modes, with the same number of consistent states.
TEST(Simulation, TheRemoteSessionReplaysSimulatedRuns) {
  const TimeVaryingLoop setup;
  const NcsModel& model = setup.model;
  const DelayBounds d = setup.delays;
  ClosedLoop& loop = *setup.loop;
  std::size_t several = 0;
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    Network net(network_bounds(d, *model.execution), DelayProfile::uniform, {}, 0.0, seed);
    SimulationOptions o;
    o.initial = {1, 1};
    o.max_steps = 40;
    o.policy = DeterminizationPolicy::random;
    const SimulationRun run = loop.run(o, net, seed);
    ASSERT_FALSE(run.violation);
    RemoteSession session(loop, o.initial, DeterminizationPolicy::random, seed);
    std::vector<std::size_t> in_flight;
    for (std::size_t k = 0; k < run.length; ++k) {
      const SimulationStep& s = run.steps[k];
      if (s.sensor_delay) in_flight.push_back(k);
      std::vector<ReceivedMeasurement> arrived;
      for (auto it = in_flight.begin(); it != in_flight.end();) {
        if (static_cast<double>(*it) + *run.steps[*it].sensor_delay <= static_cast<double>(k) + 1e-9) {
          arrived.push_back({*it, run.steps[*it].state, std::nullopt});
          it = in_flight.erase(it);
        } else {
          ++it;
        }
      }
      const RemoteDecision r = session.step(arrived);
      ASSERT_TRUE(r.action) << r.why;
      EXPECT_EQ(*r.action, *s.action) << "seed " << seed << ", step " << k;
      EXPECT_EQ(r.mode, s.mode);
      EXPECT_EQ(r.consistent_states, s.consistent_states);
      several += r.consistent_states > 1;
    }
    EXPECT_EQ(session.steps(), run.length);
  }
  EXPECT_GT(several, 0u);  // the belief was a set at times: the replay checks more than one state
  // A packet from the future is refused.
  RemoteSession session(loop, {1, 1});
  EXPECT_THROW(session.step({{2, {1, 1}, std::nullopt}}), Error);
}

TEST(Simulation, ABrokenControllerIsCaught) {
  const ConfiguredPlant concrete;
  Translation& plant = *concrete.plant;
  PlantEvaluator* truth = concrete.truth.get();
  std::vector<bool> removed(8 * 3);
  removed[1 * 8 + 5] = true;  // an obstacle at (5, 1)
  const DelayBounds d = test::constant(2, 2);
  const LoopParts s = make_setup(8, 3, removed, d, plant);
  const Game game(s.model);
  SynthesisResult r = solve_safety(game, game.valid());
  // Broken: every state of the domain admits "right" only, which runs into the obstacle.
  const std::vector<std::uint64_t> right = {2, 1};
  r.modes[0].pairs = s.model.layout->point({s.model.input, Copy::current}, right);
  r.winning = s.model.valid();
  const Controller c = controller_of(s.model, r, s.model.lift(s.abstraction.state_set.complement()));
  ClosedLoop loop(c, s.model, *truth, {0, 0});
  Network net(network_bounds(d, *s.model.execution), DelayProfile::uniform, {}, 0.0, 3);
  SimulationOptions o;
  o.initial = {0, 1};
  o.max_steps = 50;
  const SimulationRun run = loop.run(o, net, 1);
  ASSERT_TRUE(run.violation);
  // u0 = (0, 0) is applied for the first M = 2 steps, then one cell per step.
  EXPECT_EQ(run.violation->step, 5u + 2u);
  EXPECT_NE(run.violation->what.find("obstacle"), std::string::npos) << run.violation->what;
}

TEST(Simulation, DelayTracesOutsideTheBoundsAreRefused) {
  const auto dir = std::filesystem::temp_directory_path() / ("sense-sim-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const NetworkBounds d = network_bounds(test::constant(2, 2), ExecutionSemantics{});
  {
    std::ofstream(dir / "ok.csv") << "sensor,actuator\n0.5,2\n1,0\n";
    std::ofstream(dir / "bad.csv") << "0.5,2\n1,2.5\n";
    std::ofstream(dir / "junk.csv") << "0.5,2\nzero,1\n";
  }
  EXPECT_EQ(read_delay_trace(dir / "ok.csv", d).size(), 2u);
  try {
    read_delay_trace(dir / "bad.csv", d);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(":2: actuator delay 2.5 is outside the model's bounds"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(read_delay_trace(dir / "junk.csv", d), Error);
  Network net(d, DelayProfile::trace, read_delay_trace(dir / "ok.csv", d), 0.0, 1);
  EXPECT_EQ(*net.send(0).actuator, 2.0);
  EXPECT_EQ(*net.send(1).sensor, 1.0);
  EXPECT_EQ(*net.send(2).sensor, 0.5);  // replayed cyclically
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sense
