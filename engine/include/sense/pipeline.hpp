#pragma once
// The pipeline as functions (DESIGN.md 1): abstract (problem -> plant model),
// expand (plant model -> NCS model, by a rule plugin), synthesize (NCS model ->
// controller, by a specification plugin). The CLI's commands, `run`, the
// benches and any binding call these; each file stage writes its artifact
// (with the provenance chain: which files it was made from) and returns its
// summary, the --json object of its command (docs/cli.md).
#include <sense/abstraction.hpp>
#include <sense/controller.hpp>
#include <sense/export.hpp>
#include <sense/game.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/options.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>

#include <nlohmann/json.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sense {

// The NCS model of `plant` by rule plugin `rule`, recorded as the host records
// it (record_expansion). Throws sense::Error for an unknown rule, bad options or
// delays the rule refuses, and for a model that contradicts its own structure.
SENSE_API NcsModel expand_model(const PluginRegistry& registry, const PlantModel& plant, const std::string& rule,
                                const DelayBounds& delays, const std::optional<std::vector<std::uint64_t>>& u0,
                                const std::map<std::string, OptionValue>& rule_options);

// What a problem's pipeline names, checked before any stage runs: its plugins and their
// options, and targets that hold a cell of the grid. A typo in the rule or spec is one line at
// once, not after minutes of abstraction.
SENSE_API void check_pipeline(const Problem& problem, const PluginRegistry& registry);

struct AbstractStage {
  const Problem& problem;
  std::string output;
  AbstractionOptions options;
};
SENSE_API nlohmann::json run_abstract(const AbstractStage& stage, const PluginRegistry& registry);

struct ExpandStage {
  std::string plant_file;
  std::string rule;
  DelayBounds delays;
  std::map<std::string, OptionValue> rule_options;
  std::optional<std::vector<double>> initial_input;  // u0, user units
  std::optional<std::vector<double>> initial_state;  // x0, user units (needs u0)
  bool monolithic = false;
  std::string output;
  std::string recorded_plant_file;  // the plant file as the provenance names it (empty: plant_file)
};
SENSE_API nlohmann::json run_expand(const ExpandStage& stage, const PluginRegistry& registry);

struct SynthesizeStage {
  std::string ncs_file;
  std::string spec;  // a specification plugin, or "ltl" (formula) or "automaton" (hoa_file): docs/specs.md
  std::string formula;  // spec ltl: the LTL formula over the model's set names
  std::string hoa_file;  // spec automaton: a deterministic automaton, HOA v1
  std::vector<std::string> targets, avoid;  // set names of the model, or boxes "lo:hi,lo:hi"
  std::optional<std::string> safe;
  std::map<std::string, OptionValue> spec_options;
  std::optional<std::vector<double>> initial_state;  // x0 (the model's u0): overrides the file's initial state
  GameEngine engine = GameEngine::automatic;
  std::string output;
  std::string recorded_ncs_file;  // the model file as the provenance names it (empty: ncs_file)
};
SENSE_API nlohmann::json run_synthesize(const SynthesizeStage& stage, const PluginRegistry& registry);

}  // namespace sense
