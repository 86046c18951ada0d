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
#include <string>
#include <string_view>

namespace sense::cli {
namespace {

// "I/K" with 0 <= I < K.
AbstractionShard parse_shard(const std::string& text) {
  const auto bad = [&] {
    return Error(fmt::format("--shard '{}': give I/K, the part I (from 0) of K parts, e.g. 0/4", text),
                 ErrorCategory::usage);
  };
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == text.size()) throw bad();
  const auto number = [&](std::string_view digits) {
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string_view::npos) throw bad();
    return static_cast<unsigned>(std::stoul(std::string(digits)));
  };
  const AbstractionShard shard{number(std::string_view(text).substr(0, slash)),
                               number(std::string_view(text).substr(slash + 1))};
  if (shard.count == 0) throw Error(fmt::format("--shard '{}': K must be at least 1", text), ErrorCategory::usage);
  if (shard.index >= shard.count) {
    throw Error(fmt::format("--shard '{}': the part runs from 0 to {}", text, shard.count - 1), ErrorCategory::usage);
  }
  return shard;
}

class AbstractCommand final : public Command {
 public:
  std::string_view name() const override { return "abstract"; }
  std::string_view summary() const override { return "abstract the plant of a problem file into a symbolic model"; }
  std::string_view usage() const override { return "PROBLEM.toml -o plant.sense [options]"; }
  std::string_view description() const override {
    return "Computes the plant's finite abstraction as SCOTS v0.2 does (growth bound, lround indexing,\n"
           "pairs leaving the grid or touching a removed cell dropped), on several threads, and writes\n"
           "it with the state set and the problem's named sets as a .sense file of kind 'plant'.\n"
           "With --shard I/K it abstracts the I-th of K parts of the state grid (contiguous ranges\n"
           "holding equal numbers of kept states) into a file of kind 'plant-shard'; run the K parts\n"
           "anywhere (a job array), then `sense-engine merge` writes the plant file a single run\n"
           "would have written.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("output,o", po::value<std::string>()->required()->value_name("FILE"), "the plant model to write")
        ("threads,j", po::value<unsigned>()->default_value(0)->value_name("N"), "worker threads (0: all cores)")
        ("construction", po::value<std::string>()->default_value("auto")->value_name("HOW"),
         "relation BDD from the boxes: auto, transitions (a key per transition) or bounds (a key per pair)")
        ("shard", po::value<std::string>()->value_name("I/K"),
         "abstract only part I of K (0 <= I < K) and write it as a plant-shard file; "
         "`sense-engine merge` combines the K parts (docs/cluster.md)");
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
    if (vm.count("shard")) stage.options.shard = parse_shard(vm["shard"].as<std::string>());
    const nlohmann::json j = run_abstract(stage, registry);
    print_summary(globals, j, [&] {
      return fmt::format("{}: {} of '{}' written to {}\n", program,
                         stage.options.shard ? "one shard of the plant abstraction" : "plant abstraction", problem.name,
                         stage.output) +
          abstract_table(j);
    });
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_abstract_command() { return std::make_unique<AbstractCommand>(); }

}  // namespace sense::cli
