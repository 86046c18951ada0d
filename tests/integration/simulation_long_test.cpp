// The two-robots example end to end: synthesis, verify, and 1,000 seeded
// simulations (about two minutes: a test executable of its own with a longer
// timeout).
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

}  // namespace
