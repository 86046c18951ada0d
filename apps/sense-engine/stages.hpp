#pragma once
// The pipeline stages as functions (abstract, expand, synthesize): the
// one-stage commands and `run` call the same code. Each writes its artifact
// and returns its summary (the --json object of its command).
#include <sense/abstraction.hpp>
#include <sense/controller.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/options.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>

#include <nlohmann/json.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sense::cli {

struct AbstractStage {
  const Problem& problem;
  std::string output;
  AbstractionOptions options;
};
nlohmann::json run_abstract(const AbstractStage& stage, const PluginRegistry& registry);
std::string abstract_table(const nlohmann::json& summary);

struct ExpandStage {
  std::string plant_file;
  std::string rule;
  DelayBounds delays;
  std::map<std::string, OptionValue> rule_options;
  std::optional<std::vector<double>> initial_input;  // u0, user units
  std::optional<std::vector<double>> initial_state;  // x0, user units (needs u0)
  bool monolithic = false;
  std::string output;
};
nlohmann::json run_expand(const ExpandStage& stage, const PluginRegistry& registry);
std::string expand_table(const nlohmann::json& summary);

struct SynthesizeStage {
  std::string ncs_file;
  std::string spec;
  std::vector<std::string> targets, avoid;  // set names of the model, or boxes "lo:hi,lo:hi"
  std::optional<std::string> safe;
  std::map<std::string, OptionValue> spec_options;
  std::optional<std::vector<double>> initial_state;  // x0 (the model's u0): overrides the file's initial state
  std::string output;
};
nlohmann::json run_synthesize(const SynthesizeStage& stage, const PluginRegistry& registry);
std::string synthesize_table(const nlohmann::json& summary);

// The coverage picture of a controller over axes (ax, ay) of x1 (command_coverage.cpp).
struct CoveragePicture {
  std::string terminal, legend, svg;
  std::uint64_t cells = 0, free_cells = 0, winning_cells = 0;
  bool from_initial = false;  // winning = from the initial NCS state of each x0
};
CoveragePicture coverage_picture(const Controller& controller, std::size_t ax, std::size_t ay, std::optional<std::size_t> mode);

// "KEY=VALUE" options of --rule-option / --spec-option.
std::map<std::string, OptionValue> key_values(const std::vector<std::string>& given, const char* option);

}  // namespace sense::cli
