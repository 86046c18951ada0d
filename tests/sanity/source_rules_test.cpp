// Rules of the sources that no compiler checks (docs/architecture.md, "Raw node
// indices"): raw BDD node indices are handled in the files that document why
// they are safe and nowhere else, and nothing turns on variable reordering
// (which would rebuild nodes under every raw index and change every file's
// variable order). A new use must be argued in the architecture notes and added
// here.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <string>

namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every C++ source of the product (not the tests and benches, which may poke at BuDDy).
std::set<std::string> sources_matching(const std::regex& pattern) {
  std::set<std::string> out;
  const fs::path root = SENSE_SOURCE_DIR;
  for (const char* top : {"engine", "apps", "ns3", "plugins", "rules", "specs", "backends", "plants"}) {
    for (const auto& e : fs::recursive_directory_iterator(root / top)) {
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file() || (ext != ".cpp" && ext != ".hpp" && ext != ".h")) continue;
      if (std::regex_search(read(e.path()), pattern)) out.insert(fs::relative(e.path(), root).generic_string());
    }
  }
  return out;
}

TEST(SourceRules, RawNodeIndicesOnlyWhereTheirSafetyIsArgued) {
  // .id() hands out a node index; the others create, reference or collect nodes on raw indices.
  const std::regex raw(
      R"(\.id\(\)|\bbdd_makenode\b|\bbdd_noderesize\b|\bbdd_addref\b|\bbdd_delref\b|\bbdd_gbc\b|\(bdd_ite\))");
  const std::set<std::string> allowed = {
      "engine/src/archive.cpp",  // node_table (writing), bdd_makenode (reading)
      "engine/src/context.cpp",  // reserve_nodes: bdd_noderesize between operations
      "engine/src/detail/bdd_walk.cpp",  // walks of held roots, KeyBuilder's pins, adopt
      "engine/src/detail/buddy_internals.hpp",  // the declarations
      "engine/src/detail/flat_diagram.hpp",  // one walk of a held BDD into an array
      "engine/src/detail/node_fold.hpp",  // the memo that holds its roots
      "engine/src/detail/truth_table.cpp",  // a walk of a held root; the bottom-up build's references
  };
  const std::set<std::string> found = sources_matching(raw);
  for (const std::string& f : found) {
    EXPECT_TRUE(allowed.count(f)) << f << " uses raw BDD node indices; argue why that is safe in "
                                  << "docs/architecture.md (\"Raw node indices\") and list it in this test";
  }
  const std::string doc = read(fs::path(SENSE_SOURCE_DIR) / "docs" / "architecture.md");
  for (const std::string& f : allowed) {
    EXPECT_NE(doc.find(fs::path(f).filename().string()), std::string::npos) << f << " is not in docs/architecture.md";
  }
}

TEST(SourceRules, NothingEnablesVariableReordering) {
  const std::regex reorder(
      R"(\bbdd_(reorder|autoreorder|autoreorder_times|setvarorder|swapvar|varblockall|addvarblock|intaddvarblock)\b|\bfdd_intaddvarblock\b)");
  EXPECT_TRUE(sources_matching(reorder).empty()) << *sources_matching(reorder).begin();
}

// Rules and specifications own their meaning (DESIGN.md 4.3): the engine and the
// CLI read the model's structure and the controller's acceptance condition,
// never the name of the plugin that made them.
TEST(SourceRules, NoStageComparesRuleOrSpecificationNames) {
  const std::string names =
      "safety|reach|persistence|recurrence|generalized_recurrence|prolonged|time_varying|information";
  const std::regex compared("(==|!=)\\s*\"(" + names + ")\"|\"(" + names + ")\"\\s*(==|!=)|\\.(rule|spec)\\s*(==|!=)");
  std::set<std::string> found;
  for (const std::string& f : sources_matching(compared)) {
    if (f.rfind("engine/", 0) == 0 || f.rfind("apps/", 0) == 0 || f.rfind("ns3/", 0) == 0 ||
        f.rfind("plugins/", 0) == 0)
      found.insert(f);
  }
  for (const std::string& f : found) ADD_FAILURE() << f << " compares a rule or specification name";
}

// The dependency directions of docs/architecture.md: apps -> engine <- plugins; the
// engine includes no plugin folder and no app; a plugin folder includes no other
// plugin folder and no engine internals; the CLI no engine internals.
TEST(SourceRules, DependenciesPointTowardsTheEngine) {
  const fs::path root = SENSE_SOURCE_DIR;
  const std::regex include(R"(#\s*include\s*[<"]([^>"]+)[>"])");
  const std::vector<std::string> plugin_folders = {"rules", "specs", "backends", "plants"};
  auto check = [&](const std::string& top, const std::vector<std::string>& forbidden) {
    for (const auto& e : fs::recursive_directory_iterator(root / top)) {
      if (!e.is_regular_file()) continue;
      const std::string ext = e.path().extension().string();
      if (ext != ".cpp" && ext != ".hpp" && ext != ".h") continue;
      const std::string text = read(e.path());
      for (auto it = std::sregex_iterator(text.begin(), text.end(), include); it != std::sregex_iterator(); ++it) {
        const std::string target = (*it)[1];
        for (const std::string& f : forbidden) {
          if (target.rfind(f, 0) == 0 || target.find("/" + f) != std::string::npos) {
            ADD_FAILURE() << fs::relative(e.path(), root).generic_string() << " includes " << target << " (" << top
                          << " must not depend on " << f << ")";
          }
        }
        if (target.rfind("../", 0) == 0) {
          ADD_FAILURE() << fs::relative(e.path(), root).generic_string() << " includes " << target << " across folders";
        }
      }
    }
  };
  check("engine", {"rules/", "specs/", "backends/", "plants/", "apps/", "sense-engine/"});
  for (const std::string& folder : plugin_folders) {
    std::vector<std::string> forbidden = {"detail/", "engine/src/", "apps/", "sense-engine/"};
    for (const std::string& other : plugin_folders) {
      if (other != folder) forbidden.push_back(other + "/");
    }
    check(folder, forbidden);
  }
  check("plugins", {"detail/", "rules/", "specs/", "backends/", "plants/", "apps/"});
  check("apps", {"detail/", "engine/src/", "rules/", "specs/", "backends/", "plants/"});
  check("ns3", {"detail/", "engine/src/", "rules/", "specs/", "backends/", "plants/", "sense-engine/"});
}

}  // namespace
