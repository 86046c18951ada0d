// Docs are claims: every command and source block of README.md and docs/*.md
// runs or compiles as written, one test per file. Blocks run in the order of
// the file, in a scratch folder that has the repository's examples/, with the
// built sense-engine first on the PATH (the installed one, in $HOME/sense, for
// files that build plugins against it or import the Python module), then Debian's
// tools (python3 is Debian's, not a pyenv shim that comes first in the caller's
// PATH). A comment right before a block says
// what it is when that is not "run" or "check":
//   <!-- doc-test: file PATH -->     the block is that file (a plugin's source,
//                                    its CMakeLists.txt, a problem file) for the
//                                    blocks after it;
//   <!-- doc-test: fragment -->      a piece of a file, shown only;
//   <!-- doc-test: skip REASON -->   a command the test cannot run (it installs
//                                    packages, or is the build this test runs in).
// Unmarked: sh blocks run (bash -e, -o pipefail); cpp and c blocks compile;
// toml blocks parse as TOML, json blocks as JSON; cmake blocks must name their
// file; blocks without a language (diagrams, formulas) are prose.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Block {
  std::string language, marker, body;
  std::size_t line = 0;  // of the opening fence
};

std::vector<Block> blocks_of(const std::string& text) {
  std::vector<Block> out;
  std::size_t line = 0, at = 0;
  std::string previous;
  bool open = false;
  Block current;
  while (at <= text.size()) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    const std::string l = text.substr(at, end - at);
    ++line;
    if (!open && l.rfind("```", 0) == 0) {
      open = true;
      current = Block{l.substr(3), "", "", line};
      const std::regex marker(R"(^<!--\s*doc-test:\s*(.*?)\s*-->$)");
      std::smatch m;
      if (std::regex_match(previous, m, marker)) current.marker = m[1];
    } else if (open && l.rfind("```", 0) == 0) {
      open = false;
      out.push_back(current);
    } else if (open) {
      current.body += l + "\n";
    }
    previous = l;
    at = end + 1;
  }
  return out;
}

std::vector<std::string> markdown_files() {
  std::vector<std::string> out{"README.md"};
  for (const auto& e : fs::directory_iterator(fs::path(SENSE_SOURCE_DIR) / "docs")) {
    if (e.path().extension() == ".md") out.push_back("docs/" + e.path().filename().string());
  }
  std::sort(out.begin() + 1, out.end());
  return out;
}

struct Outcome {
  int code = -1;
  std::string output;
};

Outcome shell(const fs::path& dir, const std::string& command, const std::string& environment) {
  const fs::path log = dir / ".doc-test-output";
  const std::string cmd = "cd '" + dir.string() + "' && " + environment + " bash -c '" + command + "' >'" +
      log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read(log)};
}

std::string tail(const std::string& s, std::size_t n = 3000) {
  return s.size() <= n ? s : "..." + s.substr(s.size() - n);
}

class Docs : public ::testing::TestWithParam<std::string> {};

TEST_P(Docs, EveryBlockRunsOrCompiles) {
  const std::string file = GetParam();
  const std::string text = read(fs::path(SENSE_SOURCE_DIR) / file);
  const std::vector<Block> blocks = blocks_of(text);
  std::string stem = file;
  std::replace(stem.begin(), stem.end(), '/', '-');
  const fs::path dir = fs::temp_directory_path() / ("sense-docs-" + stem + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "home");
  fs::create_directory_symlink(fs::path(SENSE_SOURCE_DIR) / "examples", dir / "examples");

  // Files that build against the installed SDK get an installation in $HOME/sense.
  const bool install = text.find("$HOME/sense") != std::string::npos;
  const fs::path home = dir / "home";
  fs::path bin = fs::path(SENSE_ENGINE_EXE).parent_path();
  fs::path include;
  if (install) {
    const Outcome r =
        shell(dir, "cmake --install \"" SENSE_BUILD_DIR "\" --prefix \"" + (home / "sense").string() + "\"", "");
    ASSERT_EQ(r.code, 0) << r.output;
    bin = home / "sense" / "bin";
    include = home / "sense" / "include";
  }
  // Hermetic: no SENSE_* from the caller, reproducible files. OpenMPI's permission to run as
  // root (CI does) is the environment's, not the guide's (docs/cluster.md).
  const std::string environment =
      "env -u SENSE_PLUGIN_PATH -u SENSE_MEMORY_LIMIT SOURCE_DATE_EPOCH=0 OMPI_ALLOW_RUN_AS_ROOT=1 "
      "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 HOME='" +
      home.string() + "' PATH='" + bin.string() + ":/usr/bin:" + std::getenv("PATH") + "'";
  const std::string includes = include.empty() ? " -I\"" SENSE_SOURCE_DIR "/engine/include\" -I\"" SENSE_SOURCE_DIR
                                                 "/plugins/include\" -I\"" SENSE_BUILD_DIR "/engine/generated\""
                                               : " -I\"" + include.string() + "\"";
  int ran = 0;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const Block& b = blocks[i];
    const std::string where = file + ":" + std::to_string(b.line);
    if (b.marker.rfind("skip", 0) == 0 || b.marker == "fragment") continue;
    if (b.marker.rfind("file ", 0) == 0) {
      const fs::path target = dir / b.marker.substr(5);
      fs::create_directories(target.parent_path());
      std::ofstream(target, std::ios::binary) << b.body;
      if (b.language == "toml") {
        EXPECT_NO_THROW((void)toml::parse(b.body)) << where << ": not TOML";
      }
      continue;
    }
    ASSERT_TRUE(b.marker.empty()) << where << ": unknown doc-test marker '" << b.marker << "'";
    if (b.language == "sh") {
      const fs::path script = dir / (".block-" + std::to_string(i) + ".sh");
      std::ofstream(script) << "set -euo pipefail\n" << b.body;
      const Outcome r = shell(dir, "bash " + script.string(), environment);
      EXPECT_EQ(r.code, 0) << where << ": the commands\n" << b.body << "failed:\n" << tail(r.output);
      ++ran;
    } else if (b.language == "cpp" || b.language == "c") {
      const fs::path source = dir / (".block-" + std::to_string(i) + (b.language == "cpp" ? ".cpp" : ".c"));
      std::ofstream(source) << b.body;
      const std::string compiler = b.language == "cpp" ? "c++ -std=c++20" : "cc -std=c99";
      const Outcome r =
          shell(dir, compiler + " -fsyntax-only -I/usr/include/eigen3" + includes + " " + source.string(), environment);
      EXPECT_EQ(r.code, 0) << where << ": does not compile:\n" << tail(r.output);
      ++ran;
    } else if (b.language == "toml") {
      try {
        (void)toml::parse(b.body);
      } catch (const toml::parse_error& e) {
        ADD_FAILURE() << where << ": not TOML: " << e.description();
      }
    } else if (b.language == "json") {
      EXPECT_FALSE(nlohmann::json::parse(b.body, nullptr, false, true).is_discarded()) << where << ": not JSON";
    } else if (b.language == "cmake") {
      ADD_FAILURE() << where << ": a cmake block must say which file it is (<!-- doc-test: file PATH -->)";
    }
  }
  if (!HasFailure()) fs::remove_all(dir);
  RecordProperty("blocks_run", ran);
}

INSTANTIATE_TEST_SUITE_P(Markdown, Docs, ::testing::ValuesIn(markdown_files()), [](const auto& info) {
  std::string name = info.param;
  for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return name;
});

}  // namespace
