// The long end-to-end runs (a test executable of its own with a longer timeout): the
// two-robots example with 1,000 seeded simulations (about a minute and a half), the DC-DC
// converter behind a lossy sensor channel (about a minute, 1.6 GiB), the vehicle behind a
// lossy actuator channel (25 s), the DC-DC band (30 s) and the vehicle's patrol (20 s).
#include "cli_fixture.hpp"

#include <nlohmann/json.hpp>

namespace {

TEST_F(Cli, TheTwoRobotsExampleVerifiesAndRunsAThousandSeededSimulationsWithoutViolation) {
  const Result pipeline = run("run '" SENSE_EXAMPLES_DIR "/tworobots.toml' -o tworobots --json");
  ASSERT_EQ(pipeline.code, 0) << pipeline.err;
  const nlohmann::json stages = nlohmann::json::parse(pipeline.out);
  EXPECT_EQ(stages["synthesize"]["winning_states"], 8306560603LL);
  EXPECT_TRUE(stages["synthesize"]["initial_winning"].get<bool>());
  EXPECT_TRUE(stages["verify"]["passed"].get<bool>()) << stages["verify"].dump();
  const Result r =
      run("simulate tworobots/controller.sense --runs 1000 --delays uniform --seed 11 --project 0,1 -o sim --json");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["runs"], 1000);
  EXPECT_EQ(j["violations"], 0);
  for (const char* t : {"T1", "T2", "T3", "T4"}) EXPECT_GE(j["visits"][t].get<int>(), 2) << t;
  EXPECT_EQ(j["reconstruction_mismatches"], 0);
}

// examples/dcdc-lossy.toml: the disturbed DC-DC converter, sensor delays 1..2 with up to one
// measurement lost in a row (rule information, sc_losses = 1), safety. Its controller, which
// knows only what arrived, stays safe with 30 % of the measurements lost and the disturbance
// drawn uniformly or at the bound's corners; losing more in a row than the model covers is
// caught as a contradiction.
TEST_F(Cli, TheDcDcConverterStaysSafeBehindALossySensorChannel) {
  const Result pipeline = run("run '" SENSE_EXAMPLES_DIR "/dcdc-lossy.toml' -o lossy --json");
  ASSERT_EQ(pipeline.code, 0) << pipeline.err;
  const nlohmann::json stages = nlohmann::json::parse(pipeline.out);
  EXPECT_TRUE(stages["synthesize"]["initial_winning"].get<bool>());
  EXPECT_TRUE(stages["verify"]["passed"].get<bool>()) << stages["verify"].dump();
  for (const std::string mode : {"uniform", "extreme"}) {
    const Result sim = run("simulate lossy/controller.sense -o s --runs 100 --steps 100 --dropouts 0.3 --disturbance " +
                           mode + " --json");
    ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
    const nlohmann::json j = nlohmann::json::parse(sim.out);
    EXPECT_EQ(j["violations"], 0) << mode;
    EXPECT_EQ(j["reconstruction_mismatches"], 0) << mode;
    EXPECT_GT(j["lost_packets"]["sensor"].get<int>(), 1500) << mode;
  }
  const Result beyond =
      run("simulate lossy/controller.sense -o b --runs 20 --steps 100 --dropouts 0.7 --loss-bound 3,0 --json");
  EXPECT_EQ(beyond.code, 1) << beyond.out;
  EXPECT_GT(nlohmann::json::parse(beyond.out)["violations"].get<int>(), 0);
}

// examples/vehicle-lossy.toml: SCOTS's vehicle with a disturbance, reach around an obstacle in
// the delay-free loop with up to one action lost in a row (rule information, ca_losses = 1).
// Its controller, which never knows whether its last action arrived, reaches T without entering
// O with 30 % of the actions lost, the disturbance uniform or at the corners; the controller of
// the same plant for a channel that loses nothing, behind the same channel, runs into O.
TEST_F(Cli, TheVehicleReachesItsCornerBehindALossyActuatorChannel) {
  const Result pipeline = run("run '" SENSE_EXAMPLES_DIR "/vehicle-lossy.toml' -o lossy --json");
  ASSERT_EQ(pipeline.code, 0) << pipeline.err;
  const nlohmann::json stages = nlohmann::json::parse(pipeline.out);
  EXPECT_TRUE(stages["synthesize"]["initial_winning"].get<bool>());
  EXPECT_EQ(stages["synthesize"]["winning_states"], 632848);
  EXPECT_TRUE(stages["verify"]["passed"].get<bool>()) << stages["verify"].dump();
  for (const std::string mode : {"uniform", "extreme"}) {
    const Result sim =
        run("simulate lossy/controller.sense -o s --runs 300 --dropouts 0.3 --disturbance " + mode + " --json");
    ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
    const nlohmann::json j = nlohmann::json::parse(sim.out);
    EXPECT_EQ(j["violations"], 0) << mode;
    EXPECT_EQ(j["reconstruction_mismatches"], 0) << mode;
    EXPECT_GT(j["lost_packets"]["actuator"].get<int>(), 1000) << mode;
  }
  ASSERT_EQ(run("expand lossy/plant.sense --rule information --sc 1 --ca 0 --initial-input 0,0 -o lossless.sense").code,
            0);
  ASSERT_EQ(run("synthesize lossless.sense --spec reach --target T --avoid O -o lossless-controller.sense").code, 0);
  const Result unaware =
      run("simulate lossless-controller.sense -o u --runs 1000 --dropouts 0.3 --loss-bound 0,1 --disturbance uniform "
          "--json");
  EXPECT_EQ(unaware.code, 1) << unaware.out;
  EXPECT_GT(nlohmann::json::parse(unaware.out)["violations"].get<int>(), 0);
}

// The DC-DC reach-and-stay example (F G T under rule information): run (verify included), 1000
// simulated runs inside the state space; its HOA file gives the same winning set.
TEST_F(Cli, TheDcDcConverterReachesAndStaysInItsBand) {
  const Result pipeline = run("run '" SENSE_EXAMPLES_DIR "/dcdc-stay.toml' -o stay --json");
  ASSERT_EQ(pipeline.code, 0) << pipeline.err;
  const nlohmann::json stages = nlohmann::json::parse(pipeline.out);
  EXPECT_EQ(stages["synthesize"]["spec"], "ltl");
  EXPECT_TRUE(stages["synthesize"]["initial_winning"].get<bool>());
  EXPECT_EQ(stages["synthesize"]["automaton"]["reading"], "Fin(0): co-Büchi, FG outside the marked states");
  EXPECT_TRUE(stages["verify"]["passed"].get<bool>()) << stages["verify"].dump();
  const Result sim = run("simulate stay/controller.sense -o s --runs 1000 --steps 1000 --json");
  ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
  EXPECT_EQ(nlohmann::json::parse(sim.out)["violations"], 0) << sim.out;
  const Result hoa = run("synthesize stay/ncs.sense --spec automaton --hoa '" SENSE_EXAMPLES_DIR
                         "/dcdc-stay.hoa' -o hoa.sense --json");
  ASSERT_EQ(hoa.code, 0) << hoa.err;
  EXPECT_EQ(nlohmann::json::parse(hoa.out)["winning_states"], stages["synthesize"]["winning_states"]);
}

// The vehicle's patrol (G F T1 & G F T2 & G !O, examples/vehicle-patrol.toml, rule information at
// (1,0)): run (verify included), its HOA file gives the same winning set, and simulated runs from
// T1 visit both corners twice without entering O (1,000 runs in docs/specs.md; 200 here).
TEST_F(Cli, TheVehiclePatrolsBothCornersAroundTheObstacle) {
  const Result pipeline = run("run '" SENSE_EXAMPLES_DIR "/vehicle-patrol.toml' -o patrol --json");
  ASSERT_EQ(pipeline.code, 0) << pipeline.err;
  const nlohmann::json stages = nlohmann::json::parse(pipeline.out);
  EXPECT_TRUE(stages["synthesize"]["initial_winning"].get<bool>());
  EXPECT_EQ(stages["synthesize"]["automaton"]["reading"],
            "Inf(0) & Inf(1): generalized Büchi, GF of each mark's states");
  EXPECT_TRUE(stages["verify"]["passed"].get<bool>()) << stages["verify"].dump();
  const Result hoa = run("synthesize patrol/ncs.sense --spec automaton --hoa '" SENSE_EXAMPLES_DIR
                         "/vehicle-patrol.hoa' -o hoa.sense --json");
  ASSERT_EQ(hoa.code, 0) << hoa.err;
  EXPECT_EQ(nlohmann::json::parse(hoa.out)["winning_states"], stages["synthesize"]["winning_states"]);
  const Result sim = run("simulate patrol/controller.sense -o s --runs 200 --json");
  ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
  const nlohmann::json j = nlohmann::json::parse(sim.out);
  EXPECT_EQ(j["violations"], 0) << sim.out;
  EXPECT_EQ(j["reconstruction_mismatches"], 0);
}

}  // namespace
