// sense-engine codegen end to end: the generated C and C++ are compiled with
// the system compiler (-Wall -Wextra -Werror) and checked on every domain
// state against the expected-actions file; the VHDL and Verilog are simulated
// with GHDL and Icarus on their generated test benches (vectors and a
// mode-switching run); golden files pin the robot's interfaces; bad input.
#include "cli_fixture.hpp"

#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/controller.hpp>

#include <random>
#include <sstream>

namespace {

bool have(const std::string& tool) { return std::system(("command -v " + tool + " >/dev/null 2>&1").c_str()) == 0; }

// Runs a shell command in `dir`; its output in out.txt.
Result shell(const fs::path& dir, const std::string& command) {
  const std::string cmd = "cd '" + dir.string() + "' && (" + command + ") >out.txt 2>&1";
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read(dir / "out.txt");
  return r;
}

// The robot example's controller, synthesized once for all tests (about 1 s).
const fs::path& robot_controller() {
  static const fs::path path = [] {
    const fs::path dir = fs::temp_directory_path() / ("sense-codegen-robot-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string cmd = "cd '" + dir.string() +
        "' && SOURCE_DATE_EPOCH=0 '" SENSE_ENGINE_EXE "' -q run '" SENSE_EXAMPLES_DIR
        "/robot.toml' -o robot >run.txt 2>&1";
    if (std::system(cmd.c_str()) != 0) ADD_FAILURE() << "robot synthesis failed: " << read(dir / "run.txt");
    return dir / "robot" / "controller.sense";
  }();
  return path;
}

// The expected-actions file of the robot controller (it does not depend on
// the determinisation: it lists every admissible action), written once.
const fs::path& robot_expected() {
  static const fs::path path = [] {
    const fs::path dir = robot_controller().parent_path();
    const std::string cmd = "cd '" + dir.string() +
        "' && '" SENSE_ENGINE_EXE
        "' -q codegen controller.sense --backend c -o expgen "
        "--force --expected expected.bin >codegen.txt 2>&1";
    if (std::system(cmd.c_str()) != 0) ADD_FAILURE() << "codegen --expected failed: " << read(dir / "codegen.txt");
    return dir / "expected.bin";
  }();
  return path;
}

// A small random problem on the robot plant: a 6x6..9x9 arena, random
// obstacles, targets and delays, one of three specifications.
std::string random_problem(std::mt19937_64& rng, int variant, const std::string& rule = "prolonged",
                           bool initial_input = false) {
  std::uniform_int_distribution<int> size(6, 9), delay(1, 2);
  const int nx = size(rng), ny = size(rng);
  std::uniform_int_distribution<int> px(0, nx - 2), py(0, ny - 2);
  const char* specs[] = {"safety", "reach", "generalized_recurrence"};
  const std::string spec = specs[variant % 3];
  std::ostringstream t;
  t << "name = \"small\"\ntau = 1\nnint = 1\ndelays = [" << delay(rng) << ", " << delay(rng) << "]\n"
    << "rule = { name = \"" << rule << "\" }\n";
  if (initial_input) t << "initial = { input = [0, 0] }\n";
  if (spec == "safety") {
    t << "spec = { name = \"safety\", safe = \"S\" }\n";
  } else if (spec == "reach") {
    t << "spec = { name = \"reach\", target = \"T1\" }\n";
  } else {
    t << "spec = { name = \"generalized_recurrence\", targets = [\"T1\", \"T2\"] }\n";
  }
  t << "[plant]\nplugin = \"robot\"\n[states]\nlb = [0, 0]\nub = [" << nx - 1 << ", " << ny - 1 << "]\neta = [1, 1]\n"
    << "[inputs]\nlb = [-1, -1]\nub = [1, 1]\neta = [1, 1]\n";
  const int ox = px(rng), oy = py(rng);
  t << "[[obstacles]]\nname = \"O1\"\nbox = [[" << ox << ", " << ox << "], [" << oy << ", " << oy + 1 << "]]\n";
  t << "[sets.S]\nbox = [[0, " << nx - 1 << "], [0, " << ny - 1 << "]]\n";
  t << "[sets.T1]\nbox = [[0, 1], [0, 1]]\n";
  t << "[sets.T2]\nbox = [[" << nx - 2 << ", " << nx - 1 << "], [" << ny - 2 << ", " << ny - 1 << "]]\n";
  return t.str();
}

class Codegen : public Cli {
 protected:
  // Compiles the generated C (c or c-lut) in `out` with the checker and runs it on `expected`.
  void check_c(const std::string& out, const std::string& expected) {
    const Result build = shell(dir,
                               "cc -std=c99 -O1 -Wall -Wextra -Werror -pedantic -I" + out +
                                   " -o check_c '" SENSE_CODEGEN_DIR "/check_c.c' " + out + "/ctrl.c -lm");
    ASSERT_EQ(build.code, 0) << build.out;
    const Result run = shell(dir, "./check_c " + expected);
    EXPECT_EQ(run.code, 0) << run.out;
    EXPECT_NE(run.out.find(": 0 errors"), std::string::npos) << run.out;
  }
  void check_cpp(const std::string& out, const std::string& expected) {
    const Result build = shell(dir,
                               "c++ -std=c++17 -O1 -Wall -Wextra -Werror -pedantic -I" + out +
                                   " -o check_cpp '" SENSE_CODEGEN_DIR "/check_cpp.cpp' " + out + "/ctrl.cpp");
    ASSERT_EQ(build.code, 0) << build.out;
    const Result run = shell(dir, "./check_cpp " + expected);
    EXPECT_EQ(run.code, 0) << run.out;
    EXPECT_NE(run.out.find(": 0 errors"), std::string::npos) << run.out;
  }
  void check_verilog(const std::string& out, bool dynamic) {
    const Result r = shell(dir / out, "iverilog -g2005 -o tb tb_ctrl.v ctrl.v && vvp -n tb");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(r.out.find("FAIL"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("MISMATCH"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("PASS: "), std::string::npos) << r.out;
    if (dynamic) {
      EXPECT_NE(r.out.find("steps of the mode sequence"), std::string::npos) << r.out;
    }
  }
  void check_vhdl(const std::string& out, bool dynamic) {
    const Result r = shell(
        dir / out, "ghdl -a --std=08 ctrl.vhd tb_ctrl.vhd && ghdl -e --std=08 tb_ctrl && ghdl -r --std=08 tb_ctrl");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(r.out.find("FAIL"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("MISMATCH"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("PASS: "), std::string::npos) << r.out;
    if (dynamic) {
      EXPECT_NE(r.out.find("steps of the mode sequence"), std::string::npos) << r.out;
    }
  }
  std::string robot() const { return "'" + robot_controller().string() + "'"; }

  // robot16's remote controller (c.sense) generated in C and run in the C loop from (0,10),
  // targets T1 and T2, behind the network that `network` defines (remote_loop.c's macros):
  // 50 runs of 300 steps (seed `seed`) must each get an action at every step and visit both
  // targets twice.
  // robot16 under rule information at (2,1) with `losses` (rule options): GF T1 ∧ GF T2 from
  // (0,10) wins; 1,000 simulated runs with 30 % of `channel`'s packets lost within the model's
  // bound violate nothing and see nothing the model cannot explain; runs beyond the bound
  // (`beyond`: simulate's --dropouts and --loss-bound) violate. Leaves c.sense.
  void expect_lossy_robot16(const std::string& losses, const std::string& channel, const std::string& beyond) {
    const Result expand = run("expand plant.sense --rule information " + losses +
                              " --rule-option order=interleaved --sc 2 --ca 1 --initial-input 1,1 -o lossy.sense -q");
    ASSERT_EQ(expand.code, 0) << expand.err;
    const Result synth = run(
        "synthesize lossy.sense --spec generalized_recurrence --target T1 --target T2 --initial-state 0,10 -o c.sense "
        "--json");
    ASSERT_EQ(synth.code, 0) << synth.err;
    EXPECT_NE(synth.out.find("\"initial_winning\": true"), std::string::npos) << synth.out;
    const Result sim = run("simulate c.sense -o sim --runs 1000 --dropouts 0.3 --initial 0,10 --json");
    ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
    const nlohmann::json j = nlohmann::json::parse(sim.out);
    EXPECT_EQ(j["violations"], 0);
    EXPECT_GT(j["lost_packets"][channel].get<int>(), 5000);
    EXPECT_EQ(j["reconstruction_mismatches"], 0);
    const Result out_of_bounds = run("simulate c.sense -o beyond " + beyond + " --initial 0,10 --json");
    EXPECT_EQ(out_of_bounds.code, 1) << out_of_bounds.out;
    EXPECT_GT(nlohmann::json::parse(out_of_bounds.out)["violations"].get<int>(), 0);
  }

  void expect_robot16_remote_loop(const std::string& network, const std::string& seed) {
    const Result r = run("codegen c.sense --backend c --name ctrl -o out");
    ASSERT_EQ(r.code, 0) << r.err;
    const Result build =
        shell(dir,
              "cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Iout -DPLANT_VALUES=2 -DACTION_VALUES=2 "
              "'-DPLANT_STEP(x,u)=((x)[0]+=(u)[0],(x)[1]+=(u)[1])' '-DX0={0,10}' '-DU0={1,1}' -DTARGETS=2 "
              "'-DTARGET_LO={{12,12},{12,2}}' '-DTARGET_HI={{13,13},{13,3}}' " +
                  network + " -o loop '" SENSE_CODEGEN_DIR "/remote_loop.c' out/ctrl_remote.c -lm");
    ASSERT_EQ(build.code, 0) << build.out;
    const Result loop = shell(dir, "./loop 50 300 2 " + seed);
    EXPECT_EQ(loop.code, 0) << loop.out;
    EXPECT_NE(loop.out.find("0 without an action, 0 with too few visits"), std::string::npos) << loop.out;
  }
};

TEST_F(Codegen, CRobotEveryDomainState) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  const Result r = run("codegen " + robot() + " --backend c --name ctrl -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  check_c("out", "'" + robot_expected().string() + "'");
}

// The table leaves the history slot x2 out of its index (only whether it waits is in it):
// 1.3 M entries, 810 KiB for the robot, and the same answers as the boolean functions.
TEST_F(Codegen, CLutRobotEveryDomainState) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  const Result r = run("codegen " + robot() + " --backend c-lut --name ctrl -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("table of 1327104 entries"), std::string::npos) << r.out;
  check_c("out", "'" + robot_expected().string() + "'");
}

// The node-table form of the netlist, forced on a controller that would get functions.
TEST_F(Codegen, CTableFormRobotEveryDomainState) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  const Result r = run("codegen " + robot() + " --backend c --name ctrl --backend-option form=table -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(read(dir / "out" / "ctrl.c").find("static const uint32_t NODES["), std::string::npos);
  check_c("out", "'" + robot_expected().string() + "'");
}

TEST_F(Codegen, AnUnknownNetlistFormIsAUsageError) {
  const Result r = run("codegen " + robot() + " --backend cpp --backend-option form=tree -o out");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("option 'form' must be one of auto, functions, table (got 'tree')"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// The remote controller (ctrl_remote.c): compiled with a closed loop of its own (the robot's
// dynamics, random sensor delays up to one period, actions applied two periods after they were
// sent), it acts at every step and keeps visiting both targets.
constexpr const char* robot_loop_flags =
    " -DPLANT_VALUES=2 -DACTION_VALUES=2 '-DPLANT_STEP(x,u)=((x)[0]+=(u)[0],(x)[1]+=(u)[1])' '-DX0={10,10}' '-DU0={1,1}'"
    " -DSENSOR_MAX_DELAY=1 -DACTUATOR_DELAY=2 -DACTUATOR_LOSSES=0 -DLOSS_PERCENT=0 -DTARGETS=2"
    " '-DTARGET_LO={{5,45},{45,5}}' '-DTARGET_HI={{15,55},{55,15}}'";

TEST_F(Codegen, CRemoteControllerDrivesTheRobotLoop) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  const Result r = run("codegen " + robot() + " --backend c --name ctrl -o out --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"remote_controller\": true"), std::string::npos) << r.out;
  EXPECT_NE(read(dir / "out" / "README.md").find("ctrl_remote_step(&controller"), std::string::npos);
  const Result build = shell(dir,
                             std::string("cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Iout") + robot_loop_flags +
                                 " -o loop '" SENSE_CODEGEN_DIR "/remote_loop.c' out/ctrl_remote.c -lm");
  ASSERT_EQ(build.code, 0) << build.out;
  const Result loop = shell(dir, "./loop 20 600 2 1");
  EXPECT_EQ(loop.code, 0) << loop.out;
  EXPECT_NE(loop.out.find("0 without an action, 0 with too few visits"), std::string::npos) << loop.out;
  // A network the model does not cover (actions applied after one period instead of two) is
  // caught: the remote controller reports the contradiction instead of acting on a wrong state.
  const Result wrong = shell(dir,
                             std::string("cc -std=c99 -O2 -Iout") + robot_loop_flags +
                                 " -UACTUATOR_DELAY -DACTUATOR_DELAY=1 -o wrong '" SENSE_CODEGEN_DIR
                                 "/remote_loop.c' out/ctrl_remote.c -lm 2>&1 && ./wrong 3 600 2 1");
  EXPECT_NE(wrong.out.find("answered -1"), std::string::npos) << wrong.out;
}

// An LTL controller (GF T1 & GF T2 through its automaton: the product's memory a hidden slot
// the remote controller tracks like any other) drives the same C closed loop.
TEST_F(Codegen, CRemoteLtlControllerDrivesTheRobotLoop) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  const std::string ncs = "'" + (robot_controller().parent_path() / "ncs.sense").string() + "'";
  const Result s = run("synthesize " + ncs + " --spec ltl --formula 'G F T1 & G F T2' -o ltl.sense");
  ASSERT_EQ(s.code, 0) << s.err;
  const Result r = run("codegen ltl.sense --model " + ncs + " --backend c --name ctrl -o out --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"remote_controller\": true"), std::string::npos) << r.out;
  const Result build = shell(dir,
                             std::string("cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Iout") + robot_loop_flags +
                                 " -o loop '" SENSE_CODEGEN_DIR "/remote_loop.c' out/ctrl_remote.c -lm");
  ASSERT_EQ(build.code, 0) << build.out;
  const Result loop = shell(dir, "./loop 20 600 2 1");
  EXPECT_EQ(loop.code, 0) << loop.out;
  EXPECT_NE(loop.out.find("0 without an action, 0 with too few visits"), std::string::npos) << loop.out;
}

// Rule `information`: the same robot, its controller a function of what the remote controller
// received and sent. Its coverage is prolonged's (deterministic plant); simulated 200 times and
// driving the C closed loop, it never lacks an action; its remote controller's belief is one
// state throughout (the step never reports a full or contradicted belief).
TEST_F(Codegen, CRemoteInformationControllerDrivesTheRobotLoop) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  const Result pipeline = run("run '" SENSE_EXAMPLES_DIR "/robot-information.toml' -o ri --json");
  ASSERT_EQ(pipeline.code, 0) << pipeline.err;
  EXPECT_NE(pipeline.out.find("\"winning_cells\": 2612"), std::string::npos) << pipeline.out;
  const Result sim = run("simulate ri/controller.sense -o sim --runs 200 --json");
  ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
  EXPECT_NE(sim.out.find("\"violations\": 0"), std::string::npos) << sim.out;
  const Result r = run("codegen ri/controller.sense --backend c --name ctrl -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  const Result build = shell(dir,
                             std::string("cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Iout") + robot_loop_flags +
                                 " -o loop '" SENSE_CODEGEN_DIR "/remote_loop.c' out/ctrl_remote.c -lm");
  ASSERT_EQ(build.code, 0) << build.out;
  const Result loop = shell(dir, "./loop 20 600 2 7");
  EXPECT_EQ(loop.code, 0) << loop.out;
  EXPECT_NE(loop.out.find("0 without an action, 0 with too few visits"), std::string::npos) << loop.out;
}

// Lost actions: robot16 under rule information with delays (2,1) and up to one action lost in
// a row (rule option ca_losses = 1: the actuator holds its input), with the named cover
// (applied = any) and with the exact loss counter (applied = tracked: the slot h says whether the
// actuator may be holding, hidden and deduced from what arrives). Each simulated 1,000 times with
// 30 % of the actions lost within the bound: no violation, no observation the model cannot
// explain; with up to three lost in a row (beyond the model) the violations show. Its generated
// remote controller, behind the C loop's lossy actuator channel, acts at every step and keeps
// visiting both targets.
TEST_F(Codegen, CRemoteInformationControllerHoldsUnderLostActions) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense -q").code, 0);
  for (const std::string applied : {"any", "tracked"}) {
    SCOPED_TRACE("applied = " + applied);
    expect_lossy_robot16("--rule-option ca_losses=1 --rule-option applied=" + applied, "actuator",
                         "--runs 200 --dropouts 0.5 --loss-bound 0,3");
    if (HasFatalFailure()) return;
    fs::remove_all(dir / "out");
    expect_robot16_remote_loop("-DSENSOR_MAX_DELAY=1 -DACTUATOR_DELAY=1 -DACTUATOR_LOSSES=1 -DLOSS_PERCENT=30", "9");
  }
}

// The delay-free loop (rule information at --sc 1 --ca 0, the setting SCOTS synthesizes for):
// the action acts in the period it is sent, from the measurement of that instant, and the
// controller keeps nothing it sent. robot16's GF T1 ∧ GF T2: simulated 1,000 times without a
// violation; the generated C remote controller, in the C loop with no delay on either channel,
// acts at every step and keeps visiting both targets.
TEST_F(Codegen, CRemoteControllerOfTheDelayFreeLoop) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense -q").code, 0);
  const Result expand =
      run("expand plant.sense --rule information --sc 1 --ca 0 --initial-input 1,1 -o z.sense --json");
  ASSERT_EQ(expand.code, 0) << expand.err;
  EXPECT_NE(expand.out.find("\"states\": 240"), std::string::npos) << expand.out;  // the plant's cells, nothing sent
  const Result synth = run(
      "synthesize z.sense --spec generalized_recurrence --target T1 --target T2 --initial-state 0,10 -o c.sense --json");
  ASSERT_EQ(synth.code, 0) << synth.err;
  EXPECT_NE(synth.out.find("\"initial_winning\": true"), std::string::npos) << synth.out;
  EXPECT_EQ(run("verify c.sense -q").code, 0);
  const Result sim = run("simulate c.sense -o sim --runs 1000 --initial 0,10 --json");
  ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
  const nlohmann::json j = nlohmann::json::parse(sim.out);
  EXPECT_EQ(j["violations"], 0);
  EXPECT_EQ(j["reconstruction_mismatches"], 0);
  expect_robot16_remote_loop("-DSENSOR_MAX_DELAY=0 -DACTUATOR_DELAY=0 -DACTUATOR_LOSSES=0 -DLOSS_PERCENT=0", "9");
}

// Acknowledgements (rule option acks = true) under time-varying delays: robot16 under rule
// information, measurements delayed 0..1 periods and actions 1..2 (the actuator applies the
// newest that arrived), then actions 1..2 periods with up to one lost in a row. Each
// measurement packet carries the input applied before it was taken; the controller's state
// holds it (slot v) and the bound on the applied action's age follows from it. Simulated with
// random delays (and 30 % of the actions lost): no violation, and the acknowledgements never
// contradict the model; the generated C remote controller, fed the acknowledgements by the C
// loop over the same networks, acts at every step and keeps visiting both targets.
TEST_F(Codegen, CRemoteInformationControllerUsesAcknowledgements) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense -q").code, 0);
  struct Case {
    std::string delays, option, loop_flags;
    double dropouts;
  };
  const std::vector<Case> cases = {
      {"--sc 1:2 --ca 1:2", "", " -DSENSOR_MAX_DELAY=1 -DACTUATOR_LOSSES=0 -DLOSS_PERCENT=0", 0.0},
      {"--sc 1 --ca 1:2", " --rule-option ca_losses=1", " -DSENSOR_MAX_DELAY=0 -DACTUATOR_LOSSES=1 -DLOSS_PERCENT=30",
       0.3}};
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const std::string n = std::to_string(i);
    const Result expand =
        run("expand plant.sense --rule information --rule-option acks=true --rule-option "
            "order=interleaved " +
            c.delays + c.option + " --initial-input 1,1 -o acks" + n + ".sense -q");
    ASSERT_EQ(expand.code, 0) << expand.err;
    const Result synth = run("synthesize acks" + n +
                             ".sense --spec generalized_recurrence --target T1 --target T2 --initial-state 0,10 -o c" +
                             n + ".sense --json");
    ASSERT_EQ(synth.code, 0) << synth.err;
    EXPECT_NE(synth.out.find("\"initial_winning\": true"), std::string::npos) << synth.out;
    const Result sim = run("simulate c" + n + ".sense -o sim" + n + " --runs 300 --initial 0,10 --json --dropouts " +
                           std::to_string(c.dropouts));
    ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
    const nlohmann::json j = nlohmann::json::parse(sim.out);
    EXPECT_EQ(j["violations"], 0) << c.delays;
    EXPECT_EQ(j["reconstruction_mismatches"], 0) << c.delays;
    const Result r = run("codegen c" + n + ".sense --backend c --name ctrl -o out" + n);
    ASSERT_EQ(r.code, 0) << r.err;
    const Result build = shell(
        dir,
        "cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Iout" + n +
            " -DPLANT_VALUES=2 -DACTION_VALUES=2 '-DPLANT_STEP(x,u)=((x)[0]+=(u)[0],(x)[1]+=(u)[1])' '-DX0={0,10}' "
            "'-DU0={1,1}' -DACTUATOR_MIN_DELAY=1 -DACTUATOR_MAX_DELAY=2 -DACKS -DTARGETS=2 "
            "'-DTARGET_LO={{12,12},{12,2}}' '-DTARGET_HI={{13,13},{13,3}}'" +
            c.loop_flags + " -o loop" + n + " '" SENSE_CODEGEN_DIR "/remote_loop.c' out" + n + "/ctrl_remote.c -lm");
    ASSERT_EQ(build.code, 0) << build.out;
    const Result loop = shell(dir, "./loop" + n + " 50 300 2 11");
    EXPECT_EQ(loop.code, 0) << c.delays << ": " << loop.out;
    EXPECT_NE(loop.out.find("0 without an action, 0 with too few visits"), std::string::npos) << loop.out;
    // The controller reads the acknowledgements: packets that acknowledge the input of the
    // wrong period contradict what it knows, and it reports that rather than act on them.
    const Result wrong = shell(
        dir,
        "cc -std=c99 -O2 -Iout" + n +
            " -DPLANT_VALUES=2 -DACTION_VALUES=2 '-DPLANT_STEP(x,u)=((x)[0]+=(u)[0],(x)[1]+=(u)[1])' '-DX0={0,10}' "
            "'-DU0={1,1}' -DACTUATOR_MIN_DELAY=1 -DACTUATOR_MAX_DELAY=2 -DACKS '-DACK_OF(t)=(t)' -DTARGETS=2 "
            "'-DTARGET_LO={{12,12},{12,2}}' '-DTARGET_HI={{13,13},{13,3}}'" +
            c.loop_flags + " -o wrong" + n + " '" SENSE_CODEGEN_DIR "/remote_loop.c' out" + n +
            "/ctrl_remote.c -lm 2>&1 && ./wrong" + n + " 20 300 2 11");
    EXPECT_NE(wrong.out.find("the remote controller answered -1"), std::string::npos) << wrong.out;
  }
}

// Acknowledgements with the freshest measurement (rule information, measurement = freshest, acks
// = true): robot16 behind sensor delays 0..1 and actuator delays 0..1 periods, visiting T1 again
// and again. The acknowledgement the controller reads is the one carried by the packet it acts
// on, whatever its age. Simulated with random delays: no violation, no contradiction; the
// generated C remote controller in the C loop over the same network acts at every step and keeps
// visiting T1, and packets that acknowledge the input of the wrong period contradict it.
TEST_F(Codegen, CRemoteInformationControllerReadsTheFreshestMeasurementsAcknowledgement) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense -q").code, 0);
  const Result expand =
      run("expand plant.sense --rule information --rule-option measurement=freshest --rule-option acks=true "
          "--sc 1:2 --ca 0:1 --initial-input 1,1 -o fresh.sense -q");
  ASSERT_EQ(expand.code, 0) << expand.err;
  const Result synth =
      run("synthesize fresh.sense --spec recurrence --target T1 --initial-state 0,10 -o c.sense --json");
  ASSERT_EQ(synth.code, 0) << synth.err;
  EXPECT_NE(synth.out.find("\"initial_winning\": true"), std::string::npos) << synth.out;
  const Result sim = run("simulate c.sense -o sim --runs 300 --delays uniform --initial 0,10 --json");
  ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
  const nlohmann::json j = nlohmann::json::parse(sim.out);
  EXPECT_EQ(j["violations"], 0);
  EXPECT_EQ(j["reconstruction_mismatches"], 0);
  const Result r = run("codegen c.sense --backend c --name ctrl -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string flags =
      "-Iout -DPLANT_VALUES=2 -DACTION_VALUES=2 '-DPLANT_STEP(x,u)=((x)[0]+=(u)[0],(x)[1]+=(u)[1])' '-DX0={0,10}' "
      "'-DU0={1,1}' -DSENSOR_MAX_DELAY=1 -DACTUATOR_MIN_DELAY=0 -DACTUATOR_MAX_DELAY=1 -DACTUATOR_LOSSES=0 "
      "-DLOSS_PERCENT=0 -DACKS -DTARGETS=1 '-DTARGET_LO={{12,12}}' '-DTARGET_HI={{13,13}}' '" SENSE_CODEGEN_DIR
      "/remote_loop.c' out/ctrl_remote.c -lm";
  const Result build = shell(dir, "cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -o loop " + flags);
  ASSERT_EQ(build.code, 0) << build.out;
  const Result loop = shell(dir, "./loop 50 300 2 17");
  EXPECT_EQ(loop.code, 0) << loop.out;
  EXPECT_NE(loop.out.find("0 without an action, 0 with too few visits"), std::string::npos) << loop.out;
  const Result wrong =
      shell(dir, "cc -std=c99 -O2 '-DACK_OF(t)=(t)' -o wrong " + flags + " 2>&1 && ./wrong 20 300 2 17");
  EXPECT_NE(wrong.out.find("the remote controller answered -1"), std::string::npos) << wrong.out;
}

// Lost measurements: robot16 under rule information with delays (2,1) and up to one
// measurement lost in a row (rule option sc_losses = 1): the controller acts on the newest
// measurement at least one period old, one period older when the last was lost. Simulated
// 1,000 times with 30 % of the measurements lost: no violation and no contradiction; with up to
// three lost in a row (beyond the model) the controller reports the contradiction. The generated
// C remote controller behind the C loop's lossy sensor channel acts at every step and keeps
// visiting both targets, and catches a sensor channel that loses more than the bound.
TEST_F(Codegen, CRemoteInformationControllerHoldsUnderLostMeasurements) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense -q").code, 0);
  expect_lossy_robot16("--rule-option sc_losses=1", "sensor", "--runs 100 --dropouts 0.6 --loss-bound 3,0");
  if (HasFatalFailure()) return;
  const Result r = run("codegen c.sense --backend c --name ctrl -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string flags =
      "-Iout -DPLANT_VALUES=2 -DACTION_VALUES=2 '-DPLANT_STEP(x,u)=((x)[0]+=(u)[0],(x)[1]+=(u)[1])' '-DX0={0,10}' "
      "'-DU0={1,1}' -DSENSOR_MAX_DELAY=1 -DACTUATOR_DELAY=1 -DACTUATOR_LOSSES=0 -DLOSS_PERCENT=0 -DTARGETS=2 "
      "'-DTARGET_LO={{12,12},{12,2}}' '-DTARGET_HI={{13,13},{13,3}}' '" SENSE_CODEGEN_DIR
      "/remote_loop.c' "
      "out/ctrl_remote.c -lm";
  const Result build = shell(dir,
                             "cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -DSENSOR_LOSSES=1 "
                             "-DSENSOR_LOSS_PERCENT=30 -o loop " +
                                 flags);
  ASSERT_EQ(build.code, 0) << build.out;
  const Result loop = shell(dir, "./loop 50 300 2 9");
  EXPECT_EQ(loop.code, 0) << loop.out;
  EXPECT_NE(loop.out.find("0 without an action, 0 with too few visits"), std::string::npos) << loop.out;
  const Result wrong = shell(
      dir,
      "cc -std=c99 -O2 -DSENSOR_LOSSES=3 -DSENSOR_LOSS_PERCENT=60 -o wrong " + flags + " 2>&1 && ./wrong 20 300 2 9");
  EXPECT_NE(wrong.out.find("the remote controller answered -1"), std::string::npos) << wrong.out;
}

// The freshest measurement (rule option measurement = freshest): robot16 with measurements
// delayed 0..2 periods, the controller acting on the newest it holds whatever its age (the
// specification on every current state it cannot rule out). Simulated 500 times with random
// delays: no violation, no contradiction; its generated C remote controller behind the C loop's
// sensor channel (random delays, packets out of order) acts at every step and visits both targets.
TEST_F(Codegen, CRemoteInformationControllerUsesTheFreshestMeasurement) {
  if (!have("cc")) {
    GTEST_SKIP() << "no C compiler (cc) on this machine";
  }
  ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense -q").code, 0);
  const Result expand =
      run("expand plant.sense --rule information --rule-option measurement=freshest --rule-option order=interleaved "
          "--sc 1:3 --ca 1 --initial-input 1,1 -o fresh.sense -q");
  ASSERT_EQ(expand.code, 0) << expand.err;
  const Result synth = run(
      "synthesize fresh.sense --spec generalized_recurrence --target T1 --target T2 --initial-state 0,10 -o c.sense "
      "--json");
  ASSERT_EQ(synth.code, 0) << synth.err;
  EXPECT_NE(synth.out.find("\"initial_winning\": true"), std::string::npos) << synth.out;
  const Result sim = run("simulate c.sense -o sim --runs 500 --initial 0,10 --json");
  ASSERT_EQ(sim.code, 0) << sim.out << sim.err;
  const nlohmann::json j = nlohmann::json::parse(sim.out);
  EXPECT_EQ(j["violations"], 0);
  EXPECT_EQ(j["reconstruction_mismatches"], 0);
  expect_robot16_remote_loop("-DSENSOR_MAX_DELAY=2 -DACTUATOR_DELAY=1 -DACTUATOR_LOSSES=0 -DLOSS_PERCENT=0", "13");
}

TEST_F(Codegen, CppRemoteControllerCompilesAsCpp) {
  if (!have("c++")) {
    GTEST_SKIP() << "no C++ compiler (c++) on this machine";
  }
  const Result r = run("codegen " + robot() + " --backend cpp --name ctrl -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  const Result build =
      shell(dir,
            std::string("cp '" SENSE_CODEGEN_DIR
                        "/remote_loop.c' loop.cpp && sed -i 's/ctrl_remote.h/ctrl_remote.hpp/' loop.cpp && "
                        "c++ -std=c++17 -O2 -Wall -Wextra -Werror -pedantic -Iout") +
                robot_loop_flags + " -o loop loop.cpp out/ctrl_remote.cpp");
  ASSERT_EQ(build.code, 0) << build.out;
  const Result loop = shell(dir, "./loop 5 600 2 3");
  EXPECT_EQ(loop.code, 0) << loop.out;
}

TEST_F(Codegen, CppRobotEveryDomainState) {
  if (!have("c++")) {
    GTEST_SKIP() << "no C++ compiler (c++) on this machine";
  }
  const Result r = run("codegen " + robot() + " --backend cpp --name ctrl --determinize last -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  check_cpp("out", "'" + robot_expected().string() + "'");
}

TEST_F(Codegen, VerilogRobotSimulatesWithIcarus) {
  if (!have("iverilog") || !have("vvp")) {
    GTEST_SKIP() << "Icarus Verilog (iverilog, vvp) is not installed";
  }
  const Result r = run("codegen " + robot() + " --backend verilog --name ctrl --vectors 10000 -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  check_verilog("out", true);
}

TEST_F(Codegen, VhdlRobotSimulatesWithGhdl) {
  if (!have("ghdl")) {
    GTEST_SKIP() << "GHDL is not installed";
  }
  const Result r = run("codegen " + robot() + " --backend vhdl --name ctrl --vectors 10000 -o out");
  ASSERT_EQ(r.code, 0) << r.err;
  check_vhdl("out", true);
}

TEST_F(Codegen, RandomSmallControllersAgreeOnEveryState) {
  const bool c = have("cc"), cpp = have("c++"), verilog = have("iverilog") && have("vvp"), vhdl = have("ghdl");
  if (!c || !cpp) {
    GTEST_SKIP() << "no C or C++ compiler on this machine";
  }
  std::mt19937_64 rng(2024);
  const char* policies[] = {"first", "last", "min", "max", "random"};
  int controllers = 0;
  for (int i = 0; i < 6; ++i) {
    const std::string problem = random_problem(rng, i);
    std::ofstream(dir / "small.toml") << problem;
    fs::remove_all(dir / "small");
    const Result syn = run("-q run small.toml -o small");
    if (syn.code != 0) continue;  // e.g. no winning state: not this test's concern
    const std::string policy = policies[i % 5];
    for (const std::string backend : {"c", "c-lut", "cpp"}) {
      SCOPED_TRACE(problem + "\nbackend " + backend + ", policy " + policy);
      fs::remove_all(dir / backend);
      // Both netlist forms of c and cpp (the small netlists would get functions by default).
      const std::string form = backend == "c-lut" ? ""
          : i % 2                                 ? " --backend-option form=table"
                                                  : " --backend-option form=functions";
      const Result r = run("codegen small/controller.sense --backend " + backend + " --name ctrl -o " + backend +
                           " --determinize " + policy + " --seed " + std::to_string(i) + " --expected " + backend +
                           ".bin" + form);
      if (r.err.find("domain is empty") != std::string::npos) break;
      ASSERT_EQ(r.code, 0) << r.err;
      if (backend == "cpp")
        check_cpp(backend, backend + ".bin");
      else
        check_c(backend, backend + ".bin");
    }
    if (verilog && i % 3 == 2) {
      ASSERT_EQ(
          run("codegen small/controller.sense --backend verilog --name ctrl -o v --force --determinize " + policy).code,
          0);
      check_verilog("v", true);
    }
    if (vhdl && i % 3 == 1) {
      ASSERT_EQ(
          run("codegen small/controller.sense --backend vhdl --name ctrl -o h --force --determinize " + policy).code,
          0);
      check_vhdl("h", false);
    }
    ++controllers;
  }
  EXPECT_GE(controllers, 3) << "too few random problems had a controller";
}

// The clocked remote controller (<name>_remote.v/.vhd) of small random problems under rules
// information and prolonged (deterministic plant: the belief is one state), Verilog and VHDL in
// turn: its test bench replays runs of the model (packets in any order, stale and future ones,
// lost ones, one the model cannot explain) and compares every answer with the reference.
TEST_F(Codegen, HdlRemoteControllersReplayRunsOfTheModel) {
  const bool verilog = have("iverilog") && have("vvp"), vhdl = have("ghdl");
  if (!verilog && !vhdl) {
    GTEST_SKIP() << "neither Icarus Verilog nor GHDL is installed";
  }
  std::mt19937_64 rng(77);
  int simulated = 0, contradictions = 0;
  for (int i = 0; i < 6; ++i) {
    const std::string rule = i % 2 == 0 ? "information" : "prolonged";
    std::string problem = random_problem(rng, i + 1, rule, true);
    if (i == 2) {
      // Time-varying actuator delays with the applied action's age tracked (a hidden slot the
      // measurements determine).
      const std::size_t at = problem.find("delays = ["), end = problem.find('\n', at);
      problem.replace(at, end - at, "delays = \"2:2,1:2\"");
      const std::size_t r = problem.find("rule = {"), rend = problem.find('\n', r);
      problem.replace(r, rend - r, "rule = { name = \"information\", options = { applied = \"tracked\" } }");
    }
    SCOPED_TRACE(problem);
    std::ofstream(dir / "small.toml") << problem;
    fs::remove_all(dir / "small");
    if (run("-q run small.toml -o small").code != 0) continue;  // no winning state: not this test's concern
    const bool use_verilog = verilog && (i % 4 < 2 || !vhdl);
    const std::string backend = use_verilog ? "verilog" : "vhdl";
    fs::remove_all(dir / "r");
    const Result r = run("codegen small/controller.sense --backend " + backend + " --name ctrl -o r --force --json");
    if (r.err.find("domain is empty") != std::string::npos) continue;
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_TRUE(fs::exists(dir / "r" / (use_verilog ? "ctrl_remote.v" : "ctrl_remote.vhd"))) << r.out;
    if (!fs::exists(dir / "r" / "ctrl_remote_trace.txt")) continue;  // no initial state acts
    const Result sim = use_verilog
        ? shell(dir / "r", "iverilog -g2005 -o tbr ctrl.v ctrl_remote.v tb_ctrl_remote.v && vvp -n tbr")
        : shell(dir / "r",
                "ghdl -a --std=08 ctrl.vhd ctrl_remote.vhd tb_ctrl_remote.vhd && ghdl -e "
                "--std=08 tb_ctrl_remote && ghdl -r --std=08 tb_ctrl_remote");
    ASSERT_EQ(sim.code, 0) << sim.out;
    EXPECT_EQ(sim.out.find("MISMATCH"), std::string::npos) << sim.out;
    EXPECT_NE(sim.out.find("PASS: 700 samples of the remote controller"), std::string::npos) << sim.out;
    EXPECT_NE(read(dir / "r" / "README.md").find("clocked entity `ctrl_remote`"), std::string::npos);
    // Sample lines (kind 00) expecting status 2 (contradiction).
    std::istringstream trace(read(dir / "r" / "ctrl_remote_trace.txt"));
    for (std::string line; std::getline(trace, line);) {
      if (line.rfind("00", 0) == 0 && line.size() > 2 && line.substr(line.size() - 2) == "10") {
        ++contradictions;
        break;
      }
    }
    ++simulated;
  }
  EXPECT_GE(simulated, 3) << "too few random problems had a remote controller to simulate";
  EXPECT_GE(contradictions, 1) << "no trace exercised a contradiction";
}

// A model whose belief can hold several states gets no clocked remote controller, and says why.
TEST_F(Codegen, HdlRemoteControllerIsRefusedWhereTheBeliefBranches) {
  ASSERT_EQ(run("-q abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense").code, 0);
  ASSERT_EQ(run("-q expand plant.sense --rule time_varying --sc 1:2 --ca 1:2 --initial-input 0,0 -o tv.sense").code, 0);
  ASSERT_EQ(run("-q synthesize tv.sense --spec reach --target T1 -o tvc.sense").code, 0);
  const Result r = run("codegen tvc.sense --backend verilog --name ctrl -o r");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("no clocked remote controller: under rule 'time_varying' a step branches along slot dsc1"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(dir / "r" / "ctrl_remote.v"));
  EXPECT_TRUE(fs::exists(dir / "r" / "ctrl.v"));
}

TEST_F(Codegen, RobotInterfacesMatchGoldenFiles) {
  for (const std::string backend : {"c", "cpp", "vhdl", "verilog"}) {
    const Result r = run("codegen " + robot() + " --backend " + backend + " --name robot -o " + backend);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  expect_golden("codegen-robot.h", read(dir / "c" / "robot.h"));
  expect_golden("codegen-robot.hpp", read(dir / "cpp" / "robot.hpp"));
  // HDL: the declarations (entity and port list), not the netlist.
  const std::string vhd = read(dir / "vhdl" / "robot.vhd");
  expect_golden("codegen-robot.vhd", vhd.substr(0, vhd.find("architecture netlist")));
  const std::string v = read(dir / "verilog" / "robot.v");
  expect_golden("codegen-robot.v", v.substr(0, v.find("  wire [")));
  // The output is deterministic: a second run writes the same netlist.
  ASSERT_EQ(run("codegen " + robot() + " --backend verilog --name robot -o again").code, 0);
  EXPECT_EQ(read(dir / "again" / "robot.v"), v);
}

TEST_F(Codegen, LookupTableSizeIsReportedAndLargeTablesRefused) {
  const Result r = run("codegen " + robot() + " --backend c-lut --backend-option max-bytes=100000 -o lut");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("c-lut: table of"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("give --force"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "lut"));
}

TEST_F(Codegen, PluginsListsTheBackends) {
  const Result r = run("plugins");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* b : {"c ", "cpp", "vhdl", "verilog", "c-lut"})
    EXPECT_NE(r.out.find(std::string("backend  ") + b), std::string::npos) << b << "\n" << r.out;
}

TEST_F(Codegen, RefusesAFileThatIsNoController) {
  std::ofstream(dir / "text.sense") << "hello\n";
  Result r = run("codegen text.sense --backend c -o out");
  EXPECT_EQ(r.code, 1);
  EXPECT_FALSE(r.err.empty());
  const fs::path plant = robot_controller().parent_path() / "plant.sense";
  r = run("codegen '" + plant.string() + "' --backend c -o out");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("expected a controller"), std::string::npos) << r.err;
}

TEST_F(Codegen, RefusesAnUnknownBackend) {
  const Result r = run("codegen " + robot() + " --backend fortran -o out");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown backend plugin 'fortran'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("verilog"), std::string::npos) << r.err;
}

TEST_F(Codegen, RefusesAnEmptyController) {
  sense::Context& context = sense::Context::get();
  sense::Controller c = sense::controller_from(sense::read_archive(robot_controller(), context));
  c.domain = bddfalse;
  sense::write_archive(dir / "empty.sense", sense::controller_archive(c));
  const Result r = run("codegen empty.sense --backend c -o out");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("domain is empty"), std::string::npos) << r.err;
}

TEST_F(Codegen, RefusesANonEmptyOutputFolderUnlessForced) {
  fs::create_directories(dir / "out");
  std::ofstream(dir / "out" / "notes.txt") << "mine\n";
  Result r = run("codegen " + robot() + " --backend c -o out");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "controller.c"));
  r = run("codegen " + robot() + " --backend c -o out --force");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "out" / "controller.c"));
  EXPECT_EQ(read(dir / "out" / "notes.txt"), "mine\n");
}

TEST_F(Codegen, RefusesANameThatIsNoIdentifier) {
  for (const std::string name : {"'2fast'", "'my-ctrl'", "'a__b'", "'entity'", "'x_'"}) {
    const Result r = run("codegen " + robot() + " --backend c -o out --name " + name);
    EXPECT_EQ(r.code, 2) << name;
    EXPECT_NE(r.err.find("--name"), std::string::npos) << r.err;
  }
}

}  // namespace
