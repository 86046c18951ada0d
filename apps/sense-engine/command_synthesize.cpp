// sense-engine synthesize ncs.sense --spec NAME ...: a controller.
#include "cli.hpp"
#include "stages.hpp"
#include "text.hpp"

#include <sense/error.hpp>
#include <sense/game.hpp>

#include <fmt/format.h>

#include <iostream>

namespace sense::cli {
namespace {

class SynthesizeCommand final : public Command {
 public:
  std::string_view name() const override { return "synthesize"; }
  std::string_view summary() const override { return "synthesize a controller for an NCS model and a specification"; }
  std::string_view usage() const override {
    return "ncs.sense --spec NAME [--target SET ...] [--avoid SET ...] -o controller.sense\n"
           "       ncs.sense --spec ltl --formula 'F (T1 & F T2) & G !O' -o controller.sense\n"
           "       ncs.sense --spec automaton --hoa spec.hoa -o controller.sense";
  }
  std::string_view description() const override {
    return "Runs a specification plugin's fixed point on the NCS model (the controllable predecessor on the\n"
           "partitioned form) and writes the controller: every admissible action of every winning state,\n"
           "its modes for dynamic controllers, and the specification for verify. Sets refer to the current\n"
           "plant state x1: a set name of the model's file (from the problem's [sets]) or a box lo:hi,lo:hi.\n"
           "--spec ltl and --spec automaton play an LTL formula or a deterministic automaton (HOA v1) whose\n"
           "propositions are such sets, on the product of the model with the automaton (docs/specs.md).";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("spec", po::value<std::string>()->required()->value_name("NAME"), "the specification plugin, or ltl / automaton")
        ("formula", po::value<std::string>()->value_name("LTL"), "--spec ltl: the formula over the model's sets (e.g. 'G F T1 & G F T2 & G !O')")
        ("hoa", po::value<std::string>()->value_name("FILE"), "--spec automaton: a deterministic automaton in HOA v1 format")
        ("target", po::value<std::vector<std::string>>()->composing()->value_name("SET"), "a target set (repeatable; one per mode for generalized_recurrence)")
        ("avoid", po::value<std::vector<std::string>>()->composing()->value_name("SET"), "a set never to enter (repeatable)")
        ("safe", po::value<std::string>()->value_name("SET"), "the set to stay in")
        ("spec-option", po::value<std::vector<std::string>>()->composing()->value_name("KEY=VALUE"), "an option of the specification (repeatable)")
        ("initial-state", po::value<std::string>()->value_name("X0"),
         "check this plant state (with the model's initial input) against the domain; default: the model's initial state")
        ("engine", po::value<std::string>()->default_value("auto")->value_name("NAME"),
         "where the fixed points run: auto (BDDs, moving to the explicit arena when it pays off), bdd, or explicit (from the start; an error when the game does not fit it); the controller is the same")
        ("output,o", po::value<std::string>()->required()->value_name("FILE"), "the controller to write");
    // clang-format on
    hidden.add_options()("ncs", po::value<std::string>()->required(), "the NCS model");
    positional.add("ncs", 1);
  }
  std::string extra_help() const override {
    return plugin_options_help(PluginKind::spec, "Specifications (--spec) and their options (--spec-option KEY=VALUE)");
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    SynthesizeStage stage;
    stage.ncs_file = vm["ncs"].as<std::string>();
    stage.spec = vm["spec"].as<std::string>();
    auto many = [&](const char* key) {
      return vm.count(key) ? vm[key].as<std::vector<std::string>>() : std::vector<std::string>{};
    };
    if (vm.count("formula")) stage.formula = vm["formula"].as<std::string>();
    if (vm.count("hoa")) stage.hoa_file = vm["hoa"].as<std::string>();
    if (!stage.formula.empty() && host_specification(stage.spec) != HostSpecification::ltl)
      throw Error("--formula belongs to --spec ltl", ErrorCategory::usage);
    if (!stage.hoa_file.empty() && host_specification(stage.spec) != HostSpecification::automaton)
      throw Error("--hoa belongs to --spec automaton", ErrorCategory::usage);
    stage.targets = many("target");
    stage.avoid = many("avoid");
    if (vm.count("safe")) stage.safe = vm["safe"].as<std::string>();
    stage.spec_options = key_values(many("spec-option"), "--spec-option");
    if (vm.count("initial-state"))
      stage.initial_state = parse_numbers(vm["initial-state"].as<std::string>(), "--initial-state");
    stage.engine = parse_game_engine(vm["engine"].as<std::string>());
    stage.output = vm["output"].as<std::string>();
    const PluginRegistry registry(globals.plugin_search);
    const nlohmann::json summary = run_synthesize(stage, registry);
    print_summary(globals, summary, [&] {
      return fmt::format("{}: controller written to {}\n", program, stage.output) + synthesize_table(summary);
    });
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_synthesize_command() { return std::make_unique<SynthesizeCommand>(); }

}  // namespace sense::cli
