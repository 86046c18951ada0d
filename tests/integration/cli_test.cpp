// End-to-end tests of the CLI: run sense-engine as a user would and check exit
// codes, messages, files and golden outputs. SENSE_UPDATE_GOLDEN=1 rewrites
// the golden files.
#include "cli_fixture.hpp"

#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <map>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

}  // namespace

namespace {

TEST_F(Cli, HelpForTheProgramAndEveryCommand) {
  Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("Usage: sense-engine"), std::string::npos);
  for (const char* command : {"dump", "set"}) {
    EXPECT_NE(r.out.find(std::string("  ") + command), std::string::npos) << command;
    for (const std::string& form : {std::string(command) + " --help", std::string(command) + " -h",
                                    std::string("help ") + command, std::string("--help ") + command}) {
      const Result h = run(form);
      EXPECT_EQ(h.code, 0) << form;
      EXPECT_NE(h.out.find(std::string("Usage: sense-engine ") + command), std::string::npos) << form << h.out;
      EXPECT_NE(h.out.find("--json"), std::string::npos) << form;
    }
  }
  // Regression (issue 19, finding 13): `help --help` was a usage error.
  for (const std::string form : {"help", "help --help", "help -h"}) {
    const Result h = run(form);
    EXPECT_EQ(h.code, 0) << form << h.err;
    EXPECT_NE(h.out.find("Usage: sense-engine"), std::string::npos) << form;
  }
}

TEST_F(Cli, VersionAndUsageErrors) {
  Result r = run("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out.rfind("sense-engine 0.", 0), 0u) << r.out;

  r = run("");
  EXPECT_EQ(r.code, 2);
  r = run("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown command 'frobnicate'"), std::string::npos) << r.err;
  r = run("dump --frobnicate x.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("Try 'sense-engine dump --help'"), std::string::npos) << r.err;
  r = run("set -o x.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("is required but missing"), std::string::npos) << r.err;
  r = run("set --lb 0,a --ub 1,1 --eta 1,1 -o x.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not a comma-separated list"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.sense"));
}

TEST_F(Cli, BddSizingOptionsBeforeOrAfterTheCommand) {
  Result r = run(std::string("--bdd-nodes 5000 --bdd-limit 200000 ") + robot_targets);
  EXPECT_EQ(r.code, 0) << r.err;
  r = run("dump targets.sense --bdd-nodes=20000 --bdd-limit 400000 --json");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["payloads"][0]["elements"], 242);
  r = run("--bdd-limit 10 dump targets.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("must exceed the current node table size"), std::string::npos) << r.err;
  r = run("--bdd-limit");
  EXPECT_EQ(r.code, 2);
  // BuDDy fails on tables of a few nodes (SIGFPE in its prime search): refused before it starts.
  for (const char* tiny : {"0", "5", "1023"}) {
    r = run(std::string("--bdd-nodes ") + tiny + " dump targets.sense");
    EXPECT_EQ(r.code, 2) << tiny;
    EXPECT_NE(r.err.find("must be at least 1024 nodes"), std::string::npos) << r.err;
  }
  r = run("--bdd-nodes 1024 --bdd-gc-stress dump targets.sense --json");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["payloads"][0]["elements"], 242);
}

TEST_F(Cli, SetThenDumpMatchesGoldenText) {
  Result r = run(robot_targets);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("242 cells"), std::string::npos) << r.err;
  r = run("dump targets.sense --limit 4");
  ASSERT_EQ(r.code, 0) << r.err;
  expect_golden("dump-robot-targets.txt", r.out);
}

TEST_F(Cli, DumpJsonHasKindGridsLayoutAndPayloadSizes) {
  ASSERT_EQ(run(robot_targets).code, 0);
  const Result r = run("dump --json targets.sense --limit 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "set");
  EXPECT_EQ(j["format_version"], 1);
  EXPECT_EQ(j["grids"]["X"]["axes"][0]["points"], 64);
  EXPECT_EQ(j["layout"]["variables"].size(), 12u);
  ASSERT_EQ(j["payloads"].size(), 1u);
  EXPECT_EQ(j["payloads"][0]["name"], "targets");
  EXPECT_EQ(j["payloads"][0]["elements"], 242);
  EXPECT_GT(j["payloads"][0]["nodes"].get<int>(), 0);
  EXPECT_EQ(j["payloads"][0]["first"][0]["x"], nlohmann::json::array({5.0, 45.0}));
  expect_golden("dump-robot-targets.json", r.out);
  // --json before the command works too; -q silences the summary on stderr.
  const Result q = run("--json -q dump targets.sense --payload targets");
  EXPECT_EQ(q.code, 0);
  EXPECT_EQ(nlohmann::json::parse(q.out)["payloads"][0]["elements"], 242);
  const Result quiet = run(std::string("-q ") + robot_targets);
  EXPECT_EQ(quiet.code, 0);
  EXPECT_EQ(quiet.err, "");
}

TEST_F(Cli, SetsFromInnerBoxesPointsAndRemovals) {
  // DI target: INNER [2.4, 3.4] x [1.5, 3.3] is 20 cells (CASES.md 1).
  Result r = run("--json set --lb 0.6,0.3 --ub 3.4,3.3 --eta 0.2,0.3 --inner --box 2.4:3.4,1.5:3.3 -o di.sense");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["elements"], 20);
  // robot64: the nine obstacles remove 656 cells, 3440 remain (CASES.md 3).
  r =
      run("--json set --lb 0,0 --ub 63,63 --eta 1,1 --box 0:63,0:63 --remove 5:15,20:22 --remove 15:17,5:22 "
          "--remove 48:50,45:60 --remove 51:58,45:47 --remove 27:36,20:45 --remove 44:49,27:36 "
          "--remove 27:36,52:57 --remove 27:36,5:10 --remove 14:19,27:36 -o free.sense");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["elements"], 3440);
  r = run("--json set --lb 0,0 --ub 63,63 --eta 1,1 --point 10,10 --point 10.4,9.6 --point 11,10 -o p.sense");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["elements"], 2);
  r = run("set --lb 0,0 --ub 63,63 --eta 1,1 --point 70,10 -o p.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("outside the grid"), std::string::npos) << r.err;
}

TEST_F(Cli, BadInputGetsOneMessageAndExitCodeOne) {
  Result r = run("dump absent.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("'absent.sense' does not exist"), std::string::npos) << r.err;

  std::ofstream(dir / "foreign.bdd") << "#scots dimension: 2\n";
  r = run("dump foreign.bdd");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("is not a sense file"), std::string::npos) << r.err;

  ASSERT_EQ(run(robot_targets).code, 0);
  const std::string bytes = read(dir / "targets.sense");
  std::ofstream(dir / "cut.sense", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  r = run("dump cut.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;

  r = run("set --lb 1,0 --ub 0,1 --eta 1,1 -o bad.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("upper bound 0 is below lower bound 1"), std::string::npos) << r.err;
  r = run("set --lb 0 --ub 1 --eta 0 -o bad.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("eta must be positive"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "bad.sense"));
}

TEST_F(Cli, UnwritableOutputKeepsTheOldFile) {
  ASSERT_EQ(run(robot_targets).code, 0);
  const std::string before = read(dir / "targets.sense");
  // Fails before writing: the old file is untouched.
  Result r = run("set --lb 0,0 --ub 63,63 --eta 1,1 --box 5:15 -o targets.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(read(dir / "targets.sense"), before);
  // An output path through a regular file cannot be written.
  r = run("set --lb 0,0 --ub 63,63 --eta 1,1 --box 5:15,5:15 -o targets.sense/x.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot write 'targets.sense/x.sense'"), std::string::npos) << r.err;
  EXPECT_EQ(read(dir / "targets.sense"), before);
  // Overwriting goes through a temporary: nothing else is left in the directory.
  r = run("set --lb 0,0 --ub 63,63 --eta 1,1 --box 5:6,5:6 -o targets.sense");
  EXPECT_EQ(r.code, 0);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir))
    files += e.path().extension() == ".sense" || e.path().filename().string().find(".tmp") != std::string::npos;
  EXPECT_EQ(files, 1u);
}

}  // namespace

namespace {

class CliPipeline : public Cli {};

TEST_F(CliPipeline, AbstractWritesAPlantModelWithItsSummary) {
  const std::string problem = std::string(SENSE_EXAMPLES_DIR) + "/robot16.toml";
  Result r = run("abstract --json '" + problem + "' -o plant.sense");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["states"], 240);
  EXPECT_EQ(j["inputs"], 9);
  EXPECT_EQ(j["pairs"], 1928);
  EXPECT_EQ(j["transitions"], 1928);
  EXPECT_EQ(j["deterministic"], true);
  EXPECT_GT(j["bdd_nodes"].get<int>(), 0);
  EXPECT_TRUE(j.contains("seconds"));
  r = run("dump --json plant.sense --limit 1");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json d = nlohmann::json::parse(r.out);
  EXPECT_EQ(d["kind"], "plant");
  EXPECT_EQ(d["tau"], 1.0);
  std::map<std::string, nlohmann::json> payloads;
  for (const auto& p : d["payloads"]) payloads[p["name"]] = p;
  EXPECT_EQ(payloads["transitions"]["elements"], 1928);
  EXPECT_EQ(payloads["states"]["elements"], 240);
  EXPECT_EQ(payloads["obstacles"]["elements"], 16);
  EXPECT_EQ(payloads["set:T1"]["elements"], 4);
  EXPECT_EQ(payloads["set:targets"]["elements"], 8);
  EXPECT_EQ(payloads["transitions"]["space"], nlohmann::json::array({"x", "u", "x'"}));
  r = run("abstract '" + problem + "' -o plant2.sense --threads 1");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("transitions    1928"), std::string::npos) << r.out;
}

TEST_F(CliPipeline, AbstractBadInput) {
  std::ofstream(dir / "syntax.toml") << "tau = 0.3\n[plant\n";
  Result r = run("abstract syntax.toml -o p.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("syntax.toml:2:"), std::string::npos) << r.err;
  std::ofstream(dir / "unknown.toml")
      << "tau = 1\n[plant]\nplugin = \"warp\"\n[states]\nlb = [0]\nub = [3]\neta = [1]\n"
         "[inputs]\nlb = [0]\nub = [1]\neta = [1]\n";
  r = run("abstract unknown.toml -o p.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown plant plugin 'warp'"), std::string::npos) << r.err;
  r = run("abstract absent.toml -o p.sense");
  EXPECT_EQ(r.code, 1);
  r = run("abstract");
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(dir / "p.sense"));
}

TEST_F(CliPipeline, PluginsListsLoadedAndRefused) {
  Result r = run("plugins");
  ASSERT_EQ(r.code, 0) << r.err;
  // Columns are padded to the widest kind (backend), so match any run of spaces.
  EXPECT_TRUE(std::regex_search(r.out, std::regex("plant +dcdc"))) << r.out;
  r = run("--json --plugin-path " SENSE_FIXTURE_PLUGIN_DIR " plugins");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  std::map<std::string, std::string> status;
  for (const auto& p : j["plugins"]) status[p["name"]] = p["status"];
  EXPECT_EQ(status["di"], "loaded");
  EXPECT_EQ(status["wrongabi"], "refused");
  EXPECT_EQ(status["nofactory"], "refused");
  EXPECT_EQ(status["foreign"], "refused");
  r = run("--plugin-path /no/such/dir plugins");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  r = run("plugins --options");
  EXPECT_NE(r.out.find("omega_squared"), std::string::npos) << r.out;
}

}  // namespace

namespace {

class CliExpand : public Cli {
 protected:
  void SetUp() override {
    Cli::SetUp();
    ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/di.toml' -o di.sense").code, 0);
  }
};

TEST_F(CliExpand, SenseCompatibleCountOfTheDoubleIntegrator) {
  Result r = run("expand di.sense --rule prolonged --rule-option compat=sense --delays 2,2 -o ncs.sense --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["transitions"], 14096);
  EXPECT_EQ(j["raw_codes"], true);
  r = run(
      "expand di.sense --rule prolonged --delays 3,2 --initial-input 0.3 --initial-state 0.6,0.6 --monolithic -o ncs.sense --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json k = nlohmann::json::parse(r.out);
  EXPECT_GT(k["monolithic_nodes"].get<int>(), 0);
  r = run("dump --json ncs.sense --limit 1");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json d = nlohmann::json::parse(r.out);
  EXPECT_EQ(d["kind"], "ncs");
  EXPECT_EQ(d["delays"], (nlohmann::json{{"sc", {3, 3}}, {"ca", {2, 2}}}));
  std::map<std::string, nlohmann::json> payloads;
  for (const auto& p : d["payloads"]) payloads[p["name"]] = p;
  EXPECT_EQ(payloads["monolithic"]["elements"], k["transitions"]);
  EXPECT_EQ(payloads["initial"]["elements"], 1);
  EXPECT_GT(payloads["set:target"]["elements"].get<int>(), 0);
  // time_varying with equal bounds counts like prolonged
  r = run("expand di.sense --rule time_varying --delays 3,2 --initial-input 0.3 -o tv.sense --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["transitions"], k["transitions"]);
}

// The syntax and JSON fields: --sc/--ca, state_bits, transitions over
// valid codes beside SENSE's count, the monolithic relation's size and time.
TEST_F(CliExpand, SensorAndActuatorDelaysAndTheSummary) {
  Result r =
      run("expand di.sense --rule prolonged --rule-option compat=sense --sc 2 --ca 3 --monolithic -o s.sense --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["transitions_sense"], 56336);
  EXPECT_TRUE(j["transitions"].is_number());
  EXPECT_GT(j["state_bits"].get<int>(), 0);
  EXPECT_LT(j["state_bits"].get<int>(), j["bdd_variables"].get<int>());
  EXPECT_GT(j["monolithic_nodes"].get<int>(), 0);
  EXPECT_GE(j["monolithic_seconds"].get<double>(), 0.0);
  r = run("expand di.sense --rule prolonged --sc 2 --ca 3 -o o.sense --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json o = nlohmann::json::parse(r.out);
  EXPECT_FALSE(o.contains("transitions_sense"));
  EXPECT_FALSE(o.contains("monolithic_seconds"));
  r = run("expand di.sense --rule prolonged --delays 2,3 -o d.sense --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["transitions"], o["transitions"]);
  r = run("expand di.sense --rule time_varying --sc 1:2 --ca 2 -o tv.sense --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["delays"]["sc"], nlohmann::json::array({1, 2}));
  // The two forms do not mix, and --sc needs --ca.
  r = run("expand di.sense --rule prolonged --sc 2 --delays 2,2 -o x.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not both"), std::string::npos) << r.err;
  r = run("expand di.sense --rule prolonged --sc 2 -o x.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--sc and --ca go together"), std::string::npos) << r.err;
  r = run("expand di.sense --rule prolonged -o x.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("delays are missing"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.sense"));
  // --quiet: no summary on stdout.
  r = run("-q expand di.sense --rule prolonged --sc 2 --ca 2 -o q.sense");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST_F(CliExpand, HelpListsTheRulesAndTheirOptions) {
  const Result r = run("expand --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("prolonged"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("compat"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("time_varying"), std::string::npos) << r.out;
  const Result a = run("abstract --help");
  EXPECT_NE(a.out.find("omega_squared"), std::string::npos) << a.out;
}

TEST_F(CliExpand, BadInput) {
  Result r = run("expand di.sense --rule prolonged --delays 0,2 -o n.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("a sensor bound must be at least 1"), std::string::npos) << r.err;
  r = run("expand di.sense --rule information --delays 1,-1 -o n.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("an actuator bound at least 0"), std::string::npos) << r.err;
  // An actuator delay of 0 is the information rule's (the action acts in the period it is
  // sent); the prolonged family holds the applied action in a slot and says so.
  for (const char* rule : {"prolonged", "time_varying"}) {
    r = run(std::string("expand di.sense --rule ") + rule + " --sc 1 --ca 0 -o n.sense");
    EXPECT_EQ(r.code, 1) << rule;
    EXPECT_NE(r.err.find("needs actuator delays of at least 1"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("rule 'information' models --ca 0"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "n.sense"));
  r = run("expand di.sense --rule time_varying --delays 3:2,1 -o n.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("minimum exceeds its maximum"), std::string::npos) << r.err;
  r = run("expand di.sense --rule prolonged --delays 1:2,1 -o n.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("time_varying"), std::string::npos) << r.err;
  r = run("expand di.sense --rule teleport --delays 2,2 -o n.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown rule plugin 'teleport'"), std::string::npos) << r.err;
  r = run("expand di.sense --rule prolonged --rule-option speed=3 --delays 2,2 -o n.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown option 'speed'"), std::string::npos) << r.err;
  r = run("expand di.sense --rule prolonged --delays 2,2 --initial-input 2.0 -o n.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("not on the grid"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "n.sense"));
  // An NCS file where a plant file is expected.
  ASSERT_EQ(run("expand di.sense --rule prolonged --delays 2,2 -o ncs.sense").code, 0);
  r = run("expand ncs.sense --rule prolonged --delays 2,2 -o n.sense");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("expected a plant model (kind plant), got a file of kind ncs"), std::string::npos) << r.err;
}

}  // namespace

// Disturbances end to end: the double integrator with a sound growth bound and a bounded
// additive disturbance (examples/di-disturbed.toml), under rule information, holds in 1,000
// runs with the disturbance drawn uniformly and 1,000 at the bound's corners. SENSE's model of
// the same plant (r' = 0, examples/di.toml) wins from more states, and from some of them its
// controller fails even without a disturbance; the sound model does not claim them.
TEST_F(Cli, TheDisturbedDoubleIntegratorHoldsWhereItsSoundModelSaysSo) {
  const Result r = run("-q run '" SENSE_EXAMPLES_DIR "/di-disturbed.toml' -o dd");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const std::string mode : {"uniform", "extreme"}) {
    const Result sim = run("simulate dd/controller.sense -o s --runs 1000 --disturbance " + mode + " --json");
    ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
    const nlohmann::json j = nlohmann::json::parse(sim.out);
    EXPECT_EQ(j["violations"], 0) << mode;
    EXPECT_EQ(j["disturbance"]["mode"], mode);
    EXPECT_EQ(j["disturbance"]["bound"], nlohmann::json::parse("[0.02, 0.05]"));
  }
  // SENSE's r' = 0.
  ASSERT_EQ(run("-q abstract '" SENSE_EXAMPLES_DIR "/di.toml' -o p0.sense").code, 0);
  ASSERT_EQ(run("-q expand p0.sense --rule information --sc 2 --ca 2 --initial-input 0 -o i0.sense").code, 0);
  ASSERT_EQ(run("-q synthesize i0.sense --spec reach --target target -o c0.sense").code, 0);
  const Result unsound = run("simulate c0.sense --problem '" SENSE_EXAMPLES_DIR
                             "/di.toml' --initial 1.2,0.9 -o u --runs 200 --disturbance none --json");
  EXPECT_EQ(unsound.code, 1) << unsound.out << unsound.err;
  EXPECT_GT(nlohmann::json::parse(unsound.out)["violations"].get<int>(), 100) << unsound.out;
  const Result claimed = run("simulate dd/controller.sense --initial 1.2,0.9 -o c --runs 1");
  EXPECT_EQ(claimed.code, 1);
  EXPECT_NE(claimed.err.find("outside the controller's domain"), std::string::npos) << claimed.err;
  // A disturbance needs a bound.
  const Result unbounded =
      run("simulate c0.sense --problem '" SENSE_EXAMPLES_DIR "/di.toml' --initial 2,2.4 -o n --disturbance extreme");
  EXPECT_EQ(unbounded.code, 2);
  EXPECT_NE(unbounded.err.find("the problem bounds no disturbance"), std::string::npos) << unbounded.err;
}

// Rule information with time-varying delays: robot16, sensor delays 1..2 and actuator delays
// 1..2 periods; the controller waits for each measurement to be one period old and covers
// which of the two due actions the actuator applies. 1,000 runs with delays drawn within the
// bounds and 200 at the bounds: no violation, and its belief never contradicts the model.
TEST_F(Cli, InformationControllersHoldUnderTimeVaryingDelays) {
  ASSERT_EQ(run("-q abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense").code, 0);
  const Result e =
      run("-q expand plant.sense --rule information --sc 1:2 --ca 1:2 --initial-input 1,1 "
          "--rule-option order=interleaved -o tv.sense");
  ASSERT_EQ(e.code, 0) << e.err;
  const Result s =
      run("synthesize tv.sense --spec generalized_recurrence --target T1 --target T2 --initial-state 0,10 "
          "-o c.sense --json");
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_NE(s.out.find("\"initial_winning\": true"), std::string::npos) << s.out;
  EXPECT_EQ(s.err.find("cannot observe"), std::string::npos) << s.err;  // no hidden state to warn of
  for (const std::string delays : {"uniform --runs 1000", "max --runs 200"}) {
    const Result sim = run("simulate c.sense --initial 0,10 -o sim --json --delays " + delays);
    ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
    const nlohmann::json j = nlohmann::json::parse(sim.out);
    EXPECT_EQ(j["violations"], 0) << delays;
    EXPECT_EQ(j["reconstruction_mismatches"], 0) << delays;
  }
}

// The actuator tracked (rule information, applied = tracked or acks) where the controller's
// measurement ages vary: robot16 reaching T1 behind actuator delays 1..2 (newest wins), with up
// to one measurement lost in a row (sc_losses = 1), also behind a constant delay with up to one
// lost action in a row (the hold counter), and acting on the freshest measurement behind sensor
// delays 1..2 (tracked, and with acknowledgements). Each controller wins from (0,10), more states than applied = any's where the
// delays vary, verifies, and holds in 200 runs with 30 % of the packets lost (where the model
// allows it) and the delays drawn within the bounds; losing more measurements in a row than the
// model allows is caught.
TEST_F(Cli, InformationControllersTrackTheActuatorBehindALossySensor) {
  ASSERT_EQ(run("-q abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense").code, 0);
  auto winning = [&](const std::string& options, const std::string& name) -> long long {
    const Result e =
        run("-q expand plant.sense --rule information " + options + " --initial-input 1,1 -o " + name + ".sense");
    EXPECT_EQ(e.code, 0) << e.err;
    const Result s = run("synthesize " + name + ".sense --spec reach --target T1 --initial-state 0,10 -o " + name +
                         "-c.sense --json");
    EXPECT_EQ(s.code, 0) << s.err;
    if (s.code != 0) return -1;
    const nlohmann::json j = nlohmann::json::parse(s.out);
    EXPECT_TRUE(j["initial_winning"].get<bool>()) << options;
    EXPECT_EQ(s.err.find("cannot observe"), std::string::npos) << s.err;
    const Result v = run("verify " + name + "-c.sense " + name + ".sense --json");
    EXPECT_EQ(v.code, 0) << options << v.out << v.err;
    const Result sim = run("simulate " + name + "-c.sense --initial 0,10 -o " + name +
                           "-sim --runs 200 --dropouts 0.3 --delays uniform --json");
    EXPECT_EQ(sim.code, 0) << options << sim.out << sim.err;
    if (sim.code == 0) {
      const nlohmann::json r = nlohmann::json::parse(sim.out);
      EXPECT_EQ(r["violations"], 0) << options;
      EXPECT_EQ(r["reconstruction_mismatches"], 0) << options;
      if (options.find("sc_losses") != std::string::npos)
        EXPECT_GT(r["lost_packets"]["sensor"].get<int>(), 300) << options;
    }
    return j["winning_states"].get<long long>();
  };
  const std::string lossy = "--rule-option sc_losses=1 --sc 1 ";
  const long long any = winning(lossy + "--ca 1:2", "any");
  EXPECT_GT(winning(lossy + "--ca 1:2 --rule-option applied=tracked", "tracked"), any);
  EXPECT_GT(winning(lossy + "--ca 1:2 --rule-option acks=true", "acks"), any);
  winning(lossy + "--ca 1 --rule-option applied=tracked --rule-option ca_losses=1", "holds");
  // Lost actions behind a window of actuator delays: h is the set of ages the applied one may have.
  const std::string window_losses = "--sc 1 --ca 1:2 --rule-option ca_losses=1 ";
  EXPECT_GT(winning(window_losses + "--rule-option applied=tracked", "window-losses"),
            winning(window_losses, "window-losses-any"));
  // The freshest measurement: the acknowledgement comes with the packet the controller acts on,
  // whatever its age (a model that expected another input would show as contradictions).
  const std::string freshest = "--rule-option measurement=freshest --sc 1:2 --ca 1:2 ";
  const long long fresh_any = winning(freshest, "fresh-any");
  EXPECT_GT(winning(freshest + "--rule-option applied=tracked", "fresh-tracked"), fresh_any);
  EXPECT_GT(winning(freshest + "--rule-option acks=true", "fresh-acks"), fresh_any);
  const Result beyond =
      run("simulate tracked-c.sense --initial 0,10 -o beyond --runs 50 --dropouts 0.8 --loss-bound 3,0 --json");
  EXPECT_EQ(beyond.code, 1) << beyond.out;
  EXPECT_GT(nlohmann::json::parse(beyond.out)["violations"].get<int>(), 0);
}

// The disturbed DC-DC converter (examples/dcdc-disturbed.toml): time-varying sensor delays
// 1..3, a disturbance in the growth bound, rule information, safety. Its controller holds in
// 200 runs with the disturbance drawn uniformly and 200 at the bound's corners.
TEST_F(Cli, TheDisturbedDcDcConverterStaysSafe) {
  const Result r = run("-q run '" SENSE_EXAMPLES_DIR "/dcdc-disturbed.toml' -o dc");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const std::string mode : {"uniform", "extreme"}) {
    const Result sim =
        run("simulate dc/controller.sense -o s --runs 200 --steps 100 --disturbance " + mode + " --json");
    ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
    const nlohmann::json j = nlohmann::json::parse(sim.out);
    EXPECT_EQ(j["violations"], 0) << mode;
    EXPECT_EQ(j["steps"], 200 * 100) << mode;
  }
}

// Regression (issue 19, finding 3): BuDDy running out of memory mid-synthesis (the robot with
// delays (4,4) under a 120 MB address-space limit) crashed with SIGSEGV, the error hook resetting
// caches that the failed resize had left invalid. Now: one line, exit 1, no output file.
TEST_F(Cli, RunningOutOfMemoryInSynthesisIsOneLineAndExitOne) {
  if (SENSE_UNDER_ASAN) GTEST_SKIP() << "ulimit -v and AddressSanitizer's shadow memory do not mix";
  ASSERT_EQ(run("-q abstract '" SENSE_EXAMPLES_DIR "/robot.toml' -o plant.sense").code, 0);
  ASSERT_EQ(run("-q expand plant.sense --rule prolonged --sc 4 --ca 4 --initial-input 1,1 -o ncs.sense").code, 0);
  const std::string cmd = "cd '" + dir.string() +
      "' && ulimit -v 120000 && '" SENSE_ENGINE_EXE
      "' synthesize ncs.sense --spec generalized_recurrence --target T1 --target T2 -o c.sense "
      ">stdout.txt 2>stderr.txt";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << "killed by a signal: " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = read(dir / "stderr.txt");
  EXPECT_NE(err.find("ut of memory"), std::string::npos) << err;  // mid-synthesis here; at start-up elsewhere
  EXPECT_FALSE(fs::exists(dir / "c.sense"));
}

// Regression (issue 19, finding 10): the memory estimate read MemAvailable only, so under
// `ulimit -v` the abstraction started and died later. It honours the address-space limit (and
// a cgroup's memory.max): refused up front with the estimate.
TEST_F(Cli, TheMemoryEstimateHonoursTheAddressSpaceLimit) {
  if (SENSE_UNDER_ASAN) GTEST_SKIP() << "ulimit -v and AddressSanitizer's shadow memory do not mix";
  const std::string cmd = "cd '" + dir.string() +
      "' && ulimit -v 150000 && '" SENSE_ENGINE_EXE "' abstract '" SENSE_EXAMPLES_DIR
      "/vehi.toml' -o v.sense >stdout.txt 2>stderr.txt";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = read(dir / "stderr.txt");
  EXPECT_NE(err.find("of memory is available"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "v.sense"));
}

// Regression (issue 19, finding 9): a write error on standard output (`dump ... > /dev/full`, a
// `--json` summary into a full disk) exited 0 with the output truncated. Now one line and exit 1.
TEST_F(Cli, AWriteErrorOnStandardOutputIsAnError) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this machine";
  ASSERT_EQ(run("-q abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense").code, 0);
  for (const std::string args : {"dump plant.sense", "plugins --json", "plugins"}) {
    const std::string cmd = "cd '" + dir.string() + "' && '" SENSE_ENGINE_EXE "' " + args + " >/dev/full 2>stderr.txt";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << args;
    EXPECT_EQ(WEXITSTATUS(status), 1) << args;
    const std::string err = read(dir / "stderr.txt");
    EXPECT_NE(err.find("cannot write to standard output"), std::string::npos) << args << ": " << err;
  }
}

// Regression (issue 19, finding 6): `simulate -o FILE` (and codegen's and run's folders) where a
// regular file stands was an internal error (exit 3, a filesystem exception). Now one line, exit 1.
TEST_F(Cli, AnOutputFolderWhereAFileStandsIsOneLine) {
  ASSERT_EQ(run("-q run '" SENSE_EXAMPLES_DIR "/robot-information.toml' -o ri").code, 0);
  std::ofstream(dir / "taken") << "keep me";
  for (const std::string args :
       {"simulate ri/controller.sense --runs 2 -o taken", "codegen ri/controller.sense --backend c -o taken",
        "run '" SENSE_EXAMPLES_DIR "/robot-information.toml' -o taken"}) {
    const Result r = run("-q " + args);
    EXPECT_EQ(r.code, 1) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("taken"), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << args << "\n" << r.err;
  }
  EXPECT_EQ(read(dir / "taken"), "keep me");
}

// Regression (issue 19, findings 1, 2 and 5): a negative count wrapped to 2^64 - n (`simulate
// --runs -3` ran forever; the error echoed 18446744073709551615); `-o` replaced a FIFO (and, as
// root, /dev/null) with a regular file; a problem named "../x" wrote outside out/.
TEST_F(Cli, NegativeCountsDevicesAndEscapingNamesAreRefused) {
  ASSERT_EQ(run("-q abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense").code, 0);
  for (const std::string args :
       {"simulate plant.sense --runs -3 -o s", "simulate plant.sense --steps -1 -o s", "explore plant.sense --limit -1",
        "abstract x.toml --threads -1 -o p.sense", "--bdd-nodes -5 plugins", "codegen plant.sense --vectors -1 -o g"}) {
    const Result r = run(args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("expected a whole number >= 0, not '-"), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(r.err.find("18446744073709551"), std::string::npos) << r.err;
  }
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0644), 0);
  const Result fifo = run("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o fifo");
  EXPECT_EQ(fifo.code, 1);
  EXPECT_NE(fifo.err.find("it is a FIFO; only a regular file is replaced"), std::string::npos) << fifo.err;
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(dir / "fifo")));
  std::string problem = read(fs::path(SENSE_EXAMPLES_DIR) / "robot16.toml");
  problem.replace(problem.find("name = \"robot16\""), std::string("name = \"robot16\"").size(),
                  "name = \"../escaped\"");
  std::ofstream(dir / "escape.toml") << problem;
  const Result escape = run("run escape.toml");
  EXPECT_EQ(escape.code, 1);
  EXPECT_NE(escape.err.find("name: '../escaped' is not a plain file name"), std::string::npos) << escape.err;
  EXPECT_FALSE(fs::exists(dir.parent_path() / "escaped"));
}

// Regression (issue 19, finding 12): `run` exited 0 when the initial state is not winning, so a
// script could not tell. Now exit 4, with the controller written; 0 when it wins.
TEST_F(Cli, RunSaysWhenTheInitialStateIsNotWinning) {
  std::string problem = read(fs::path(SENSE_EXAMPLES_DIR) / "di-disturbed.toml");
  const std::string winning = "state = [2.0, 2.4]";
  problem.replace(problem.find(winning), winning.size(), "state = [1.2, 0.9]");
  std::ofstream(dir / "losing.toml") << problem;
  const Result r = run("run losing.toml -o losing --json");
  EXPECT_EQ(r.code, 4) << r.out << r.err;
  EXPECT_NE(r.err.find("cannot be enforced from the problem's initial state"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(dir / "losing" / "controller.sense"));
  EXPECT_EQ(run("-q run '" SENSE_EXAMPLES_DIR "/di-disturbed.toml' -o winning").code, 0);
}

// SCOTS's DC-DC converter in its delay-free loop (rule information at (1,0)): 801 x 800 cells,
// a picture no terminal shows. The summary names the picture's files instead of printing it;
// the robot's 64 x 64 picture is still printed (README's quick start).
TEST_F(Cli, RunPrintsOnlyAPictureThatFitsATerminal) {
  std::string problem = read(fs::path(SENSE_EXAMPLES_DIR) / "scots-dcdc.toml");
  const std::string after = "nint = 5\n";
  problem.replace(problem.find(after), after.size(),
                  after + "delays = [1, 0]\nrule = \"information\"\nspec = { name = \"safety\", safe = \"S\" }\n");
  std::ofstream(dir / "zdc.toml") << problem;
  const Result r = run("run zdc.toml -o zdc");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_LT(r.out.size(), 4000u) << "the picture was printed";
  EXPECT_NE(r.out.find("The coverage picture (801 columns, 800 lines) is in"), std::string::npos) << r.out;
  EXPECT_NE(read(dir / "zdc" / "coverage.txt").find("601548 of 640800 free cells winning"), std::string::npos);
  const Result robot = run("run '" SENSE_EXAMPLES_DIR "/robot.toml' -o robot");
  ASSERT_EQ(robot.code, 0) << robot.err;
  EXPECT_EQ(robot.out.find("The coverage picture"), std::string::npos) << robot.out;
  EXPECT_NE(robot.out.find("free cells winning"), std::string::npos) << robot.out;
}

namespace {

std::map<std::string, std::string> folder_files(const fs::path& folder) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(folder))
    if (e.is_regular_file()) files[fs::relative(e.path(), folder).string()] = read(e.path());
  return files;
}

std::vector<fs::path> stages_beside(const fs::path& folder) {
  std::vector<fs::path> stages;
  for (const auto& e : fs::directory_iterator(folder.parent_path()))
    if (e.path().filename().string().starts_with("." + folder.filename().string() + ".stage-"))
      stages.push_back(e.path());
  return stages;
}

}  // namespace

// Regression (issue 19, finding 7): two runs into one folder left plant and model of one and the
// controller of the other, and so did `kill -9` during a run. Now a run writes into a stage
// beside the folder and swaps it in whole at the end; a second run is refused while the folder
// is locked; a killed run leaves the last complete folder, and the next run clears its stage.
TEST_F(Cli, RunFoldersAreNeverMixed) {
  std::string problem = read(fs::path(SENSE_EXAMPLES_DIR) / "robot.toml");
  problem.replace(problem.find("delays = [2, 2]"), std::string("delays = [2, 2]").size(), "delays = [3, 3]");
  std::ofstream(dir / "robot33.toml") << problem;
  ASSERT_EQ(run("-q run robot33.toml -o out").code, 4);  // complete; its initial state loses with delays (3,3)
  fs::create_directories(dir / "out" / "simulation");
  std::ofstream(dir / "out" / "simulation" / "trace.csv") << "a user's file\n";
  std::ofstream(dir / "out" / "notes.txt") << "kept\n";
  const auto before = folder_files(dir / "out");
  ASSERT_EQ(before.size(), 7u);

  {  // a second writer holds the folder
    const int fd = ::open((dir / "out").c_str(), O_RDONLY | O_DIRECTORY);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX), 0);
    const Result locked = run("-q run robot33.toml -o out");
    ::close(fd);
    EXPECT_EQ(locked.code, 1) << locked.err;
    EXPECT_NE(locked.err.find("'out' is being written by another run"), std::string::npos) << locked.err;
    EXPECT_EQ(folder_files(dir / "out"), before);
  }

  {  // kill -9 once the model is staged, before the controller
    const std::string cmd = "cd '" + dir.string() +
        "' && { '" SENSE_ENGINE_EXE "' -q run robot33.toml -o out >/dev/null 2>&1 & echo $! > pid; }";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    const pid_t pid = std::stoi(read(dir / "pid"));
    bool staged = false;
    for (int i = 0; i < 60000 && !staged; ++i) {
      for (const fs::path& s : stages_beside(dir / "out")) staged = staged || fs::exists(s / "ncs.sense");
      if (!staged) ::usleep(1000);
    }
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);  // not our child: reaped by the shell's parent, so just wait for it to go
    for (int i = 0; i < 1000 && ::kill(pid, 0) == 0; ++i) ::usleep(1000);
    ASSERT_TRUE(staged) << "the run ended before its model was staged";
    EXPECT_EQ(folder_files(dir / "out"), before);  // the last complete run, untouched
    EXPECT_EQ(stages_beside(dir / "out").size(), 1u);
  }

  // A run with fewer stages replaces the folder whole: no model or controller of the run before.
  ASSERT_EQ(run("-q run '" SENSE_EXAMPLES_DIR "/robot16.toml' -o out").code, 0);
  const auto after = folder_files(dir / "out");
  EXPECT_EQ(after.count("plant.sense"), 1u);
  EXPECT_EQ(after.count("ncs.sense"), 0u);
  EXPECT_EQ(after.count("controller.sense"), 0u);
  EXPECT_EQ(after.count("coverage.svg"), 0u);
  EXPECT_EQ(after.at("notes.txt"), "kept\n");
  EXPECT_EQ(after.at("simulation/trace.csv"), "a user's file\n");
  EXPECT_TRUE(stages_beside(dir / "out").empty());
}

// Regression (issue 19, finding 8): `--delays 30,30` on an 8 x 8 robot took 1 GB and never ended,
// `time_varying 1:40` likewise, and `dump /dev/zero` read for ever. Now the model is refused at
// once with its estimate, and a device is read no further than a sense header or 16 MiB of TOML.
// (Since the sent actions' bits are no longer interleaved, the 8 x 8 robot's (30, 30) model is
// 4,196 nodes; a 10 x 10 grid's 30 interleaved state slots are what cannot be built.)
TEST_F(Cli, HopelessDelaysAndEndlessInputsAreRefusedAtOnce) {
  std::ofstream(dir / "r8.toml") << "name = \"r10\"\ntau = 1.0\n[states]\nlb = [0, 0]\nub = [9, 9]\neta = [1, 1]\n"
                                    "[inputs]\nlb = [-1, -1]\nub = [1, 1]\neta = [1, 1]\n[plant]\nplugin = \"robot\"\n";
  ASSERT_EQ(run("-q abstract r8.toml -o r8.sense").code, 0);
  for (const std::string delays : {"--rule prolonged --sc 30 --ca 30", "--rule time_varying --sc 1:40 --ca 1:2"}) {
    const Result r = run("expand r8.sense " + delays + " --initial-input 0,0 -o n.sense");
    EXPECT_EQ(r.code, 1) << delays << "\n" << r.err;
    EXPECT_NE(r.err.find("valid codes alone take about"), std::string::npos) << delays << "\n" << r.err;
    EXPECT_NE(r.err.find("of memory is available"), std::string::npos) << delays << "\n" << r.err;
    EXPECT_FALSE(fs::exists(dir / "n.sense"));
  }
  if (!fs::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero on this machine";
  const Result dump = run("dump /dev/zero");
  EXPECT_EQ(dump.code, 1);
  EXPECT_NE(dump.err.find("is not a sense file"), std::string::npos) << dump.err;
  const Result problem = run("abstract /dev/zero -o p.sense");
  EXPECT_EQ(problem.code, 1);
  EXPECT_NE(problem.err.find("is larger than 16 MiB: not a problem file"), std::string::npos) << problem.err;
  // A sense file through a FIFO is still read (the header says how much).
  ASSERT_EQ(::mkfifo((dir / "pipe").c_str(), 0644), 0);
  const std::string cmd = "cd '" + dir.string() +
      "' && { cat r8.sense > pipe & '" SENSE_ENGINE_EXE "' dump pipe > piped.txt 2>&1; }";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << read(dir / "piped.txt");
  EXPECT_NE(read(dir / "piped.txt").find("plant"), std::string::npos) << read(dir / "piped.txt");
}

// Regression (issue 19, finding 10): a constant named like a state variable shadowed it without a
// word; `explore --inputs 0.5,1` snapped to the grid while `--state` refused; a spec typo or a
// target outside the grid was reported only after the abstraction and expansion had run (and left
// an empty output folder); `simulate --model` naming a missing file must be an error, not ignored.
TEST_F(Cli, MistakesInProblemsAndOptionsAreReportedBeforeAnyWork) {
  const std::string robot = read(fs::path(SENSE_EXAMPLES_DIR) / "robot.toml");
  auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string text = robot;
    text.replace(text.find(from), from.size(), to);
    std::ofstream(dir / name) << text;
  };
  variant("spec-typo.toml", "name = \"generalized_recurrence\"", "name = \"generalised_recurrence\"");
  variant("rule-typo.toml", "name = \"prolonged\"", "name = \"prolonge\"");
  variant("option-typo.toml", "order = \"interleaved\"", "ordre = \"interleaved\"");
  variant("far-target.toml", "box = [[45, 55], [5, 15]]", "box = [[100, 110], [100, 110]]");
  variant("empty-where.toml", "box = [[45, 55], [5, 15]]", "box = [[45, 55], [5, 15]]\nwhere = \"x0 > 60\"");
  const std::pair<const char*, const char*> cases[] = {
      {"spec-typo.toml", "unknown spec plugin 'generalised_recurrence'"},
      {"rule-typo.toml", "unknown rule plugin 'prolonge'"},
      {"option-typo.toml", "ordre"},
      {"far-target.toml", "target 'T2' holds no cell of the state grid"},
      {"empty-where.toml", "target 'T2' holds no cell of the state grid (no cell of its boxes meets its 'where')"}};
  for (const auto& [file, message] : cases) {
    const Result r = run(std::string("run ") + file + " -o out");
    EXPECT_EQ(r.code, 1) << file << "\n" << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << file << "\n" << r.err;
    EXPECT_EQ(r.err.find("abstract ..."), std::string::npos) << file << ": a stage ran\n" << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << file;
  }

  const std::string di = read(fs::path(SENSE_EXAMPLES_DIR) / "di.toml");
  std::string expression = di;
  expression.replace(expression.find("plugin = \"di\""), std::string("plugin = \"di\"").size(),
                     "dynamics = [\"x1\", \"u0\"]\nconstants = { x0 = 0.5 }");
  expression.replace(expression.find("options = { growth = \"none\" }"),
                     std::string("options = { growth = \"none\" }").size(), "");
  std::ofstream(dir / "shadow.toml") << expression;
  const Result shadow = run("abstract shadow.toml -o p.sense");
  EXPECT_EQ(shadow.code, 1) << shadow.err;
  EXPECT_NE(shadow.err.find("plant.constants.x0: is the name of a variable"), std::string::npos) << shadow.err;

  ASSERT_EQ(run("-q run '" SENSE_EXAMPLES_DIR "/robot.toml' -o r").code, 0);
  const Result snapped = run("explore r/ncs.sense --state 10,10/q/1,1/1,1 --inputs 0.5,1");
  EXPECT_EQ(snapped.code, 1) << snapped.err;
  EXPECT_NE(snapped.err.find("action (0.5, 1) is not a grid point (nearest: (1, 1))"), std::string::npos)
      << snapped.err;
  const Result model = run("simulate r/controller.sense --model missing.sense --runs 2 -o s");
  EXPECT_EQ(model.code, 1) << model.err;
  EXPECT_NE(model.err.find("'missing.sense' does not exist"), std::string::npos) << model.err;
}

// explore --states: a batch answers as --state does, line by line; a bad line is named before any answer.
TEST_F(Cli, ExploreAnswersABatchOfStates) {
  ASSERT_EQ(run("-q run '" SENSE_EXAMPLES_DIR "/robot.toml' -o r").code, 0);
  std::ofstream(dir / "states.txt") << "# x1/x2/u1/u2\n10,10/q/1,1/1,1\n\n 11,10/10,10/1,0/1,1  # a comment\n";
  const Result batch = run("--json explore r/controller.sense --states states.txt --mode 1");
  ASSERT_EQ(batch.code, 0) << batch.err;
  const nlohmann::json all = nlohmann::json::parse(batch.out);
  ASSERT_EQ(all.size(), 2U);
  for (const auto& [i, state] :
       std::vector<std::pair<int, std::string>>{{0, "10,10/q/1,1/1,1"}, {1, "11,10/10,10/1,0/1,1"}}) {
    const Result one = run("--json explore r/controller.sense --mode 1 --state " + state);
    ASSERT_EQ(one.code, 0) << one.err;
    EXPECT_EQ(all[static_cast<std::size_t>(i)], nlohmann::json::parse(one.out)) << state;
  }
  std::ofstream(dir / "bad.txt") << "10,10/q/1,1/1,1\n10.5,10/q/1,1/1,1\n";
  const Result bad = run("explore r/controller.sense --states bad.txt");
  EXPECT_EQ(bad.code, 1) << bad.err;
  EXPECT_NE(bad.err.find("--states bad.txt, line 2:"), std::string::npos) << bad.err;
  EXPECT_TRUE(bad.out.empty()) << bad.out;
  EXPECT_EQ(run("explore r/controller.sense").code, 2);
  EXPECT_EQ(run("explore r/controller.sense --state 10,10/q/1,1/1,1 --states bad.txt").code, 2);
}

// Regression (issue 19, finding 13): the pictures' legends named the second target's colour
// "#ff7f0e" and the vertical axis label was clipped ("axis 1)"); `verify --help` claimed the
// monolithic relation; `dump` printed 0.6000000000000001; `--dropouts` could not be set per
// channel; FSM names had underscores where the format asks for alphanumerics (checked by the
// FSM parser of the unit tests).
TEST_F(Cli, FirstTimeUsersTrippedOverNone) {
  ASSERT_EQ(run("-q run '" SENSE_EXAMPLES_DIR "/robot.toml' -o r").code, 0);
  ASSERT_EQ(run("-q simulate r/controller.sense --runs 2 --initial 10,10 -o sim").code, 0);
  for (const fs::path& svg : {dir / "r" / "coverage.svg", dir / "sim" / "run.svg"}) {
    const std::string text = read(svg);
    EXPECT_NE(text.find("blue: T1  orange: T2"), std::string::npos) << svg;
    EXPECT_EQ(text.find("#ff7f0e: T2"), std::string::npos) << svg;
    EXPECT_NE(text.find("transform=\"rotate(-90 12 "), std::string::npos) << svg;
    EXPECT_EQ(text.find("(axis 1)"), std::string::npos) << svg;  // beside the top value, it was clipped
  }
  const Result help = run("verify --help");
  EXPECT_NE(help.out.find("partitioned relation"), std::string::npos) << help.out;
  EXPECT_EQ(help.out.find("monolithic relation"), std::string::npos) << help.out;

  ASSERT_EQ(run("-q abstract '" SENSE_EXAMPLES_DIR "/di.toml' -o di.sense").code, 0);
  const Result dump = run("dump di.sense");
  EXPECT_EQ(dump.out.find("0.6000000000000001"), std::string::npos) << dump.out;
  EXPECT_NE(dump.out.find("0.6"), std::string::npos) << dump.out;

  const Result lossy =
      run("simulate r/controller.sense --runs 5 --steps 40 --loss-bound 1,1 --dropouts 0.5,0 -o d --json");
  const nlohmann::json j = nlohmann::json::parse(lossy.out);
  EXPECT_GT(j["lost_packets"]["sensor"].get<int>(), 0) << lossy.out;
  EXPECT_EQ(j["lost_packets"]["actuator"].get<int>(), 0) << lossy.out;
  EXPECT_EQ(j["dropouts"]["sensor"].get<double>(), 0.5);
  EXPECT_EQ(run("simulate r/controller.sense --dropouts 0.5,0,1 -o d").code, 2);
  EXPECT_EQ(run("simulate r/controller.sense --dropouts 1.5 -o d").code, 2);
}
