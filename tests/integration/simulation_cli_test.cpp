// End-to-end tests of `sense-engine simulate`: the robot example's seeded
// runs, the files it writes, and each bad input with its message.
#include "cli_fixture.hpp"

#include <nlohmann/json.hpp>

namespace {

using nlohmann::json;

class CliSimulation : public Cli {
 protected:
  void SetUp() override {
    Cli::SetUp();
    ASSERT_EQ(run("run '" SENSE_EXAMPLES_DIR "/robot.toml' -o robot --no-verify -q").code, 0);
  }
};

TEST_F(CliSimulation, TheRobotExampleRunsAThousandSeededSimulationsWithoutViolation) {
  const Result r =
      run("simulate robot/controller.sense --initial 10,10 --runs 1000 --delays uniform --seed 7 -o sim --json");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["runs"], 1000);
  EXPECT_EQ(j["violations"], 0);
  // Every run visits both targets repeatedly (runs stop after two visits of each).
  EXPECT_GE(j["visits"]["T1"].get<int>(), 2);
  EXPECT_GE(j["visits"]["T2"].get<int>(), 2);
  EXPECT_EQ(j["reconstruction_mismatches"], 0);
  EXPECT_GT(j["min_obstacle_distance"].get<double>(), 0.0);
  EXPECT_TRUE(j["first_violation"].is_null());
  // The trace of the first run: a header, then one line per step from (10, 10) with its NCS state.
  const std::string trace = read(dir / "sim" / "trace.csv");
  EXPECT_EQ(
      trace.rfind(
          "step,time,x0,x1,measured_at,y0,y1,ncs_state,mode,action0,action1,applied0,applied1,sensor_delay,actuator_delay,consistent_states\n",
          0),
      0u);
  EXPECT_NE(trace.find("\n0,0,10,10,,,,\"10,10/q/1,1/1,1\",0,"), std::string::npos) << trace.substr(0, 400);
  const std::string svg = read(dir / "sim" / "run.svg");
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "sim" / "summary.json"));
}

TEST_F(CliSimulation, MaximalDelaysAndTheTextSummary) {
  const Result r = run("simulate robot/controller.sense --delays max --policy first -o sim");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("violations         0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("picture: sim/run.svg"), std::string::npos) << r.out;
}

TEST_F(CliSimulation, AnInitialStateOutsideTheDomainIsRefusedUnlessForced) {
  // (0, 63): the top rows of the arena are not winning (see the coverage picture).
  Result r = run("simulate robot/controller.sense --initial 0,63 -o sim");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("the initial state (0, 63) is outside the controller's domain"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "sim" / "trace.csv"));
  r = run("simulate robot/controller.sense --initial 0,63 --force -o sim --json");
  EXPECT_EQ(r.code, 1) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["violations"], 1);
  EXPECT_NE(j["first_violation"]["what"].get<std::string>().find("outside the controller's domain"), std::string::npos)
      << r.out;
}

TEST_F(CliSimulation, AProblemThatDoesNotMatchThePlantIsRefused) {
  std::string toml = read(SENSE_EXAMPLES_DIR "/robot.toml");
  toml.replace(toml.find("tau = 1"), 7, "tau = 2");
  std::ofstream(dir / "other-tau.toml") << toml;
  Result r = run("simulate robot/controller.sense --problem other-tau.toml -o sim");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("does not match the controller's plant: tau 2"), std::string::npos) << r.err;
  toml = read(SENSE_EXAMPLES_DIR "/robot.toml");
  toml.replace(toml.find("ub = [63, 63]"), 13, "ub = [31, 63]");
  std::ofstream(dir / "other-grid.toml") << toml;
  r = run("simulate robot/controller.sense --problem other-grid.toml -o sim");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("does not match the controller's plant: its state grid differs"), std::string::npos) << r.err;
}

TEST_F(CliSimulation, DelaysOutsideTheModelsBoundsAreRefused) {
  std::ofstream(dir / "delays.csv") << "sensor,actuator\n0.5,1\n1.5,1\n";
  const Result r = run("simulate robot/controller.sense --delays trace --trace delays.csv -o sim");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("delays.csv:3: sensor delay 1.5 is outside the model's bounds [0, 1]"), std::string::npos)
      << r.err;
  std::ofstream(dir / "good.csv") << "0.5,1\n1,2\n0,0\n";
  const Result ok = run("simulate robot/controller.sense --delays trace --trace good.csv -o sim2 --json");
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(json::parse(ok.out)["violations"], 0);
}

TEST_F(CliSimulation, AProjectionIndexOutOfRangeIsAUsageError) {
  const Result r = run("simulate robot/controller.sense --project 0,2 -o sim");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--project 0,2: the plant has 2 state axes (0..1)"), std::string::npos) << r.err;
}

}  // namespace

namespace {

// Time-varying delays (delay slots): the set-valued reconstruction. A safety controller is
// maximally permissive and runs clean; a recurrence controller, extracted ring by ring as if
// the delays in flight were observable, may share no action across the states the controller
// cannot tell apart, which the run reports (docs/simulation.md).
class CliTimeVarying : public Cli {};

TEST_F(CliTimeVarying, SafetyRunsCleanAndARecurrenceControllerThatNeedsHiddenDelaysIsReported) {
  ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense").code, 0);
  ASSERT_EQ(
      run("expand plant.sense --rule time_varying --delays 1:2,1:2 --initial-input 0,0 --initial-state 2,2 -o ncs.sense")
          .code,
      0);
  ASSERT_EQ(run("synthesize ncs.sense --spec safety --safe 1:14,1:14 -o safe.sense").code, 0);
  const Result r = run("simulate safe.sense --runs 20 --steps 50 -o sim --json");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["violations"], 0);
  EXPECT_EQ(j["steps"], 1000);
  ASSERT_EQ(run("synthesize ncs.sense --spec generalized_recurrence --target T1 --target T2 -o rec.sense").code, 0);
  const Result rec = run("simulate rec.sense --runs 5 -o sim2");
  EXPECT_EQ(rec.code, 1);
  EXPECT_NE(rec.out.find("no action is admissible in every NCS state consistent with what the controller has seen"),
            std::string::npos)
      << rec.out;
}

}  // namespace
