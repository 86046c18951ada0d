// sense-engine-mpi under mpirun: the ranks' shards merged on rank 0 give the plant file of
// one `sense-engine abstract`, byte for byte in its payloads; errors are one report.
#include "cli_fixture.hpp"

#include <nlohmann/json.hpp>

namespace {

class Mpi : public Cli {
 protected:
  // OpenMPI refuses root without the flag (CI runs as root); --oversubscribe allows more ranks
  // than cores.
  Result mpirun(int ranks, const std::string& args) const {
    return run_program(
        SENSE_MPIEXEC,
        "--allow-run-as-root --oversubscribe -np " + std::to_string(ranks) + " '" + SENSE_MPI_EXE + "' " + args);
  }
};

TEST_F(Mpi, RanksGiveTheSingleProcessPlantFile) {
  for (const auto& [name, ranks] : std::vector<std::pair<std::string, int>>{{"dcdc", 2}, {"dcdc", 3}, {"vehi", 2}}) {
    const std::string problem = std::string(SENSE_EXAMPLES_DIR) + "/" + name + ".toml";
    ASSERT_EQ(run("abstract " + problem + " -o single.sense -q").code, 0);
    const Result r = mpirun(ranks, "abstract " + problem + " -o ranks.sense --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("ranks"), ranks);
    EXPECT_EQ(j.at("shards"), ranks);
    EXPECT_TRUE(payload_bytes(dir / "single.sense") == payload_bytes(dir / "ranks.sense")) << name << " on " << ranks;
    const Result d = run("dump ranks.sense --json");
    EXPECT_EQ(nlohmann::json::parse(d.out).at("kind"), "plant");
  }
}

TEST_F(Mpi, ErrorsAreReportedOnceAndWriteNothing) {
  const Result r = mpirun(2, "abstract missing.toml -o out.sense");
  EXPECT_EQ(r.code, 1) << r.err;
  const std::string said = "sense-engine-mpi abstract: 'missing.toml' does not exist";
  ASSERT_NE(r.err.find(said), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(said, r.err.find(said) + 1), std::string::npos) << "reported twice: " << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.sense"));
  const Result usage = mpirun(2, "abstract");
  EXPECT_EQ(usage.code, 2) << usage.err;
  EXPECT_NE(usage.err.find("a problem file is required"), std::string::npos) << usage.err;
  const Result help = mpirun(1, "--help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("mpirun -np K sense-engine-mpi abstract"), std::string::npos);
}

}  // namespace
