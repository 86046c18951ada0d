// Progress on a terminal (docs/cli.md, "Progress"): run under a pseudo-terminal (util-linux's
// `script`), every long stage draws its line on stderr; with --quiet, with --json and when
// stderr is not a terminal there is none. SENSE_PROGRESS_AFTER=0 makes every stage show its
// line at once, so the test does not depend on how fast this machine is.
#include "cli_fixture.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace {

constexpr const char* erase = "\r\x1b[K";  // how a progress line is erased

class Progress : public Cli {
 protected:
  // What the terminal showed (stdout and stderr both go to it), and the exit code.
  Result on_terminal(const std::string& args) const {
    std::ofstream(dir / "command.sh") << "SENSE_PROGRESS_AFTER=0 exec '" SENSE_ENGINE_EXE "' " << args << "\n";
    const std::string cmd = "cd '" + dir.string() + "' && script -qec 'bash command.sh' /dev/null >terminal.txt 2>&1";
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read(dir / "terminal.txt");
    return r;
  }

  void SetUp() override {
    Cli::SetUp();
    ASSERT_EQ(run("-q abstract '" SENSE_EXAMPLES_DIR "/robot.toml' -o plant.sense").code, 0);
  }
};

TEST_F(Progress, EveryLongStageShowsItsLineOnATerminal) {
  const std::vector<std::pair<std::string, std::string>> stages = {
      {"expand plant.sense --rule prolonged --sc 2 --ca 2 --initial-input 1,1 -o ncs.sense", "expand"},
      {"synthesize ncs.sense --spec generalized_recurrence --target T1 --target T2 -o c.sense",
       "synthesis (recurrence)"},
      {"verify c.sense", "verify"},
      {"export c.sense --format dot -o g.dot --reachable-from 10,10/q/1,1/1,1 --depth 4", "export"},
      {"simulate c.sense --runs 3 --initial 10,10 -o sim", "simulate"},
  };
  for (const auto& [args, label] : stages) {
    const Result r = on_terminal(args);
    ASSERT_EQ(r.code, 0) << args << "\n" << r.out;
    EXPECT_NE(r.out.find("\r" + label), std::string::npos) << args << ":\n" << r.out;
    EXPECT_NE(r.out.find(erase), std::string::npos) << args << ": the line is never erased\n" << r.out;
    // Erased before the summary: no result is printed on a progress line.
    const std::size_t last_erase = r.out.rfind(erase), last_line = r.out.rfind("\r" + label);
    EXPECT_LT(last_line, last_erase) << args;
  }
  // The fixed point reports its iterations and the size of its current set.
  const Result s = on_terminal("synthesize ncs.sense --spec safety --safe T1 -o safe.sense");
  EXPECT_NE(s.out.find("synthesis (safety)"), std::string::npos) << s.out;
  // Verbose: one line per iteration besides the progress line, each on a line of its own.
  const Result v =
      on_terminal("-v synthesize ncs.sense --spec generalized_recurrence --target T1 --target T2 -o v.sense");
  ASSERT_EQ(v.code, 0) << v.out;
  std::size_t at = 0, lines = 0;
  while ((at = v.out.find("recurrence: outer iteration", at)) != std::string::npos) {
    ++lines;
    const std::size_t line_start = v.out.rfind('\n', at);
    const std::size_t erased = v.out.rfind(erase, at);
    // Between the line's start and the message only its indentation (or the erased progress line).
    EXPECT_TRUE(line_start != std::string::npos &&
                (at - line_start <= 3 || (erased != std::string::npos && erased > line_start)))
        << v.out.substr(line_start == std::string::npos ? 0 : line_start, 80);
    ++at;
  }
  EXPECT_GE(lines, 2u) << v.out;
}

// verify's liveness fixed points (most of its time on large closed loops) report every iteration.
TEST_F(Progress, VerifyReportsEveryIterationOfItsLivenessCheck) {
  ASSERT_EQ(run("-q expand plant.sense --rule prolonged --sc 2 --ca 2 --initial-input 1,1 -o ncs.sense").code, 0);
  ASSERT_EQ(run("-q synthesize ncs.sense --spec reach --target T1 -o reach.sense").code, 0);
  const Result v = run("-v verify reach.sense");
  ASSERT_EQ(v.code, 0) << v.err;
  EXPECT_NE(v.err.find("verify: liveness, cycles that avoid the target: iteration 1,"), std::string::npos) << v.err;
  EXPECT_NE(v.err.find("verify: liveness, cycles that avoid the target: iteration 2,"), std::string::npos) << v.err;
  EXPECT_EQ(run("verify reach.sense").err.find("liveness"), std::string::npos);
}

TEST_F(Progress, QuietJsonAndPipesShowNone) {
  ASSERT_EQ(run("-q expand plant.sense --rule prolonged --sc 2 --ca 2 --initial-input 1,1 -o ncs.sense").code, 0);
  for (const std::string mode : {"-q", "--json"}) {
    const Result r =
        on_terminal(mode + " synthesize ncs.sense --spec generalized_recurrence --target T1 --target T2 -o c.sense");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(r.out.find("synthesis (recurrence)"), std::string::npos) << mode << ":\n" << r.out;
    EXPECT_EQ(r.out.find("\x1b[K"), std::string::npos) << mode;
    const Result sim = on_terminal(mode + " simulate c.sense --runs 3 --initial 10,10 -o sim");
    EXPECT_EQ(sim.out.find("\x1b[K"), std::string::npos) << mode << ":\n" << sim.out;
  }
  // Not a terminal: nothing either, even with the threshold at 0.
  ::setenv("SENSE_PROGRESS_AFTER", "0", 1);
  const Result piped = run("synthesize ncs.sense --spec generalized_recurrence --target T1 --target T2 -o p.sense");
  const Result verified = run("verify p.sense");
  ::unsetenv("SENSE_PROGRESS_AFTER");
  ASSERT_EQ(piped.code, 0) << piped.err;
  EXPECT_EQ(piped.err.find("\x1b[K"), std::string::npos) << piped.err;
  EXPECT_EQ(piped.err.find('\r'), std::string::npos) << piped.err;
  EXPECT_EQ(verified.err.find('\r'), std::string::npos) << verified.err;
}

}  // namespace
