#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>

#include "test_util.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace sense {
namespace {

using test::message_of;

const char* minimal = R"(
tau = 0.3
[plant]
plugin = "di"
[states]
lb = [0.6, 0.3]
ub = [3.4, 3.3]
eta = [0.2, 0.3]
[inputs]
lb = [0]
ub = [1]
eta = [0.3]
)";

TEST(Problem, EveryExampleLoadsAndItsPlantIsMade) {
  const PluginRegistry registry;
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(SENSE_EXAMPLES_DIR)) {
    if (entry.path().extension() != ".toml") continue;
    ++files;
    const Problem p = load_problem(entry.path());
    EXPECT_TRUE(p.warnings.empty()) << entry.path();
    const auto plant = make_plant(p, registry);
    EXPECT_EQ(plant->state_dimension(), p.states.dimension()) << entry.path();
  }
  EXPECT_GE(files, 11);
}

TEST(Problem, ReadsGridsSamplingAndSets) {
  const Problem p =
      parse_problem(std::string(minimal) + "[sets.T]\nbox = [[2.4, 3.4], [1.5, 3.3]]\nmode = \"inner\"\n", "mini.toml");
  EXPECT_EQ(p.name, "mini");
  EXPECT_EQ(p.sampling.tau, 0.3);
  EXPECT_EQ(p.sampling.nint, 5);
  EXPECT_EQ(p.states.axis(0).first, 0.6000000000000001);
  ASSERT_NE(p.find_set("T"), nullptr);
  EXPECT_EQ(p.find_set("T")->mode, BoxMode::inner);
}

TEST(Problem, SyntaxErrorsNameFileLineAndColumn) {
  const std::string m = message_of([] { parse_problem("tau = 0.3\n[plant\nplugin = 1\n", "bad.toml"); });
  EXPECT_EQ(m.rfind("bad.toml:2:", 0), 0u) << m;
}

TEST(Problem, BadKeysAndValuesAreNamed) {
  const std::string base = minimal;
  EXPECT_NE(message_of([&] { parse_problem("speed = 3\n" + base, "p.toml"); }).find("p.toml: speed: unknown key"),
            std::string::npos);
  EXPECT_NE(message_of([] { parse_problem("[plant]\nplugin = \"di\"\n", "p.toml"); }).find("tau"), std::string::npos);
  std::string bad_grid = base;
  bad_grid.replace(bad_grid.find("ub = [1]"), 8, "ub = [-1]");
  EXPECT_NE(
      message_of([&] { parse_problem(bad_grid, "p.toml"); }).find("p.toml: inputs: grid dimension 0: upper bound"),
      std::string::npos);
  EXPECT_NE(message_of([&] {
              parse_problem(base + "[sets.T]\nbox = [[1, 2]]\n", "p.toml");
            }).find("the box has 1 intervals, the state grid 2 dimensions"),
            std::string::npos);
  EXPECT_NE(message_of([&] {
              parse_problem(base + "[sets.T]\nbox = [[1, 2], [3, 4]]\nmode = \"middle\"\n", "p.toml");
            }).find("sets.T.mode"),
            std::string::npos);
}

// A set's `where`: the cells of its box (or grid) whose centre meets the condition, against
// a loop over the grid written here; errors name the key and the position.
TEST(Problem, SetConditionsKeepTheCellsWhoseCentreMeetsThem) {
  const std::string base = minimal;
  const Problem p = parse_problem(base +
                                      "[sets.A]\nwhere = \"x1 <= x0 - eta0/2 && z1 == 0\"\n"
                                      "[sets.B]\nbox = [[1, 3], [0.3, 3.3]]\nwhere = \"sin(x0*x1) > 0\"\n",
                                  "w.toml");
  const auto layout = test::plant_layout(p.states, p.inputs);
  const Grid& g = p.states;
  for (const char* name : {"A", "B"}) {
    const Set cells = cells_of(*p.find_set(name), layout, {0, Copy::current});
    std::uint64_t expected = 0;
    for (std::uint64_t i = 0; i < g.axis(0).points; ++i) {
      for (std::uint64_t j = 0; j < g.axis(1).points; ++j) {
        const double x0 = g.axis(0).value(i), x1 = g.axis(1).value(j);
        const bool in = std::string(name) == "A"
            ? x1 <= x0 - g.axis(0).eta / 2
            : (x0 + g.axis(0).radius() >= 1 - 1e-12 && x0 - g.axis(0).radius() <= 3 + 1e-12 && std::sin(x0 * x1) > 0);
        expected += in;
        EXPECT_EQ(cells.contains(std::vector<std::uint64_t>{i, j}), in) << name << " at " << x0 << ", " << x1;
      }
    }
    EXPECT_EQ(cells.count(), Count(expected)) << name;
    EXPECT_GT(expected, 0u) << name;
  }
  EXPECT_EQ(message_of([&] { parse_problem(base + "[sets.C]\nwhere = \"x0 + * 2\"\n", "w.toml"); }),
            "w.toml: sets.C.where: Unexpected operator \"*\" at position 6 of 'x0 + * 2'");
  EXPECT_NE(message_of([&] { parse_problem(base + "[sets.C]\nwhere = \"x7 > 0\"\n", "w.toml"); }).find("sets.C.where"),
            std::string::npos);
}

// Found by fuzz_problem (issue 19): a constant muparser refuses (`0 = 0.1`, `"a b"`, a very long
// name) threw muparser's own exception, which is no std::exception, and aborted the CLI.
TEST(Problem, ConstantsWithNamesNoParserTakesAreRefused) {
  const std::string plant = "tau = 0.3\n[plant]\ndynamics = [\"x1\", \"u0\"]\nconstants = { ";
  const std::string grids =
      " }\n[states]\nlb = [0, 0]\nub = [1, 1]\neta = [0.5, 0.5]\n[inputs]\nlb = [0]\nub = [1]\neta = [1]\n";
  for (const std::string& name : std::vector<std::string>{"0", "\"a b\"", std::string(200, 'c'), "x0", "tau"}) {
    const std::string m = message_of([&] { parse_problem(plant + name + " = 0.1" + grids, "c.toml"); });
    EXPECT_NE(m.find("c.toml: plant.constants."), std::string::npos) << name << ": " << m;
  }
  const Problem ok = parse_problem(plant + "gain_2 = 0.1" + grids, "c.toml");
  EXPECT_EQ(ok.plant.expressions.constants.at("gain_2"), 0.1);
}

// Found by fuzz_problem (issue 19): `nint = 2.7e27` went through toml++'s float-to-integer
// conversion, undefined behaviour beyond the range of int64. A float is no RK4 step count.
TEST(Problem, AFloatStepCountIsRefused) {
  std::string text = minimal;
  text.replace(text.find("tau = 0.3"), 9, "tau = 0.3\nnint = 2.7e27");
  EXPECT_NE(message_of([&] { parse_problem(text, "n.toml"); }).find("n.toml: nint: expected a positive integer"),
            std::string::npos);
  text.replace(text.find("2.7e27"), 6, "5.0");
  EXPECT_NE(message_of([&] { parse_problem(text, "n.toml"); }).find("nint"), std::string::npos);
}

TEST(Problem, ObstaclesOutsideTheDomainWarn) {
  const Problem p = parse_problem(std::string(minimal) + "[[obstacles]]\nbox = [[10, 11], [0, 1]]\n", "p.toml");
  ASSERT_EQ(p.warnings.size(), 1u);
  EXPECT_NE(p.warnings[0].find("outside the state grid"), std::string::npos);
}

TEST(Problem, PlantErrors) {
  const PluginRegistry registry;
  std::string unknown = minimal;
  unknown.replace(unknown.find("\"di\""), 4, "\"warp-drive\"");
  EXPECT_NE(message_of([&] {
              make_plant(parse_problem(unknown, "p.toml"), registry);
            }).find("unknown plant plugin 'warp-drive'"),
            std::string::npos);
  std::string robot = minimal;
  robot.replace(robot.find("\"di\""), 4, "\"tworobots\"");
  EXPECT_NE(message_of([&] { make_plant(parse_problem(robot, "p.toml"), registry); }).find("4 state dimensions"),
            std::string::npos);
  std::string option = minimal;
  option.replace(option.find("plugin = \"di\""), 13, "plugin = \"jet\"\noptions = { omega = 2 }");
  EXPECT_NE(message_of([&] { make_plant(parse_problem(option, "p.toml"), registry); }).find("unknown option 'omega'"),
            std::string::npos);
  // Expression plants: the key and the position of a parse error.
  std::string expr = minimal;
  expr.replace(expr.find("plugin = \"di\""), 13, "dynamics = [\"x1\", \"u0 + * 2\"]");
  const std::string m = message_of([&] { make_plant(parse_problem(expr, "p.toml"), registry); });
  EXPECT_NE(m.find("plant.dynamics[1]"), std::string::npos) << m;
  EXPECT_NE(m.find("position"), std::string::npos) << m;
  std::string count = minimal;
  count.replace(count.find("plugin = \"di\""), 13, "dynamics = [\"x1\"]");
  EXPECT_NE(message_of([&] { make_plant(parse_problem(count, "p.toml"), registry); }).find("1 expressions"),
            std::string::npos);
  std::string unknown_var = minimal;
  unknown_var.replace(unknown_var.find("plugin = \"di\""), 13, "dynamics = [\"x1\", \"u7\"]");
  EXPECT_NE(message_of([&] { make_plant(parse_problem(unknown_var, "p.toml"), registry); }).find("plant.dynamics[1]"),
            std::string::npos);
}

}  // namespace
}  // namespace sense

namespace sense {
namespace {

// Regression (issue 19, finding 2): a problem's name becomes the folder out/<name> of `run`;
// "../../../x", an absolute path or "" wrote anywhere. Only a plain file name is accepted.
TEST(Problem, ANameIsOnePlainFileName) {
  for (const char* bad : {"../../../x", "/tmp/abs", "a/b", "", "..", ".", "a\\b"}) {
    const std::string text = fmt::format("name = \"{}\"\n{}", bad, minimal);
    const std::string m = message_of([&] { parse_problem(text, "p.toml"); });
    EXPECT_NE(m.find("p.toml: name: '"), std::string::npos) << bad << ": " << m;
    EXPECT_NE(m.find("is not a plain file name"), std::string::npos) << bad << ": " << m;
  }
  EXPECT_EQ(parse_problem(std::string("name = \"robot-2.v1\"\n") + minimal, "p.toml").name, "robot-2.v1");
}

}  // namespace
}  // namespace sense
