// sense-engine abstract PROBLEM.toml -o plant.sense: the plant abstraction.
#include "cli.hpp"
#include "stages.hpp"
#include "text.hpp"

#include <sense/abstraction.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/plant_model.hpp>
#include <sense/problem.hpp>

#include <fmt/format.h>

#include <iostream>

namespace sense::cli {
namespace {

class AbstractCommand final : public Command {
 public:
  std::string_view name() const override { return "abstract"; }
  std::string_view summary() const override { return "abstract the plant of a problem file into a symbolic model"; }
  std::string_view usage() const override { return "PROBLEM.toml -o plant.sense [options]"; }
  std::string_view description() const override {
    return "Computes the plant's finite abstraction as SCOTS v0.2 does (growth bound, lround indexing,\n"
           "pairs leaving the grid or touching a removed cell dropped), on several threads, and writes\n"
           "it with the state set and the problem's named sets as a .sense file of kind 'plant'.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("output,o", po::value<std::string>()->required()->value_name("FILE"), "the plant model to write")
        ("threads,j", po::value<unsigned>()->default_value(0)->value_name("N"), "worker threads (0: all cores)")
        ("construction", po::value<std::string>()->default_value("auto")->value_name("HOW"),
         "relation BDD from the boxes: auto, transitions (a key per transition) or bounds (a key per pair)");
    // clang-format on
    hidden.add_options()("problem", po::value<std::string>()->required(), "the problem file");
    positional.add("problem", 1);
  }

  std::string extra_help() const override {
    return plugin_options_help(PluginKind::plant, "Plant plugins ([plant] plugin) and their options ([plant] options)");
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const Problem problem = load_problem(vm["problem"].as<std::string>());
    for (const std::string& w : problem.warnings) log::warning(w);
    const PluginRegistry registry(globals.plugin_search);
    AbstractStage stage{problem, vm["output"].as<std::string>(), {}};
    stage.options.threads = vm["threads"].as<unsigned>();
    stage.options.progress = globals.progress;
    const std::string how = vm["construction"].as<std::string>();
    if (how == "transitions")
      stage.options.construction = BulkConstruction::transitions;
    else if (how == "bounds")
      stage.options.construction = BulkConstruction::bounds;
    else if (how != "auto")
      throw Error("--construction must be auto, transitions or bounds", ErrorCategory::usage);
    const nlohmann::json j = run_abstract(stage, registry);
    print_summary(globals, j, [&] {
      return fmt::format("{}: plant abstraction of '{}' written to {}\n", program, problem.name, stage.output) +
          abstract_table(j);
    });
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_abstract_command() { return std::make_unique<AbstractCommand>(); }

}  // namespace sense::cli
