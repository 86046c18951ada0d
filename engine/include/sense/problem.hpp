#pragma once
// Problem files (TOML, docs/problem-file.md): the plant (a plugin with
// options, or dynamics and growth bound as expressions), sampling, the state
// and input grids, obstacles removed from the state set, and named sets for
// the later stages.
#include <sense/delay_bounds.hpp>
#include <sense/export.hpp>
#include <sense/grid.hpp>
#include <sense/layout.hpp>
#include <sense/set.hpp>
#include <sense/plugin/options.hpp>
#include <sense/plugin/plant.hpp>

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sense {

class PluginRegistry;

struct Box {
  std::vector<std::pair<double, double>> intervals;  // one [lo, hi] per axis, user units
};

struct NamedSet {
  std::string name;
  std::vector<Box> boxes;  // the union of these (none with `where`: the whole grid)
  BoxMode mode = BoxMode::outer;
  // A condition on the cell centre (muparser over x0.., eta0.., z0..): of the cells the boxes
  // give, those where it is non-zero (SCOTS's target lambdas, e.g. the aircraft's).
  std::string where;
};

struct ExpressionPlantSpec {
  std::vector<std::string> dynamics;  // dx_i/dt (or x_i' for maps), over x0.., u0.., constants
  bool one_step_map = false;
  std::map<std::string, double> constants;
  std::string growth = "none";  // none | radius | matrix
  std::vector<std::string> radius;  // growth = radius: r_i' over r0.., u0.., constants, tau
  std::vector<std::vector<std::string>> matrix;  // growth = matrix: dr/dt = L(u) r
};

struct PlantSpec {
  std::string plugin;  // empty: an expression plant
  std::map<std::string, OptionValue> options;
  ExpressionPlantSpec expressions;
};

// The specifications the host plays itself, on the product of the model with
// an automaton (docs/specs.md, "LTL and automata"): `--spec ltl` (a formula)
// and `--spec automaton` (an HOA file). Every other name is a plugin's.
enum class HostSpecification { none, ltl, automaton };
inline constexpr std::string_view ltl_specification = "ltl";
inline constexpr std::string_view automaton_specification = "automaton";
SENSE_API HostSpecification host_specification(std::string_view spec) noexcept;

// The later stages of `run`: the network, the rule, the initial state, the specification.
struct PipelineSpec {
  std::optional<DelayBounds> delays;
  std::string rule = "prolonged";
  std::map<std::string, OptionValue> rule_options;
  std::optional<std::vector<double>> initial_state;  // x0, user units
  std::optional<std::vector<double>> initial_input;  // u0, user units
  std::string spec;  // empty: no synthesis; "ltl" / "automaton" for [spec] ltl / hoa
  std::string formula;  // spec ltl: the formula
  std::filesystem::path hoa_file;  // spec automaton: the HOA file (relative paths from the problem file's folder)
  std::vector<std::string> targets, avoid;  // set names
  std::optional<std::string> safe;
  std::map<std::string, OptionValue> spec_options;
};

struct SENSE_API Problem {
  std::filesystem::path file;
  std::string name;
  std::string description;
  PlantSettings sampling;
  PlantSpec plant;
  Grid states;
  Grid inputs;
  std::vector<NamedSet> obstacles;  // removed from the state set before the abstraction (OUTER)
  std::vector<NamedSet> sets;  // targets, safe sets, avoid sets for later stages
  PipelineSpec pipeline;
  std::vector<std::string> warnings;

  const NamedSet* find_set(std::string_view name) const;
};

// Throws sense::Error naming the file, the key and (for syntax errors) the
// line and column.
SENSE_API Problem load_problem(const std::filesystem::path& file);
SENSE_API Problem parse_problem(std::string_view text, const std::filesystem::path& name);

// One flag per state grid point: removed by an obstacle (SCOTS OUTER).
SENSE_API std::vector<bool> removed_cells(const Problem& problem);
// The cells of a named set on `ref`'s grid.
SENSE_API Set cells_of(const NamedSet& set, std::shared_ptr<const Layout> layout, SlotRef ref);
// Whether the set holds a cell of the grid, its `where` included (no BDD: the candidates are
// tested until one meets the condition).
SENSE_API bool holds_a_cell(const NamedSet& set, const Grid& grid);

// The configured plant: a plugin from the registry or an expression plant.
SENSE_API std::shared_ptr<Plant> make_plant(const Problem& problem, const PluginRegistry& registry);
SENSE_API std::shared_ptr<Plant> make_expression_plant(const ExpressionPlantSpec& spec, std::size_t state_dimension,
                                                       std::size_t input_dimension, const PlantSettings& sampling,
                                                       const std::string& where);

}  // namespace sense
