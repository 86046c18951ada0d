// End-to-end tests of synthesis through the CLI: run, synthesize (every spec),
// determinize, verify (passing and failing), explore, coverage, and their bad input.
#include "cli_fixture.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <regex>
#include <string>

namespace {

using nlohmann::json;

class CliSynthesis : public Cli {
 protected:
  void SetUp() override {
    Cli::SetUp();
    expand_robot16("0,1", "0,0");
  }
  json run_json(const std::string& args) const {
    const Result r = run(args + " --json");
    EXPECT_EQ(r.code, 0) << args << "\n" << r.err;
    return r.code == 0 ? json::parse(r.out) : json();
  }
};

TEST_F(CliSynthesis, TheRobotExampleEndToEnd) {
  const Result r = run("run '" SENSE_EXAMPLES_DIR "/robot.toml' -o robot --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  for (const char* stage : {"abstract", "expand", "synthesize", "verify", "coverage"})
    EXPECT_TRUE(j.contains(stage)) << stage;
  EXPECT_EQ(j["abstract"]["states"], 3440);
  EXPECT_EQ(j["synthesize"]["spec"], "generalized_recurrence");
  EXPECT_EQ(j["synthesize"]["modes"], 2);
  EXPECT_EQ(j["synthesize"]["initial_winning"], true);  // (10,10) with channels initialising, u0 = (1,1)
  EXPECT_GT(j["synthesize"]["winning_states"].get<std::uint64_t>(), 1000000u);
  EXPECT_EQ(j["verify"]["passed"], true) << j["verify"].dump();
  for (const char* f : {"plant.sense", "ncs.sense", "controller.sense", "coverage.svg", "coverage.txt"}) {
    EXPECT_TRUE(fs::exists(dir / "robot" / f)) << f;
  }
  EXPECT_NE(read(dir / "robot" / "coverage.svg").find("<svg"), std::string::npos);
  // The picture is a stable artifact: 64 rows of 64 cells, the start S, both targets.
  const std::string picture = read(dir / "robot" / "coverage.txt");
  expect_golden("robot_coverage.txt", picture);
  EXPECT_NE(picture.find('S'), std::string::npos);
  // The text summary names every stage.
  const Result t = run("run '" SENSE_EXAMPLES_DIR "/robot.toml' -o robot");
  ASSERT_EQ(t.code, 0) << t.err;
  for (const char* stage : {"abstract", "expand", "synthesize", "verify", "coverage", "passed"}) {
    EXPECT_NE(t.out.find(stage), std::string::npos) << stage << "\n" << t.out;
  }
}

// --engine: the explicit arena and BDDs write the same controller (payloads byte for byte);
// the summary says where the fixed point ran; an unknown engine is a usage error.
TEST_F(CliSynthesis, EveryEngineWritesTheSameController) {
  for (const char* spec :
       {"--spec safety --avoid T2", "--spec reach --target T1", "--spec persistence --target T1",
        "--spec recurrence --target T1 --avoid T2", "--spec generalized_recurrence --target T1 --target T2",
        "--spec ltl --formula 'G F T1 & G F T2'"}) {
    SCOPED_TRACE(spec);
    const json b = run_json(std::string("synthesize ncs.sense ") + spec + " --engine bdd -o b.sense");
    const json e = run_json(std::string("synthesize ncs.sense ") + spec + " --engine explicit -o e.sense");
    const json a = run_json(std::string("synthesize ncs.sense ") + spec + " -o a.sense");
    EXPECT_EQ(b["engine"], "bdd");
    EXPECT_EQ(e["engine"], "explicit");
    EXPECT_EQ(a["engine"], "bdd");  // a game this small never pays for the arena
    EXPECT_EQ(b["winning_states"], e["winning_states"]);
    EXPECT_EQ(b["iterations"], e["iterations"]);
    EXPECT_EQ(payload_bytes(dir / "b.sense"), payload_bytes(dir / "e.sense"));
    EXPECT_EQ(payload_bytes(dir / "b.sense"), payload_bytes(dir / "a.sense"));
    EXPECT_EQ(run("verify e.sense ncs.sense").code, 0);
  }
  const Result bad = run("synthesize ncs.sense --spec reach --target T1 --engine fast -o x.sense");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown engine 'fast': auto, bdd or explicit"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "x.sense"));
}

TEST_F(CliSynthesis, EverySpecificationVerifiesAndDeterminizes) {
  struct Case {
    std::string args;
    std::size_t modes;
  };
  const std::vector<Case> cases = {{"--spec safety --avoid T2", 1},
                                   {"--spec reach --target T1", 1},
                                   {"--spec reach --target T1 --avoid 8:9,0:15 --spec-option horizon=40", 1},
                                   {"--spec persistence --target targets", 1},
                                   {"--spec recurrence --target T1 --target T2", 1},
                                   {"--spec generalized_recurrence --target T1 --target T2", 2}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const json s = run_json("synthesize ncs.sense " + c.args + " -o c.sense");
    ASSERT_FALSE(s.is_null());
    EXPECT_EQ(s["modes"], c.modes);
    EXPECT_GT(s["winning_states"].get<std::uint64_t>(), 0u);
    EXPECT_GT(s["iterations"].get<int>(), 0);
    EXPECT_TRUE(s.contains("bdd_nodes") && s.contains("seconds") && s.contains("initial_winning"));
    const json v = run_json("verify c.sense ncs.sense");
    EXPECT_EQ(v["passed"], true) << v.dump();
    for (const char* policy : {"first", "last", "min", "max", "random"}) {
      const json d = run_json(std::string("determinize c.sense --policy ") + policy + " --seed 7 -o d.sense");
      EXPECT_EQ(d["domain_states"], s["winning_states"]) << policy;
      EXPECT_EQ(run_json("verify d.sense")["passed"], true) << policy;  // the model from the provenance
    }
  }
}

TEST_F(CliSynthesis, VerifyCatchesAControllerForAnotherModel) {
  // The same arena with one more obstacle: a reach controller of the first model
  // drives into it, and verify must say so with a path.
  std::string problem = read(fs::path(SENSE_EXAMPLES_DIR) / "robot16.toml");
  problem.insert(problem.find("[sets.T1]"), "[[obstacles]]\nname = \"wall\"\nbox = [[8, 9], [0, 15]]\n\n");
  std::ofstream(dir / "walled.toml") << problem;
  ASSERT_EQ(run("abstract walled.toml -o walled.sense").code, 0);
  ASSERT_EQ(run("expand walled.sense --rule prolonged --delays 2,2 --initial-input 0,1 -o walled-ncs.sense").code, 0);
  ASSERT_EQ(run("synthesize ncs.sense --spec reach --target T1 -o c.sense").code, 0);
  Result r = run("verify c.sense walled-ncs.sense");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("FAILED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("counterexample"), std::string::npos) << r.out;
  const Result j = run("verify c.sense walled-ncs.sense --json");
  EXPECT_EQ(j.code, 1);
  const json v = json::parse(j.out);
  EXPECT_EQ(v["passed"], false);
  EXPECT_FALSE(v["failure"].get<std::string>().empty());
  EXPECT_GT(v["counterexample"].size(), 0u);
  // A controller of a model with other delays does not even fit.
  ASSERT_EQ(run("expand plant.sense --rule prolonged --delays 2,3 -o other.sense").code, 0);
  r = run("verify c.sense other.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("not synthesized for this model"), std::string::npos) << r.err;
}

TEST_F(CliSynthesis, ExploreControllersAndModels) {
  ASSERT_EQ(run("synthesize ncs.sense --spec generalized_recurrence --target T1 --target T2 -o c.sense").code, 0);
  json e = run_json("explore c.sense --state 0,0/q/0,1/0,1");
  EXPECT_EQ(e["in_domain"], true);
  EXPECT_EQ(e["acting_mode"], 0);
  EXPECT_EQ(e["target"], "T1");
  // While x2 is q the action is frozen to u0 = (0, 1).
  EXPECT_EQ(e["actions"], json::array({json::array({0.0, 1.0})}));
  EXPECT_EQ(e["state"]["x2"], "q");
  // At a state of T1 mode 0 advances to mode 1.
  e = run_json("explore c.sense --state 12,12/12,11/0,1/0,1 --mode 0");
  EXPECT_EQ(e["acting_mode"], 1);
  EXPECT_EQ(e["target"], "T2");
  const Result t = run("explore c.sense --state 0,0/q/0,1/0,1");
  EXPECT_NE(t.out.find("x2 = q"), std::string::npos) << t.out;
  // The model: successors step by step.
  const json m = run_json("explore ncs.sense --state 0,0/q/0,1/0,1 --inputs 0,1/1,0");
  ASSERT_EQ(m["steps"].size(), 3u);
  EXPECT_EQ(m["steps"][1]["count"], 1);
  EXPECT_EQ(m["steps"][1]["states"][0]["x1"], json::array({0.0, 1.0}));  // u2 = u0 = (0, 1) applies
  EXPECT_EQ(m["steps"][2]["states"][0]["x2"], json::array({0.0, 1.0}));
  EXPECT_EQ(m["steps"][2]["states"][0]["x1"], json::array({0.0, 2.0}));
  // An action other than u0 while x2 is q has no successor.
  EXPECT_EQ(run_json("explore ncs.sense --state 0,0/q/0,1/0,1 --inputs 1,0")["steps"][1]["count"], 0);
  // Not a grid point: refused, the nearest one named.
  Result r = run("explore c.sense --state 0.4,0/q/0,1/0,1");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("not a grid point"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nearest: 0"), std::string::npos) << r.err;
  r = run("explore c.sense --state 0,0/0,1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("x1/x2/u1/u2"), std::string::npos) << r.err;
  r = run("explore c.sense --state q/0,0/0,1/0,1");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot be q"), std::string::npos) << r.err;
  r = run("explore plant.sense --state 0,0");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("not a file of kind plant"), std::string::npos) << r.err;
}

TEST_F(CliSynthesis, CoveragePictures) {
  ASSERT_EQ(run("synthesize ncs.sense --spec reach --target T1 -o c.sense").code, 0);
  Result r = run("coverage c.sense --svg c.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find('+'), std::string::npos);
  EXPECT_NE(r.out.find('#'), std::string::npos);  // the obstacle
  EXPECT_NE(r.out.find("free cells winning"), std::string::npos);
  EXPECT_NE(read(dir / "c.svg").find("</svg>"), std::string::npos);
  const json j = run_json("coverage c.sense");
  EXPECT_EQ(j["cells"], 256);
  EXPECT_EQ(j["free_cells"], 240);
  EXPECT_GT(j["winning_cells"].get<int>(), 100);
  r = run("coverage c.sense --project 0,0");
  EXPECT_EQ(r.code, 2);
}

TEST_F(CliSynthesis, BadInput) {
  Result r = run("synthesize ncs.sense --spec reach --target 20:30,20:30 -o c.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("outside the state space"), std::string::npos) << r.err;
  r = run("synthesize ncs.sense --spec reach --target 4:5,4:5 -o c.sense");  // inside the obstacle
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("nothing to reach"), std::string::npos) << r.err;
  r = run("synthesize ncs.sense --spec reach --target 1:2 -o c.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("1 intervals, the plant state has 2 dimensions"), std::string::npos) << r.err;
  r = run("synthesize ncs.sense --spec reach --target Nowhere -o c.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no set of that name"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("T1"), std::string::npos) << r.err;  // the known names are listed
  r = run("synthesize ncs.sense --spec liveness --target T1 -o c.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown spec plugin 'liveness'"), std::string::npos) << r.err;
  r = run("synthesize ncs.sense --spec reach --target T1 --spec-option speed=2 -o c.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown option 'speed'"), std::string::npos) << r.err;
  r = run("synthesize ncs.sense --spec reach -o c.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("needs a target"), std::string::npos) << r.err;
  r = run("synthesize ncs.sense --spec safety -o c.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("safe set"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "c.sense"));
  // Files of the wrong kind.
  ASSERT_EQ(run("synthesize ncs.sense --spec reach --target T1 -o c.sense").code, 0);
  r = run("synthesize c.sense --spec reach --target T1 -o d.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("expected an NCS model (kind ncs), got a file of kind controller"), std::string::npos) << r.err;
  r = run("verify ncs.sense ncs.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("expected a controller"), std::string::npos) << r.err;
  r = run("determinize c.sense --policy best -o d.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown determinisation policy"), std::string::npos) << r.err;
  // A SENSE-compatible model is for counting only.
  ASSERT_EQ(run("expand plant.sense --rule prolonged --rule-option compat=sense --delays 2,2 -o s.sense").code, 0);
  r = run("synthesize s.sense --spec reach --target T1 -o d.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("raw-code"), std::string::npos) << r.err;
}

}  // namespace
