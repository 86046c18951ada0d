// The table-size stress tier (label `stress`): no output may depend on the size of
// BuDDy's node table. Each test runs the same commands in two directories with the
// same relative paths, once on the smallest table the engine accepts under
// --bdd-gc-stress (the table grows in small steps and garbage is collected
// hundreds of times, so a node index held without a reference is reused for
// another function almost at once) and once on a table of 2^24 nodes (no
// collection at all), and compares every file they wrote: byte for byte, but for
// the timings in .sense metadata and JSON summaries. docs/architecture.md, "Raw
// node indices", says what the engine does to deserve it.
#include "cli_fixture.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <set>
#include <vector>

namespace {

constexpr const char* stressed = "--bdd-nodes 1024 --bdd-gc-stress";
constexpr const char* large = "--bdd-nodes 16777216";

bool have(const std::string& tool) { return std::system(("command -v " + tool + " >/dev/null 2>&1").c_str()) == 0; }

// Drops every key that holds a time (its name contains "seconds").
void drop_timings(nlohmann::json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      if (it.key().find("seconds") != std::string::npos) {
        it = j.erase(it);
      } else {
        drop_timings(*it);
        ++it;
      }
    }
  } else if (j.is_array()) {
    for (nlohmann::json& e : j) drop_timings(e);
  }
}

// What must agree between two runs: a .sense file's metadata without timings
// and its payloads and sections byte for byte (the checksum covers the
// timings, so it is left out); a JSON file without timings; anything else whole.
std::string comparable(const fs::path& file) {
  std::string bytes = read(file);
  if (file.extension() == ".sense" && bytes.size() >= 40) {
    std::uint64_t meta_size = 0;
    std::memcpy(&meta_size, bytes.data() + 24, 8);
    if (32 + meta_size + 8 <= bytes.size()) {
      nlohmann::json meta = nlohmann::json::parse(bytes.substr(32, meta_size), nullptr, false);
      drop_timings(meta);
      return meta.dump(1) + "\n--- body ---\n" + bytes.substr(32 + meta_size, bytes.size() - 32 - meta_size - 8);
    }
  }
  if (file.extension() == ".json") {
    nlohmann::json j = nlohmann::json::parse(bytes, nullptr, false);
    if (!j.is_discarded()) {
      drop_timings(j);
      return j.dump(1);
    }
  }
  return bytes;
}

std::set<fs::path> files_below(const fs::path& root) {
  std::set<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) out.insert(fs::relative(e.path(), root));
  }
  return out;
}

class TableSize : public Cli {
 protected:
  struct Config {
    std::string name, globals;
  };

  // Runs `args` in the folder of each configuration, with its global options;
  // both must end with the same exit code and the same error output.
  void everywhere(const std::string& args, const std::vector<Config>& configs) {
    std::vector<Result> results;
    for (const Config& c : configs) {
      fs::create_directories(dir / c.name);
      const std::string cmd = "cd '" + (dir / c.name).string() + "' && SOURCE_DATE_EPOCH=0 '" SENSE_ENGINE_EXE "' " +
          c.globals + " " + args + " >../stdout.txt 2>../stderr.txt";
      const int status = std::system(cmd.c_str());
      Result r;
      r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      r.out = read(dir / "stdout.txt");
      r.err = read(dir / "stderr.txt");
      results.push_back(r);
    }
    for (std::size_t i = 1; i < results.size(); ++i) {
      EXPECT_EQ(results[i].code, results[0].code) << args << " with " << configs[i].globals << "\n" << results[i].err;
      EXPECT_EQ(results[i].err, results[0].err) << args << " with " << configs[i].globals;
    }
  }
  void both(const std::string& args) { everywhere(args, {{"small", stressed}, {"large", large}}); }

  // Every file written in the first configuration's folder was written, the same, in the others'.
  void expect_same_files(const std::vector<std::string>& names = {"small", "large"}) {
    const std::set<fs::path> first = files_below(dir / names[0]);
    ASSERT_FALSE(first.empty());
    for (std::size_t i = 1; i < names.size(); ++i) {
      EXPECT_EQ(files_below(dir / names[i]), first) << names[i] << " wrote other files than " << names[0];
      for (const fs::path& f : first) {
        if (!fs::exists(dir / names[i] / f)) continue;
        EXPECT_TRUE(comparable(dir / names[0] / f) == comparable(dir / names[i] / f))
            << f << " differs between " << names[0] << " and " << names[i];
      }
    }
  }

  void robot() { both("-q run '" SENSE_EXAMPLES_DIR "/robot.toml' -o robot"); }
};

// The robot pipeline (plant, NCS model, controller, coverage), the other
// specifications on its model, verify, every determinisation, explore,
// coverage and a seeded simulation.
TEST_F(TableSize, PipelineStagesWriteTheSameFiles) {
  robot();
  both("-q synthesize robot/ncs.sense --spec reach --target T1 -o reach.sense");
  both("-q synthesize robot/ncs.sense --spec safety --safe 0:63,0:40 -o safety.sense");
  both("-q synthesize robot/ncs.sense --spec persistence --target 0:63,0:40 -o persistence.sense");
  both("-q synthesize robot/ncs.sense --spec recurrence --target T2 -o recurrence.sense");
  both("verify robot/controller.sense --json >verify.json");
  both("verify reach.sense --json >verify-reach.json");
  for (const char* policy : {"first", "last", "min", "max", "random"}) {
    both(std::string("-q determinize robot/controller.sense --seed 5 --policy ") + policy + " -o det-" + policy +
         ".sense");
  }
  both("explore robot/controller.sense --state 10,10/q/1,1/1,1 >explore-controller.txt");
  both("explore robot/ncs.sense --state 10,10/q/1,1/1,1 --inputs 1,0/0,1/1,1 >explore-ncs.txt");
  both("coverage reach.sense --svg reach-coverage.svg >reach-coverage.txt");
  both("simulate robot/controller.sense --initial 10,10 --runs 50 --seed 3 -o sim --json >sim.json");
  expect_same_files();
}

// The time-varying rule, the prolonged one with another order, and every export
// format of models and closed loops.
TEST_F(TableSize, RulesAndExportsWriteTheSameFiles) {
  both("-q abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense");
  both("-q expand plant.sense --rule prolonged --delays 2,2 --initial-input 1,1 --initial-state 10,10 -o ncs.sense");
  both(
      "-q expand plant.sense --rule time_varying --sc 1:2 --ca 1:2 --initial-input 1,1 --initial-state 10,10 "
      "-o tv.sense");
  both("-q synthesize ncs.sense --spec generalized_recurrence --target T1 --target T2 -o gr.sense");
  both("-q synthesize tv.sense --spec reach --target T1 -o tv-reach.sense");
  both("verify tv-reach.sense --json >verify-tv.json");
  for (const char* format : {"fsm", "csv", "dot", "graphml"}) {
    const std::string f = format;
    both("-q export plant.sense -f " + f + " -o plant-" + f);
    both("-q export ncs.sense -f " + f + " -o ncs-" + f + " --reachable-from 10,10/q/1,1/1,1 --depth 4");
    both("-q export gr.sense -f " + f + " -o loop-" + f + " --modes --reachable-from 10,10/q/1,1/1,1 --depth 12");
    both("-q export tv-reach.sense -f " + f + " -o tv-loop-" + f +
         " --reachable-from 10,10/q/1/1/1/1/1,1/1,1 --depth 4");
  }
  both("simulate tv-reach.sense --initial 10,10 --runs 20 --seed 4 -o tv-sim --json >tv-sim.json");
  expect_same_files();
}

// The defect of the issue this tier comes from: random codegen held netlist
// nodes of dead BDDs and wrote actions that are no inputs once the table had
// collected. The same C at 2^14 nodes, the default, 2^24 and under stress, and
// that C, compiled, right on every domain state of the expected-actions file.
TEST_F(TableSize, RandomRobotCodeIsTheSameAtEveryTableSizeAndRight) {
  const std::vector<Config> configs = {
      {"default", ""}, {"t14", "--bdd-nodes 16384"}, {"t24", large}, {"small", stressed}};
  everywhere("-q run '" SENSE_EXAMPLES_DIR "/robot.toml' -o robot --no-verify", configs);
  everywhere("-q codegen robot/controller.sense --backend c --name ctrl --determinize random --seed 5 -o gen", configs);
  expect_same_files({"default", "t14", "t24", "small"});
  if (!have("cc")) GTEST_SKIP() << "no C compiler (cc) on this machine";
  const fs::path d = dir / "default";
  ASSERT_EQ(run("-q codegen default/robot/controller.sense --backend c --name ctrl -o expected-code --expected "
                "expected.bin")
                .code,
            0);
  const std::string compile = "cd '" + d.string() +
      "' && cc -std=c99 -O1 -Wall -Wextra -Werror -pedantic -Igen -o check_c '" SENSE_CODEGEN_DIR
      "/check_c.c' gen/ctrl.c -lm >cc.txt 2>&1";
  ASSERT_EQ(std::system(compile.c_str()), 0) << read(d / "cc.txt");
  const std::string check = "cd '" + d.string() + "' && ./check_c ../expected.bin >check.txt 2>&1";
  EXPECT_EQ(std::system(check.c_str()), 0) << read(d / "check.txt");
  EXPECT_NE(read(d / "check.txt").find(": 0 errors"), std::string::npos) << read(d / "check.txt");
}

// Every backend and policy. The random policy is run at 2^14 nodes (collections
// at the default growth) rather than under stress: its netlist has 839,301
// nodes and the stress run of it takes 20 s per backend; the netlist, the part
// that reads BDDs, is the same for every backend and is stressed above.
class TableSizeBackend : public TableSize, public ::testing::WithParamInterface<const char*> {};

TEST_P(TableSizeBackend, EveryPolicyWritesTheSameCode) {
  const std::string backend = GetParam();
  robot();
  for (const char* policy : {"first", "last", "min", "max"}) {
    both("-q codegen robot/controller.sense --backend " + backend + " --name ctrl --vectors 2000 --determinize " +
         policy + " -o gen-" + policy);
  }
  everywhere("-q codegen robot/controller.sense --backend " + backend +
                 " --name ctrl --vectors 2000 --determinize random --seed 5 -o gen-random",
             {{"small", "--bdd-nodes 16384"}, {"large", large}});
  expect_same_files();
}

INSTANTIATE_TEST_SUITE_P(Backends, TableSizeBackend, ::testing::Values("c", "cpp", "vhdl", "verilog", "c-lut"),
                         [](const auto& info) {
                           return std::string(info.param) == "c-lut" ? std::string("c_lut") : std::string(info.param);
                         });

}  // namespace
