// End-to-end tests of automaton specifications through the CLI: synthesize
// --spec ltl / automaton against the built-in specifications, verify,
// simulate and codegen of their controllers, the robot-sequence example from
// its problem file, and bad formulas and automata.
#include "cli_fixture.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <string>

namespace {

using nlohmann::json;

class CliAutomaton : public Cli {
 protected:
  void SetUp() override {
    Cli::SetUp();
    expand_robot16("0,1", "0,0");
  }
  json synthesize(const std::string& args, const std::string& output) const {
    const Result r = run("synthesize ncs.sense " + args + " -o " + output + " --json");
    EXPECT_EQ(r.code, 0) << args << "\n" << r.err;
    return r.code == 0 ? json::parse(r.out) : json();
  }
  void write(const std::string& name, const std::string& text) const { std::ofstream(dir / name) << text; }
};

// One-state automata (GF, FG) give exactly the built-in specifications' winning
// sets; G S and F T win from the same initial state as safety and reach. Every
// controller passes verify and 200 simulated runs.
TEST_F(CliAutomaton, FormulasWinWhereTheBuiltInSpecificationsWin) {
  const json gr = synthesize("--spec generalized_recurrence --target T1 --target T2", "gr.sense");
  const json gf = synthesize("--spec ltl --formula 'G F T1 & G F T2'", "gf.sense");
  EXPECT_EQ(gf["winning_states"], gr["winning_states"]);
  EXPECT_EQ(gf["automaton"]["states"], 1);
  EXPECT_EQ(gf["automaton"]["acceptance"], "Inf(0) & Inf(1)");
  const json persistence = synthesize("--spec persistence --target T1", "p.sense");
  const json fg = synthesize("--spec ltl --formula 'F G T1'", "fg.sense");
  EXPECT_EQ(fg["winning_states"], persistence["winning_states"]);
  const json reach = synthesize("--spec reach --target T2", "r.sense");
  const json f = synthesize("--spec ltl --formula 'F T2'", "f.sense");
  EXPECT_EQ(f["initial_winning"], reach["initial_winning"]);
  EXPECT_EQ(f["automaton"]["reading"], "Inf(0), carried by accepting sinks only: reach them");
  const json sequence = synthesize("--spec ltl --formula 'F (T1 & F (T2 & F T1))'", "seq.sense");
  EXPECT_EQ(sequence["automaton"]["propositions"], json::array({"T1", "T2"}));
  EXPECT_EQ(sequence["initial_winning"], true);
  // Büchi with a safety part: the rejecting sink is an avoid set of the product.
  const json avoiding = synthesize("--spec ltl --formula 'G F T1 & G !T2'", "avoid.sense");
  EXPECT_EQ(avoiding["automaton"]["states"], 2);
  // GF & FG: a parity game (priorities from the condition), a static controller.
  const json parity = synthesize("--spec ltl --formula 'G F T1 & F G !T2'", "parity.sense");
  EXPECT_EQ(parity["automaton"]["reading"], "Inf(0) & Fin(1): a parity game, priorities 0..3 (max even)");
  EXPECT_EQ(parity["modes"], 1);
  EXPECT_EQ(parity["initial_winning"], true);
  for (const char* file : {"gf.sense", "fg.sense", "f.sense", "seq.sense", "avoid.sense", "parity.sense"}) {
    const Result v = run(std::string("verify ") + file + " ncs.sense --json");
    ASSERT_EQ(v.code, 0) << file << "\n" << v.out << v.err;
    EXPECT_EQ(json::parse(v.out)["passed"], true) << file;
    const Result s = run(std::string("simulate ") + file +
                         " --problem '" SENSE_EXAMPLES_DIR
                         "/robot16.toml' --runs 200 --steps 400 --quiet --json -o sim");
    ASSERT_EQ(s.code, 0) << file << "\n" << s.err;
    EXPECT_EQ(json::parse(s.out)["violations"], 0) << file << "\n" << s.out;
  }
  // The controller file carries the formula, its automaton and how it was played.
  const Result explore = run("dump seq.sense --json");
  ASSERT_EQ(explore.code, 0) << explore.err;
  EXPECT_NE(explore.out.find("F (T1 & F (T2 & F T1))"), std::string::npos);
  EXPECT_NE(explore.out.find("HOA: v1"), std::string::npos);
}

// On the examples' models: GF T = recurrence, FG T = persistence, G S = safety (their winning
// sets: the one-state automata add nothing, G's sink never wins), F T wins where reach wins.
TEST_F(CliAutomaton, TheBuiltInShapesOnTheExamples) {
  for (const auto& example : {std::pair<std::string, std::string>{"robot", "T1"}, {"di", "target"}}) {
    // Named copies, not structured bindings: clang 14 cannot capture those in the lambda below.
    const std::string problem = example.first, target = example.second;
    ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/" + problem + ".toml' -o " + problem + "-plant.sense").code, 0);
    const Result e = run("expand " + problem + "-plant.sense --rule prolonged --delays 2,2 -o " + problem + ".sense");
    ASSERT_EQ(e.code, 0) << e.err;
    const auto winning = [&](const std::string& args) {
      const Result r = run("synthesize " + problem + ".sense " + args + " -o w.sense --json");
      EXPECT_EQ(r.code, 0) << problem << " " << args << "\n" << r.err;
      return r.code == 0 ? json::parse(r.out)["winning_states"] : json();
    };
    EXPECT_EQ(winning("--spec ltl --formula 'G F " + target + "'"), winning("--spec recurrence --target " + target))
        << problem;
    EXPECT_EQ(winning("--spec ltl --formula 'F G " + target + "'"), winning("--spec persistence --target " + target))
        << problem;
    EXPECT_EQ(winning("--spec ltl --formula 'G !" + target + "'"), winning("--spec safety --avoid " + target))
        << problem;
  }
}

// An HOA file of the same property gives the same controller's winning set.
TEST_F(CliAutomaton, AnHoaFileEqualsItsFormula) {
  write("gf.hoa", R"(HOA: v1
name: "GF T1 & GF T2"
States: 1
Start: 0
AP: 2 "T1" "T2"
acc-name: generalized-Buchi 2
Acceptance: 2 Inf(0) & Inf(1)
--BODY--
State: 0
[0 & 1] 0 {0 1}
[0 & !1] 0 {0}
[!0 & 1] 0 {1}
[!0 & !1] 0
--END--
)");
  const json hoa = synthesize("--spec automaton --hoa gf.hoa", "hoa.sense");
  const json ltl = synthesize("--spec ltl --formula 'G F T1 & G F T2'", "ltl.sense");
  EXPECT_EQ(hoa["winning_states"], ltl["winning_states"]);
  EXPECT_EQ(payload_bytes(dir / "hoa.sense"), payload_bytes(dir / "ltl.sense"));
  const Result v = run("verify hoa.sense ncs.sense");
  EXPECT_EQ(v.code, 0) << v.out << v.err;
  // The robot-sequence example's automaton against its formula, on this model.
  const json seq_hoa = synthesize("--spec automaton --hoa '" SENSE_EXAMPLES_DIR "/robot-sequence.hoa'", "sh.sense");
  const json seq_ltl = synthesize("--spec ltl --formula 'F (T1 & F (T2 & F T1))'", "sl.sense");
  EXPECT_EQ(seq_hoa["winning_states"], seq_ltl["winning_states"]);
  EXPECT_EQ(seq_hoa["initial_winning"], seq_ltl["initial_winning"]);
}

TEST_F(CliAutomaton, BadFormulasAndAutomataAreOneLine) {
  const auto fails = [&](const std::string& args, int code, const std::string& message) {
    const Result r = run("synthesize ncs.sense " + args + " -o c.sense");
    EXPECT_EQ(r.code, code) << args << "\n" << r.err;
    // One line (usage errors add the hint to --help).
    const std::string first = r.err.substr(0, r.err.find('\n'));
    EXPECT_NE(first.find(message), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(r.err.substr(first.size() + 1), code == 2 ? "Try 'sense-engine synthesize --help'.\n" : "") << r.err;
    EXPECT_FALSE(fs::exists(dir / "c.sense")) << args;
  };
  fails("--spec ltl", 2, "spec ltl needs a formula (--formula)");
  fails("--spec ltl --formula 'F (T1'", 2, "column 6: missing ')'");
  fails("--spec ltl --formula 'F Z'", 1, "proposition 'Z': the model has no set of that name");
  fails("--spec ltl --formula 'G F (T1 U T2)'", 2, "give a deterministic automaton as an HOA file");
  fails("--spec ltl --formula 'F T1' --target T2", 2, "spec ltl takes no --target");
  fails("--spec reach --target T1 --formula 'F T1'", 2, "--formula belongs to --spec ltl");
  fails("--spec automaton --hoa missing.hoa", 1, "missing.hoa");
  write("bad.hoa",
        "HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"T1\"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0] 0 {0}\n"
        "[0] 1\n--END--\n");
  fails("--spec automaton --hoa bad.hoa", 1, "bad.hoa:9:");
}

// A generalized Rabin condition (its Zielonka tree branches: more memory than the automaton's
// states) is played on its product with the tree, a parity automaton; with a box that holds
// every cell as the FG part it wins where G F T1 & G F T2 does, and the controller verifies.
TEST_F(CliAutomaton, AGeneralizedRabinConditionBecomesAParityGame) {
  const Result rabin =
      run("synthesize ncs.sense --spec ltl --formula 'G F T1 & G F T2 & F G \"0:15,0:15\"' -o rabin.sense --json");
  ASSERT_EQ(rabin.code, 0) << rabin.err;
  EXPECT_NE(rabin.err.find("becomes a parity condition"), std::string::npos) << rabin.err;
  const json r = json::parse(rabin.out);
  EXPECT_NE(r["automaton"]["reading"].get<std::string>().find("a parity game"), std::string::npos) << r.dump();
  EXPECT_GT(r["automaton"]["states"].get<int>(), 1);
  const Result buchi = run("synthesize ncs.sense --spec ltl --formula 'G F T1 & G F T2' -o buchi.sense --json");
  ASSERT_EQ(buchi.code, 0) << buchi.err;
  EXPECT_EQ(r["initial_winning"], json::parse(buchi.out)["initial_winning"]);
  EXPECT_EQ(run("verify rabin.sense ncs.sense").code, 0);
  const Result sim = run("simulate rabin.sense --problem '" SENSE_EXAMPLES_DIR
                         "/robot16.toml' --runs 100 --steps 400 --quiet --json -o sim");
  ASSERT_EQ(sim.code, 0) << sim.err;
  EXPECT_EQ(json::parse(sim.out)["violations"], 0) << sim.out;
}

// The example's problem file: run (verify included), 1000 simulated runs, the C remote controller.
TEST_F(CliAutomaton, TheRobotSequenceExample) {
  const Result r = run("run '" SENSE_EXAMPLES_DIR "/robot-sequence.toml' -o seq --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["synthesize"]["spec"], "ltl");
  EXPECT_EQ(j["synthesize"]["initial_winning"], true);
  EXPECT_EQ(j["synthesize"]["automaton"]["states"], 4);
  EXPECT_EQ(j["verify"]["passed"], true) << j["verify"].dump();
  const Result s = run("simulate seq/controller.sense --problem '" SENSE_EXAMPLES_DIR
                       "/robot-sequence.toml' --runs 1000 --quiet --json -o sim");
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_EQ(json::parse(s.out)["violations"], 0) << s.out;
  // explore names the memory by the automaton state's label.
  const Result e = run("explore seq/controller.sense --state '0/10,10/q/1,1/1,1'");
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_NE(e.out.find("memory automaton state 0 (F (T1 & F (T2 & F T1)))"), std::string::npos) << e.out;
  const Result c = run("codegen seq/controller.sense --backend c -o gen");
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_TRUE(fs::exists(dir / "gen" / "controller_remote.c"));
}

}  // namespace
