// End-to-end tests of `sense-engine export`: golden files of the robot16 (2,2)
// model's reachable part in all four formats, files read back by the test-side
// parsers, closed loops, and every bad-input path.
#include "cli_fixture.hpp"

#include "../unit/graph_parsers.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <set>
#include <string>

namespace {

using nlohmann::json;

constexpr const char* start = "10,10/q/1,1/1,1";  // the initial state: x0 = (10, 10), channels empty, u0 = (1, 1)

class CliExport : public Cli {
 protected:
  void SetUp() override {
    Cli::SetUp();
    expand_robot16("1,1", "10,10");
  }
  json run_json(const std::string& args) const {
    const Result r = run(args + " --json");
    EXPECT_EQ(r.code, 0) << args << "\n" << r.err;
    return r.code == 0 ? json::parse(r.out) : json();
  }
  std::set<std::string> entries() const {
    std::set<std::string> out;
    for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
    return out;
  }
};

TEST_F(CliExport, GoldenFilesOfTheRobotsReachablePart) {
  for (const char* format : {"fsm", "dot", "graphml"}) {
    const json j = run_json(std::string("export ncs.sense --format ") + format + " -o part." + format +
                            " --reachable-from " + start + " --depth 2");
    EXPECT_EQ(j["states"], 11);
    EXPECT_EQ(j["transitions"], 10);
    expect_golden(std::string("export-robot16-22.") + format, read(dir / ("part." + std::string(format))));
  }
  const json j =
      run_json(std::string("export ncs.sense --format csv -o part --reachable-from ") + start + " --depth 2");
  EXPECT_EQ(j["format"], "csv");
  EXPECT_EQ(j["initial"], start);
  expect_golden("export-robot16-22-nodes.csv", read(dir / "part/nodes.csv"));
  expect_golden("export-robot16-22-edges.csv", read(dir / "part/edges.csv"));
}

// The whole plant: as many states and transitions as abstract reports, in every format.
TEST_F(CliExport, WholePlantMatchesTheAbstraction) {
  const json a = run_json("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense");
  const std::size_t states = a["states"].get<std::size_t>();  // the state set (obstacles removed)
  const std::size_t transitions = a["transitions"].get<std::size_t>();
  for (const char* format : {"fsm", "csv", "dot", "graphml"}) {
    SCOPED_TRACE(format);
    const json j = run_json(std::string("export plant.sense -f ") + format + " -o plant-graph");
    EXPECT_EQ(j["states"], states);
    EXPECT_EQ(j["transitions"], transitions);
    EXPECT_EQ(j["kind"], "plant");
    sense::test::ParsedGraph g;
    const std::string f = format;
    if (f == "fsm") g = sense::test::parse_fsm(read(dir / "plant-graph"));
    if (f == "csv")
      g = sense::test::parse_csv(read(dir / "plant-graph/nodes.csv"), read(dir / "plant-graph/edges.csv"), 2);
    if (f == "dot") g = sense::test::parse_dot(read(dir / "plant-graph"));
    if (f == "graphml") g = sense::test::parse_graphml(read(dir / "plant-graph"));
    EXPECT_EQ(std::max(g.values.size(), g.attributes.size()), states);
    EXPECT_EQ(g.edges.size(), transitions);
    fs::remove_all(dir / "plant-graph");
  }
  // The target sets of the problem file are attributes (T1 is the box [12,13] x [12,13]).
  ASSERT_EQ(run("export plant.sense -f csv -o plant-graph").code, 0);
  const auto g = sense::test::parse_csv(read(dir / "plant-graph/nodes.csv"), read(dir / "plant-graph/edges.csv"), 2);
  std::size_t in_t1 = 0;
  for (const auto& a : g.attributes) in_t1 += a.at("in_T1") == "1";
  EXPECT_EQ(in_t1, 4u);
}

// A deterministic controller's closed loop from the initial state: one action per
// state, each the controller's (as explore lists it); --controlled gives the same graph.
TEST_F(CliExport, ClosedLoopOfADeterministicController) {
  ASSERT_EQ(run("synthesize ncs.sense --spec reach --target T1 -o c.sense").code, 0);
  ASSERT_EQ(run("determinize c.sense --policy first -o d.sense").code, 0);
  const json j = run_json(std::string("export d.sense -f fsm -o loop.fsm --reachable-from ") + start);
  EXPECT_EQ(j["kind"], "closed_loop");
  EXPECT_EQ(j["model"], "ncs.sense");
  const auto g = sense::test::parse_fsm(read(dir / "loop.fsm"));
  std::vector<int> out_degree(g.values.size(), 0);
  for (const auto& e : g.edges) ++out_degree.at(e.from);
  for (int d : out_degree) EXPECT_LE(d, 1);  // deterministic plant and controller
  EXPECT_GT(g.edges.size(), 5u);
  ASSERT_EQ(run(std::string("export d.sense -f dot -o loop.dot --reachable-from ") + start).code, 0);
  const auto dot = sense::test::parse_dot(read(dir / "loop.dot"));
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& e = dot.edges.at(i);
    const json x = run_json("explore d.sense --state " + dot.attributes.at(e.from).at("label"));
    ASSERT_EQ(x["actions"].size(), 1u);
    const std::string action = std::to_string(x["actions"][0][0].get<int>()) + "," +
        std::to_string(x["actions"][0][1].get<int>());
    EXPECT_EQ(e.label, action);
  }
  ASSERT_EQ(
      run(std::string("export ncs.sense --controlled d.sense -f fsm -o loop2.fsm --reachable-from ") + start).code, 0);
  EXPECT_EQ(read(dir / "loop2.fsm"), read(dir / "loop.fsm"));
}

// A two-mode controller (GF T1 and GF T2) with mode-product states: every edge
// follows explore's mode logic (the acting mode, its action, the successor's mode).
TEST_F(CliExport, ClosedLoopWithModes) {
  ASSERT_EQ(run("synthesize ncs.sense --spec generalized_recurrence --target T1 --target T2 -o c.sense").code, 0);
  ASSERT_EQ(run("determinize c.sense --policy first -o d.sense").code, 0);
  const json j = run_json(std::string("export d.sense -f csv -o loop --modes --reachable-from ") + start);
  EXPECT_EQ(j["modes"], 2);
  const auto g = sense::test::parse_csv(read(dir / "loop/nodes.csv"), read(dir / "loop/edges.csv"), 9);
  EXPECT_EQ(g.components.back(), "mode");
  EXPECT_EQ(g.attributes.at(0).at("label"), std::string(start) + " mode 0");
  std::set<std::string> modes;
  for (const auto& v : g.values) modes.insert(v.back());
  EXPECT_EQ(modes, (std::set<std::string>{"0", "1"}));  // the loop reaches T1 and switches
  std::vector<int> out_degree(g.values.size(), 0);
  for (const auto& e : g.edges) ++out_degree.at(e.from);
  for (int d : out_degree) EXPECT_LE(d, 1);
  // An edge out of each mode, checked against explore.
  for (const char* mode : {"0", "1"}) {
    for (const auto& e : g.edges) {
      if (g.values.at(e.from).back() != mode) continue;
      const std::string label = g.attributes.at(e.from).at("label");
      const std::string state = label.substr(0, label.find(' '));
      const json x = run_json("explore d.sense --state " + state + " --mode " + mode);
      ASSERT_EQ(x["actions"].size(), 1u);
      EXPECT_EQ(e.label,
                std::to_string(x["actions"][0][0].get<int>()) + "," + std::to_string(x["actions"][0][1].get<int>()));
      EXPECT_EQ(g.values.at(e.to).back(), std::to_string(x["acting_mode"].get<int>()));
      break;
    }
  }
  const Result r = run(std::string("export d.sense -f csv -o loop2 --modes --mode 2 --reachable-from ") + start);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--mode 2: the controller has 2 modes"), std::string::npos) << r.err;
}

TEST_F(CliExport, Help) {
  const Result r = run("export --help");
  EXPECT_EQ(r.code, 0);
  for (const char* word : {"fsm", "csv", "dot", "graphml", "--reachable-from", "--controlled", "--limit", "--force"}) {
    EXPECT_NE(r.out.find(word), std::string::npos) << word;
  }
}

TEST_F(CliExport, UnknownFormat) {
  const Result r = run("export plant.sense --format svg -o p.svg");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown export format 'svg' (known: fsm, csv, dot, graphml)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "p.svg"));
}

TEST_F(CliExport, OverTheLimitWithoutForce) {
  std::ofstream(dir / "p.dot") << "old";
  Result r = run("export plant.sense --format dot -o p.dot --limit 1000");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("the model has 1928 transitions, more than the limit of 1000"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--reachable-from"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(read(dir / "p.dot"), "old");  // nothing written
  // The NCS model is refused by its exact count, before anything is enumerated.
  r = run("export ncs.sense --format fsm -o n.fsm");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("more than the limit of 100000"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "n.fsm"));
  // A reachable part passing the limit.
  r = run(std::string("export ncs.sense --format fsm -o n.fsm --limit 50 --reachable-from ") + start);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("more than 50 states are reachable from 10,10/q/1,1/1,1"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "n.fsm"));
  EXPECT_EQ(run("export plant.sense --format dot -o p.dot --limit 1000 --force").code, 0);
  EXPECT_NE(read(dir / "p.dot"), "old");
}

TEST_F(CliExport, UnwritableOutput) {
  const std::set<std::string> before = entries();
  Result r = run("export plant.sense --format fsm -o missing/p.fsm");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.err;
  r = run("export plant.sense --format csv -o missing/graph");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.err;
  EXPECT_EQ(entries(), before);  // no temporary left behind
  // An existing directory where a file goes, an existing file where csv's directory goes: untouched.
  fs::create_directory(dir / "taken");
  std::ofstream(dir / "taken/keep.txt") << "keep";
  r = run("export plant.sense --format graphml -o taken");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("is a directory"), std::string::npos) << r.err;
  std::ofstream(dir / "file.txt") << "old";
  r = run("export plant.sense --format csv -o file.txt");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("this is a file"), std::string::npos) << r.err;
  EXPECT_EQ(read(dir / "file.txt"), "old");
  EXPECT_EQ(read(dir / "taken/keep.txt"), "keep");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "taken"), fs::directory_iterator()), 1);
  // A new csv directory appears complete: both files, nothing else.
  ASSERT_EQ(run("export plant.sense --format csv -o fresh").code, 0);
  EXPECT_TRUE(fs::exists(dir / "fresh/nodes.csv") && fs::exists(dir / "fresh/edges.csv"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "fresh"), fs::directory_iterator()), 2);
}

TEST_F(CliExport, StartStateNotInTheModel) {
  Result r = run("export plant.sense --format fsm -o p.fsm --reachable-from 4,4");  // inside the obstacle
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("the start state 4,4 is not a state of the model"), std::string::npos) << r.err;
  r = run("export ncs.sense --format fsm -o p.fsm --reachable-from 4,4/q/1,1/1,1");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("is not a state of the model"), std::string::npos) << r.err;
  r = run("export ncs.sense --format fsm -o p.fsm --reachable-from 10,10/1,1/1,1/1,1");  // not a coherent chain
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("is not a state of the model"), std::string::npos) << r.err;
  r = run("export plant.sense --format fsm -o p.fsm --reachable-from 4.5,4");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("not a grid value"), std::string::npos) << r.err;
  r = run("export plant.sense --format fsm -o p.fsm --reachable-from 1,2,3");
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(dir / "p.fsm"));
}

TEST_F(CliExport, OptionsThatDoNotFit) {
  Result r = run("export plant.sense --format fsm -o p.fsm --controlled ncs.sense");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--controlled applies a controller to an NCS model"), std::string::npos) << r.err;
  r = run("export ncs.sense --format fsm -o p.fsm --model ncs.sense");
  EXPECT_EQ(r.code, 2);
  r = run("export ncs.sense --format fsm -o p.fsm --modes");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--modes is for closed loops"), std::string::npos) << r.err;
  r = run("export ncs.sense --format fsm -o p.fsm --depth 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--depth needs --reachable-from"), std::string::npos) << r.err;
  r = run("export ncs.sense --format fsm -o p.fsm --controlled plant.sense --reachable-from 10,10/q/1,1/1,1");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("controller"), std::string::npos) << r.err;
}

}  // namespace
