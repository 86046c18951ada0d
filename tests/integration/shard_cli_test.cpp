// `abstract --shard I/K` and `merge` end to end: the merged file's payloads and
// boxes are the single run's byte for byte; bad sets of shards are refused with
// one line and leave no output behind.
#include "cli_fixture.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>

namespace {

// The fixture is the anonymous namespace's Cli of this file: one suite name per fixture class.
class CliShards : public Cli {};

int lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

TEST_F(CliShards, ShardsMergeIntoTheSingleRunsPlantFile) {
  // DC-DC (nondeterministic, no obstacles) and the vehicle (obstacles, 3-D).
  for (const std::string name : {"dcdc", "vehi"}) {
    const std::string problem = std::string(SENSE_EXAMPLES_DIR) + "/" + name + ".toml";
    ASSERT_EQ(run("abstract " + problem + " -o " + name + ".sense -q").code, 0);
    std::string shards;
    for (int i = 0; i < 3; ++i) {
      const std::string part = name + "-" + std::to_string(i) + ".sense";
      const Result r = run("abstract " + problem + " --shard " + std::to_string(i) + "/3 -j " +
                           std::to_string(1 + i % 2) + " -o " + part + " --json");
      ASSERT_EQ(r.code, 0) << r.err;
      const auto j = nlohmann::json::parse(r.out);
      EXPECT_EQ(j.at("shard").at("index"), i);
      EXPECT_EQ(j.at("shard").at("count"), 3);
      shards = part + " " + shards;  // last to first: the order does not matter
    }
    const Result m = run("merge " + shards + "-o " + name + "-merged.sense --json");
    ASSERT_EQ(m.code, 0) << m.err;
    const auto j = nlohmann::json::parse(m.out);
    EXPECT_EQ(j.at("shards"), 3);
    EXPECT_TRUE(payload_bytes(dir / (name + ".sense")) == payload_bytes(dir / (name + "-merged.sense"))) << name;
    const Result d = run("dump " + name + "-merged.sense --json");
    ASSERT_EQ(d.code, 0);
    EXPECT_EQ(nlohmann::json::parse(d.out).at("kind"), "plant");
    // A merged plant file is a plant file: expand takes it.
    EXPECT_EQ(run("expand " + name + "-merged.sense --rule prolonged --delays 2,2 -o " + name + ".ncs -q").code, 0);
  }
}

TEST_F(CliShards, BadShardSetsAreOneLineAndLeaveNoOutput) {
  const std::string problem = std::string(SENSE_EXAMPLES_DIR) + "/robot16.toml";
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(
        run("abstract " + problem + " --shard " + std::to_string(i) + "/3 -o s" + std::to_string(i) + ".sense -q").code,
        0);
  }
  const auto refused = [&](const std::string& args, const std::string& says) {
    const Result r = run("merge " + args + " -o out.sense");
    EXPECT_EQ(r.code, 1) << args << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out.sense")) << args;
  };
  refused("s0.sense s2.sense", "shard 1/3 is missing (given: 0/3, 2/3)");
  refused("s0.sense s1.sense s1.sense s2.sense", "shard 1/3 is given twice: s1.sense and s1.sense");
  ASSERT_EQ(run("abstract " + problem + " -o whole.sense -q").code, 0);
  refused("s0.sense whole.sense s1.sense s2.sense", "whole.sense: not a shard");
  ASSERT_EQ(run("abstract " + std::string(SENSE_EXAMPLES_DIR) + "/di.toml --shard 1/3 -o di1.sense -q").code, 0);
  refused("s0.sense di1.sense s2.sense", "another layout");
  // An existing output survives a refused merge untouched.
  std::ofstream(dir / "out.sense") << "keep";
  EXPECT_EQ(run("merge s0.sense -o out.sense").code, 1);
  EXPECT_EQ(read(dir / "out.sense"), "keep");
  // A shard is no plant model.
  const Result e = run("expand s0.sense --rule prolonged --delays 2,2 -o n.sense");
  EXPECT_EQ(e.code, 1);
  EXPECT_NE(e.err.find("sense-engine merge"), std::string::npos) << e.err;
  // Usage errors: exit 2.
  for (const std::string bad : {"3/3", "1", "a/3", "0/0", "-1/3", "1/"}) {
    const Result r = run("abstract " + problem + " --shard " + bad + " -o x.sense");
    EXPECT_EQ(r.code, 2) << bad << r.err;
    EXPECT_NE(r.err.find("--shard"), std::string::npos) << r.err;
  }
  EXPECT_EQ(run("merge -o x.sense").code, 2);
  EXPECT_FALSE(fs::exists(dir / "x.sense"));
}

}  // namespace
