// sense-engine verify controller.sense [ncs.sense]: does the controller enforce its specification?
#include "cli.hpp"
#include "text.hpp"

#include <sense/artifact_files.hpp>
#include <sense/automaton_product.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/ncs_state.hpp>
#include <sense/observability.hpp>
#include <sense/verification.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
#include <iostream>

namespace sense::cli {
namespace {

using nlohmann::json;

json action_json(const Layout& layout, std::size_t input, const Element& a) {
  return layout.slot(input).grid.values_of(a);
}

std::string action_text(const Layout& layout, std::size_t input, const Element& a) {
  std::string out;
  for (double v : layout.slot(input).grid.values_of(a)) out += (out.empty() ? "" : ", ") + format_value(v);
  return "(" + out + ")";
}

class VerifyCommand final : public Command {
 public:
  std::string_view name() const override { return "verify"; }
  std::string_view summary() const override {
    return "check that a controller enforces its specification on an NCS model";
  }
  std::string_view usage() const override { return "controller.sense [ncs.sense] [options]"; }
  std::string_view description() const override {
    return "Explores the closed loop of the controller and the NCS model from every domain state and mode on\n"
           "the model's partitioned relation (C, G and the shift; the monolithic BDD is never built),\n"
           "independently of the synthesis code, and checks that every\n"
           "reachable state has an action, every action a successor, the run stays allowed, and the targets\n"
           "are reached or visited as the specification says. Exit code 1 and a counterexample path (a lasso\n"
           "for liveness) when it fails. The model defaults to the one the controller was synthesized from.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    visible.add_options()("limit", po::value<std::size_t>()->default_value(50)->value_name("K"),
                          "print at most K steps of a counterexample");
    hidden.add_options()("controller", po::value<std::string>()->required(), "the controller")(
        "ncs", po::value<std::string>(), "the NCS model");
    positional.add("controller", 1).add("ncs", 1);
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const std::string cfile = vm["controller"].as<std::string>();
    ControllerFile cf = read_controller(cfile);
    const auto named = ncs_file_for(vm, "ncs", cf.controller.provenance, cfile);
    if (!named) {
      throw Error("give the NCS model: the controller does not name the file it was synthesized from",
                  ErrorCategory::usage);
    }
    const std::string& nfile = *named;
    const NcsFile nf = read_ncs(nfile);
    // The model the controller plays on: with an automaton specification, its product.
    const ControlledModel cm = controlled_model(cf.controller, nf.model, Context::get());
    const Controller& c = cm.controller;
    const VerificationReport r = verify_controller(c, cm.model);
    if (const auto warning = unobservable_state_warning(nf.model)) log::warning(*warning);
    const NcsStateCodec codec(cm.model.layout, cm.model);
    const std::size_t limit = vm["limit"].as<std::size_t>();
    if (globals.json) {
      json path = json::array();
      for (const ClosedLoopStep& s : r.path) {
        json step = {{"state", codec.to_json(s.state)}, {"mode", s.mode}};
        if (s.action) step["action"] = action_json(*c.layout, c.input, *s.action);
        path.push_back(step);
      }
      json j = {{"passed", r.passed},
                {"property", r.property},
                {"spec", c.spec},
                {"reachable", count_to_json<json>(r.reachable)},
                {"history_left_out", r.history},
                {"iterations", r.iterations},
                {"seconds", r.seconds}};
      if (!r.passed) {
        j["failure"] = r.failure;
        j["counterexample"] = path;
        j["cycle_start"] = r.cycle_start ? json(*r.cycle_start) : json();
      }
      std::cout << j.dump(2) << '\n';
    } else if (r.passed && globals.quiet) {
    } else if (r.passed) {
      std::cout << fmt::format("{}: verified: {}\n", program, r.property)
                << table({{"controller", cfile},
                          {"model", nfile},
                          {"reachable",
                           r.reachable.str() + " (state, mode) pairs" +
                               (r.history.empty() ? std::string()
                                                  : fmt::format(" (history {} left out)", fmt::join(r.history, ", ")))},
                          {"iterations", std::to_string(r.iterations)},
                          {"seconds", fmt::format("{:.3f}", r.seconds)}});
    } else {
      std::cout << fmt::format("{}: FAILED: {}\n  property: {}\n  counterexample ({} steps{}):\n", program, r.failure,
                               r.property, r.path.size(),
                               r.cycle_start ? fmt::format(", the last returns to step {}", *r.cycle_start) : "");
      for (std::size_t i = 0; i < r.path.size() && i < limit; ++i) {
        const ClosedLoopStep& s = r.path[i];
        std::cout << fmt::format("  {:>4}  mode {}  {}{}\n", i, s.mode, codec.format(s.state),
                                 s.action ? "  -> " + action_text(*c.layout, c.input, *s.action) : "");
      }
      if (r.path.size() > limit) std::cout << fmt::format("  ... {} more steps (--limit)\n", r.path.size() - limit);
    }
    return r.passed ? exit_ok : exit_bad_input;
  }
};

class DeterminizeCommand final : public Command {
 public:
  std::string_view name() const override { return "determinize"; }
  std::string_view summary() const override { return "keep one action per state and mode of a controller"; }
  std::string_view usage() const override { return "controller.sense --policy P [--seed S] -o out.sense"; }
  std::string_view description() const override {
    return "Chooses one admissible action per state (and mode) by a named policy:\n"
           "  first, last  the first / last admissible action in index order (as explore lists them)\n"
           "  min, max     the action of least / greatest Euclidean norm in user units (ties: first)\n"
           "  random       uniform among the admissible actions, per state, from --seed";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("policy", po::value<std::string>()->required()->value_name("P"), "first, last, min, max or random")
        ("seed", po::value<std::uint64_t>()->default_value(1)->value_name("S"), "seed of the random policy")
        ("output,o", po::value<std::string>()->required()->value_name("FILE"), "the controller to write");
    // clang-format on
    hidden.add_options()("controller", po::value<std::string>()->required(), "the controller");
    positional.add("controller", 1);
  }
  int run(const po::variables_map& vm, const Globals& globals) override {
    const auto start = std::chrono::steady_clock::now();
    const DeterminizationPolicy policy = determinization_policy_from(vm["policy"].as<std::string>());
    const ControllerFile cf = read_controller(vm["controller"].as<std::string>());
    const Controller det = determinize(cf.controller, policy, vm["seed"].as<std::uint64_t>());
    const std::string output = vm["output"].as<std::string>();
    write_archive(output, controller_archive(det));
    std::vector<bdd> before, after;
    for (const ControllerMode& m : cf.controller.modes) before.push_back(m.pairs);
    for (const ControllerMode& m : det.modes) after.push_back(m.pairs);
    const json j = {{"policy", det.policy},
                    {"modes", det.modes.size()},
                    {"domain_states", count_to_json<json>(det.domain_size())},
                    {"bdd_nodes_before", bdd_anodecount(before.data(), static_cast<int>(before.size()))},
                    {"bdd_nodes", bdd_anodecount(after.data(), static_cast<int>(after.size()))},
                    {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()},
                    {"file", output}};
    if (globals.json) {
      std::cout << j.dump(2) << '\n';
    } else if (!globals.quiet) {
      std::cout << fmt::format("{}: deterministic controller written to {}\n", program, output)
                << table({{"policy", det.policy},
                          {"domain", det.domain_size().str() + " states"},
                          {"BDD nodes",
                           fmt::format("{} (from {})", j["bdd_nodes"].get<int>(), j["bdd_nodes_before"].get<int>())},
                          {"seconds", fmt::format("{:.3f}", j["seconds"].get<double>())}});
    }
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_verify_command() { return std::make_unique<VerifyCommand>(); }
std::unique_ptr<Command> make_determinize_command() { return std::make_unique<DeterminizeCommand>(); }

}  // namespace sense::cli
