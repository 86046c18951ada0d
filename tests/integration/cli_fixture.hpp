#pragma once
// The fixture of the CLI tests: a scratch directory per test, sense-engine run
// in it as a user would (SOURCE_DATE_EPOCH=0), golden-file comparison
// (SENSE_UPDATE_GOLDEN=1 rewrites the golden files).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

// AddressSanitizer reserves terabytes of address space for its shadow: a run under `ulimit -v`
// cannot even start, so the tests of memory limits skip under it (the release run has them).
#if defined(__SANITIZE_ADDRESS__)
#define SENSE_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SENSE_UNDER_ASAN 1
#endif
#endif
#ifndef SENSE_UNDER_ASAN
#define SENSE_UNDER_ASAN 0
#endif

namespace {

namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out, err;
};

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A .sense file without its header and metadata (which carries timings and the creation
// time): its payloads' node tables and its sections, as bytes.
inline std::string payload_bytes(const fs::path& file) {
  const std::string bytes = read(file);
  if (bytes.size() < 40) return "(too short)";
  std::uint64_t metadata = 0;
  for (int i = 0; i < 8; ++i) metadata |= std::uint64_t(static_cast<unsigned char>(bytes[24 + i])) << (8 * i);
  if (metadata > bytes.size() - 40) return "(no payloads)";
  return bytes.substr(32 + metadata, bytes.size() - 32 - metadata - 8);
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    // Hermetic: the engine runs without the user's plugin path or memory limit (issue 19, finding 11).
    ::unsetenv("SENSE_PLUGIN_PATH");
    ::unsetenv("SENSE_MEMORY_LIMIT");
    dir = fs::temp_directory_path() / ("sense-cli-test-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }

  // Runs sense-engine with `args` (shell words) in the test directory.
  Result run(const std::string& args) const { return run_program(SENSE_ENGINE_EXE, args); }

  // Runs `program` with `args` (shell words) in the test directory.
  Result run_program(const std::string& program, const std::string& args) const {
    const std::string cmd = "cd '" + dir.string() + "' && SOURCE_DATE_EPOCH=0 '" + program + "' " + args +
        " >stdout.txt 2>stderr.txt";
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read(dir / "stdout.txt");
    r.err = read(dir / "stderr.txt");
    return r;
  }

  void expect_golden(const std::string& name, const std::string& actual) const {
    const fs::path golden = fs::path(SENSE_GOLDEN_DIR) / name;
    if (std::getenv("SENSE_UPDATE_GOLDEN")) {
      std::ofstream(golden, std::ios::binary) << actual;
      return;
    }
    ASSERT_TRUE(fs::exists(golden)) << golden << " is missing; run with SENSE_UPDATE_GOLDEN=1";
    EXPECT_EQ(actual, read(golden)) << "output differs from " << golden;
  }

  // robot16 behind (2,2) delays under prolonged, with this initial input and state:
  // plant.sense and ncs.sense in the test's folder (the fixtures' common model).
  void expand_robot16(const std::string& initial_input, const std::string& initial_state) const {
    ASSERT_EQ(run("abstract '" SENSE_EXAMPLES_DIR "/robot16.toml' -o plant.sense").code, 0);
    const Result r = run("expand plant.sense --rule prolonged --delays 2,2 --initial-input " + initial_input +
                         " --initial-state " + initial_state + " -o ncs.sense");
    ASSERT_EQ(r.code, 0) << r.err;
  }

  static constexpr const char* robot_targets =
      "set --lb 0,0 --ub 63,63 --eta 1,1 --box 5:15,45:55 --box 45:55,5:15 --name targets -o targets.sense";

  fs::path dir;
};

}  // namespace
