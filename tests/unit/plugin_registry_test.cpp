#include <sense/error.hpp>
#include <sense/plugin/plant.hpp>
#include <sense/plugin_registry.hpp>

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace sense {
namespace {

namespace fs = std::filesystem;

const PluginRecord* find(const PluginRegistry& r, const std::string& name) {
  for (const PluginRecord& rec : r.records()) {
    if (rec.name == name) return &rec;
  }
  return nullptr;
}

TEST(PluginRegistry, FindsTheBuiltInPlants) {
  const PluginRegistry registry;
  for (const char* name : {"di", "robot", "tworobots", "jet", "dcdc", "vehicle", "inver"}) {
    const PluginRecord* r = find(registry, name);
    ASSERT_NE(r, nullptr) << name;
    EXPECT_EQ(r->status, PluginRecord::Status::loaded) << name << ": " << r->reason;
  }
  const auto plant = registry.create_as<Plant>(PluginKind::plant, "dcdc");
  EXPECT_EQ(plant->state_dimension(), 2u);
  EXPECT_FALSE(plant->deterministic());
}

TEST(PluginRegistry, ObjectsOutliveTheRegistry) {
  std::shared_ptr<Plant> plant;
  {
    const PluginRegistry registry;
    plant = registry.create_as<Plant>(PluginKind::plant, "robot");
  }
  // The registry (and its handle on the library) is gone; the object keeps the library mapped.
  plant->configure({1, 5, {}}, Options());
  auto eval = plant->evaluator();
  const double x[] = {3, 4}, u[] = {1, -1};
  double next[2];
  eval->post(x, u, next);
  EXPECT_NEAR(next[0], 4, 1e-12);
  EXPECT_NEAR(next[1], 3, 1e-12);
}

// An evaluator keeps its plugin's library loaded after the plant object is gone too.
TEST(PluginRegistry, EvaluatorsOutliveTheirPlant) {
  PlantEvaluatorPtr eval;
  {
    const PluginRegistry registry;
    std::shared_ptr<Plant> plant = registry.create_as<Plant>(PluginKind::plant, "robot");
    plant->configure({1, 5, {}}, Options());
    eval = plant->evaluator();
    EXPECT_TRUE(plant->library());
  }
  const double x[] = {3, 4}, u[] = {-1, 1};
  double next[2];
  eval->post(x, u, next);  // the plugin's code, still mapped
  EXPECT_NEAR(next[0], 2, 1e-12);
  EXPECT_NEAR(next[1], 5, 1e-12);
  eval.reset();  // deleted, then the library goes
}

TEST(PluginRegistry, RefusesBrokenPluginsWithTheReason) {
  PluginSearch search;
  search.paths = {SENSE_FIXTURE_PLUGIN_DIR};
  search.use_default = false;
  search.use_environment = false;
  const PluginRegistry registry(search);
  const PluginRecord* abi = find(registry, "wrongabi");
  ASSERT_NE(abi, nullptr);
  EXPECT_EQ(abi->status, PluginRecord::Status::refused);
  EXPECT_NE(abi->reason.find("ABI version " + std::to_string(SENSE_PLUGIN_ABI_VERSION + 41)), std::string::npos)
      << abi->reason;
  const PluginRecord* nofactory = find(registry, "nofactory");
  ASSERT_NE(nofactory, nullptr);
  EXPECT_NE(nofactory->reason.find("missing the factory symbol"), std::string::npos) << nofactory->reason;
  const PluginRecord* foreign = find(registry, "foreign");
  ASSERT_NE(foreign, nullptr);
  EXPECT_NE(foreign->reason.find("not a sense plugin"), std::string::npos) << foreign->reason;
  try {
    registry.create(PluginKind::plant, "wrongabi");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("refused"), std::string::npos) << e.what();
  }
}

// Regression (issue 19, finding 6): a plugin whose factory throws or returns nothing was an
// internal error (exit 3) that did not name the plugin. It is the plugin's fault: bad input,
// with the plugin's name and file.
TEST(PluginRegistry, AFactoryThatFailsIsNamedWithItsFile) {
  PluginSearch search;
  search.paths = {SENSE_FIXTURE_PLUGIN_DIR};
  search.use_default = false;
  search.use_environment = false;
  const PluginRegistry registry(search);
  for (const auto& [name, what] : std::vector<std::pair<std::string, std::string>>{
           {"throwingfactory", "failed to create its object: no licence file found"},
           {"nullfactory", "created no object of its kind"}}) {
    const PluginRecord* r = find(registry, name);
    ASSERT_NE(r, nullptr) << name;
    EXPECT_EQ(r->status, PluginRecord::Status::loaded) << name;
    try {
      registry.create(PluginKind::plant, name);
      FAIL() << name;
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_EQ(e.category(), ErrorCategory::input) << m;
      EXPECT_NE(m.find("plant plugin '" + name + "'"), std::string::npos) << m;
      EXPECT_NE(m.find("libsense-plant-" + name + ".so"), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  }
}

TEST(PluginRegistry, FirstInTheSearchPathWinsAndTheRestIsShadowed) {
  const fs::path dir = fs::temp_directory_path() / ("sense-plugins-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::copy_file(PluginRegistry::default_directory() / "libsense-plant-di.so", dir / "libsense-plant-di.so",
                fs::copy_options::overwrite_existing);
  PluginSearch search;
  search.paths = {dir};
  search.use_environment = false;  // hermetic: a user's SENSE_PLUGIN_PATH changes the order (issue 19, finding 11)
  const PluginRegistry registry(search);
  int loaded = 0, shadowed = 0;
  for (const PluginRecord& r : registry.records()) {
    if (r.name != "di") continue;
    if (r.status == PluginRecord::Status::loaded) {
      ++loaded;
      EXPECT_EQ(r.path.parent_path(), fs::absolute(dir));
    }
    if (r.status == PluginRecord::Status::shadowed) ++shadowed;
  }
  EXPECT_EQ(loaded, 1);
  EXPECT_EQ(shadowed, 1);
  fs::remove_all(dir);
}

TEST(PluginRegistry, MissingPluginPathIsAnError) {
  PluginSearch search;
  search.paths = {"/no/such/plugin/dir"};
  try {
    PluginRegistry r(search);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
}

TEST(PluginRegistry, SelectionLoadsOnlyTheNamedPlugins) {
  PluginSearch search;
  search.use_environment = false;  // hermetic: the built plugins only
  search.selected = {"di"};
  const PluginRegistry registry(search);
  EXPECT_EQ(find(registry, "di")->status, PluginRecord::Status::loaded);
  EXPECT_EQ(find(registry, "jet")->status, PluginRecord::Status::not_selected);
  EXPECT_THROW(registry.create(PluginKind::plant, "jet"), Error);
  // Regression (issue 19, finding 13): naming a plant deselected every rule and spec too. A kind
  // of which the selection names no plugin stays whole.
  EXPECT_EQ(find(registry, "prolonged")->status, PluginRecord::Status::loaded);
  EXPECT_EQ(find(registry, "reach")->status, PluginRecord::Status::loaded);
  search.selected = {"di", "reach"};
  const PluginRegistry both(search);
  EXPECT_EQ(find(both, "reach")->status, PluginRecord::Status::loaded);
  EXPECT_EQ(find(both, "safety")->status, PluginRecord::Status::not_selected);
  EXPECT_EQ(find(both, "prolonged")->status, PluginRecord::Status::loaded);
}

TEST(Options, ValidationChecksTypesAndFillsDefaults) {
  const std::vector<OptionSpec> schema = {{"gain", OptionType::number, 1.0, "a gain", false},
                                          {"steps", OptionType::integer, std::int64_t{3}, "steps", false},
                                          {"mode", OptionType::text, std::string("fast"), "mode", false}};
  const Options o = Options::validate(schema, {{"gain", std::int64_t{2}}, {"mode", std::string("slow")}}, "test");
  EXPECT_EQ(o.number("gain"), 2.0);
  EXPECT_EQ(o.integer("steps"), 3);
  EXPECT_EQ(o.text("mode"), "slow");
  EXPECT_EQ(Options::validate(schema, {{"steps", std::string("7")}}, "t").integer("steps"), 7);
  EXPECT_THROW(Options::validate(schema, {{"speed", 1.0}}, "test"), Error);
  EXPECT_THROW(Options::validate(schema, {{"steps", 1.5}}, "test"), Error);
  EXPECT_THROW(Options::validate(schema, {{"gain", std::string("fast")}}, "test"), Error);
}

}  // namespace
}  // namespace sense

namespace sense {
namespace {

TEST(Options, TextChoicesAreEnforced) {
  const std::vector<OptionSpec> schema = {{"order", OptionType::text, std::string("a"), "", false, {"a", "b"}}};
  EXPECT_EQ(Options::validate(schema, {{"order", std::string("b")}}, "test").text("order"), "b");
  EXPECT_EQ(Options::validate(schema, {}, "test").text("order"), "a");
  try {
    (void)Options::validate(schema, {{"order", std::string("c")}}, "test");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.category(), ErrorCategory::usage);
    EXPECT_NE(std::string(e.what()).find("option 'order' must be one of a, b (got 'c')"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sense
