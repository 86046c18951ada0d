// sense-engine expand plant.sense --rule R --delays ...: the NCS model.
#include "cli.hpp"
#include "stages.hpp"
#include "text.hpp"

#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/rule.hpp>

#include <fmt/format.h>

#include <chrono>
#include <iostream>
#include <limits>
#include <map>

namespace sense::cli {
namespace {

class ExpandCommand final : public Command {
 public:
  std::string_view name() const override { return "expand"; }
  std::string_view summary() const override { return "expand a plant model into the networked system's model"; }
  std::string_view usage() const override {
    return "plant.sense --rule NAME --sc N --ca M -o ncs.sense [options]  (or --delays N,M)";
  }
  std::string_view description() const override {
    return "Applies a construction rule (a plugin: prolonged, time_varying, ...) to a plant model and writes\n"
           "the NCS model in its partitioned form (valid states C, plant step G, shift) as a file of kind\n"
           "'ncs'. Delays count sampling periods: --sc N --ca M for constant delays, --sc MIN:MAX --ca MIN:MAX\n"
           "for ranges; --delays N,M (or Nmin:Nmax,Mmin:Mmax) says the same in one option.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("rule", po::value<std::string>()->required()->value_name("NAME"), "the construction rule")
        ("sc", po::value<std::string>()->value_name("N"), "sensor-to-controller delay: N or MIN:MAX periods")
        ("ca", po::value<std::string>()->value_name("M"), "controller-to-actuator delay: M or MIN:MAX periods")
        ("delays", po::value<std::string>()->value_name("D"), "both at once: N,M or Nmin:Nmax,Mmin:Mmax")
        ("rule-option", po::value<std::vector<std::string>>()->composing()->value_name("KEY=VALUE"),
         "an option of the rule (repeatable; see sense-engine plugins --options)")
        ("initial-input", po::value<std::string>()->value_name("U0"),
         "the action kept while the controller has no measurement (user units)")
        ("initial-state", po::value<std::string>()->value_name("X0"), "store the initial NCS state of x0 (needs --initial-input)")
        ("monolithic", "also store the monolithic relation (for exports and checks)")
        ("output,o", po::value<std::string>()->required()->value_name("FILE"), "the NCS model to write");
    // clang-format on
    hidden.add_options()("plant", po::value<std::string>()->required(), "the plant model");
    positional.add("plant", 1);
  }

  std::string extra_help() const override {
    return plugin_options_help(PluginKind::rule, "Rules (--rule) and their options (--rule-option KEY=VALUE)");
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    ExpandStage stage;
    stage.plant_file = vm["plant"].as<std::string>();
    stage.rule = vm["rule"].as<std::string>();
    const bool split = vm.count("sc") || vm.count("ca");
    if (split && vm.count("delays"))
      throw Error("give the delays either as --sc and --ca or as --delays, not both", ErrorCategory::usage);
    if (split && !(vm.count("sc") && vm.count("ca"))) throw Error("--sc and --ca go together", ErrorCategory::usage);
    if (!split && !vm.count("delays")) throw Error("the delays are missing (--sc N --ca M)", ErrorCategory::usage);
    stage.delays = split ? checked_delay_bounds(parse_delay_range(vm["sc"].as<std::string>(), "--sc"),
                                                parse_delay_range(vm["ca"].as<std::string>(), "--ca"), "--sc/--ca")
                         : parse_delay_bounds(vm["delays"].as<std::string>(), "--delays");
    if (vm.count("rule-option"))
      stage.rule_options = key_values(vm["rule-option"].as<std::vector<std::string>>(), "--rule-option");
    if (vm.count("initial-input"))
      stage.initial_input = parse_numbers(vm["initial-input"].as<std::string>(), "--initial-input");
    if (vm.count("initial-state"))
      stage.initial_state = parse_numbers(vm["initial-state"].as<std::string>(), "--initial-state");
    stage.monolithic = vm.count("monolithic") > 0;
    stage.output = vm["output"].as<std::string>();
    const PluginRegistry registry(globals.plugin_search);
    const nlohmann::json summary = run_expand(stage, registry);
    print_summary(globals, summary, [&] {
      return fmt::format("{}: NCS model written to {}\n", program, stage.output) + expand_table(summary);
    });
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_expand_command() { return std::make_unique<ExpandCommand>(); }

}  // namespace sense::cli
