#pragma once
// The subcommand framework of sense-engine: each command describes its options
// and runs; main() splits argv, dispatches and maps errors to exit codes.
#include "output_folder.hpp"

#include <sense/plugin_registry.hpp>

#include <boost/program_options.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sense::cli {

namespace po = boost::program_options;

inline constexpr std::string_view program = "sense-engine";

struct Globals {
  bool json = false;
  bool quiet = false;  // --quiet: no summaries, only errors (and failures)
  bool progress = false;  // progress bars allowed (not quiet, not --json)
  PluginSearch plugin_search;  // from --plugin-path and --plugins
};

class Command {
 public:
  virtual ~Command() = default;
  virtual std::string_view name() const = 0;
  virtual std::string_view summary() const = 0;
  virtual std::string_view usage() const = 0;  // after "sense-engine NAME "
  virtual std::string_view description() const = 0;  // shown in --help
  // Visible options (printed by --help), hidden ones (positionals) and the positional map.
  virtual void add_options(po::options_description& visible, po::options_description& hidden,
                           po::positional_options_description& positional) = 0;
  virtual int run(const po::variables_map& vm, const Globals& globals) = 0;
  // Appended to --help: e.g. the options of the plugins the command uses.
  virtual std::string extra_help() const { return {}; }
};

// A command's summary on stdout: the JSON object with --json, else the text
// (made only then) unless --quiet.
void print_summary(const Globals& globals, const nlohmann::json& summary, const std::function<std::string()>& text);

// The NCS model file of a controller: the one option `option` names, else the one the
// controller's provenance records (relative to the controller file), else none.
std::optional<std::string> ncs_file_for(const po::variables_map& vm, const char* option,
                                        const nlohmann::json& provenance, const std::string& controller_file);

// The loaded plugins of a kind with their option schemas, for --help.
std::string plugin_options_help(PluginKind kind, const char* heading);

std::vector<std::unique_ptr<Command>> make_commands();
std::unique_ptr<Command> make_dump_command();
std::unique_ptr<Command> make_set_command();
std::unique_ptr<Command> make_abstract_command();
std::unique_ptr<Command> make_merge_command();
std::unique_ptr<Command> make_expand_command();
std::unique_ptr<Command> make_plugins_command();
std::unique_ptr<Command> make_synthesize_command();
std::unique_ptr<Command> make_determinize_command();
std::unique_ptr<Command> make_verify_command();
std::unique_ptr<Command> make_explore_command();
std::unique_ptr<Command> make_coverage_command();
std::unique_ptr<Command> make_export_command();
std::unique_ptr<Command> make_run_command();
std::unique_ptr<Command> make_simulate_command();
std::unique_ptr<Command> make_codegen_command();

// Exit codes (docs/cli.md).
inline constexpr int exit_ok = 0;
inline constexpr int exit_bad_input = 1;
inline constexpr int exit_usage = 2;
inline constexpr int exit_internal = 3;
// `run` only: every stage worked, but the specification cannot be enforced from the problem's
// initial state (the controller is written), or the independent verification failed.
inline constexpr int exit_not_winning = 4;
inline constexpr int exit_verify_failed = 5;

int main(int argc, char** argv);

}  // namespace sense::cli
