// sense-engine expand plant.sense --rule R --delays ...: the NCS model.
#include "cli.hpp"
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

// "2,2" (constant delays N, M) or "1:2,1:3" (sensor and actuator ranges).
DelayBounds parse_delays(const std::string& text) {
  const std::size_t comma = text.find(',');
  if (comma == std::string::npos || text.find(',', comma + 1) != std::string::npos) {
    throw Error(fmt::format("--delays '{}': expected N,M or Nmin:Nmax,Mmin:Mmax", text), ErrorCategory::usage);
  }
  auto range = [&](const std::string& part) {
    const std::size_t colon = part.find(':');
    const auto lo = parse_numbers(part.substr(0, colon), "--delays").at(0);
    const auto hi = colon == std::string::npos ? lo : parse_numbers(part.substr(colon + 1), "--delays").at(0);
    if (lo != static_cast<int>(lo) || hi != static_cast<int>(hi)) {
      throw Error(fmt::format("--delays '{}': delays are whole numbers of sampling periods", text), ErrorCategory::usage);
    }
    return std::make_pair(static_cast<int>(lo), static_cast<int>(hi));
  };
  const auto [sc_min, sc_max] = range(text.substr(0, comma));
  const auto [ca_min, ca_max] = range(text.substr(comma + 1));
  const DelayBounds d{sc_min, sc_max, ca_min, ca_max};
  if (d.sc_min < 1 || d.ca_min < 1) {
    throw Error(fmt::format("--delays '{}': every bound must be at least 1 (one slot is the plant's own step)", text));
  }
  if (d.sc_min > d.sc_max || d.ca_min > d.ca_max) throw Error(fmt::format("--delays '{}': a minimum exceeds its maximum", text));
  return d;
}

std::vector<std::uint64_t> grid_indices(const Grid& grid, const std::string& text, const char* option) {
  const auto values = parse_numbers(text, option);
  if (values.size() != grid.dimension()) {
    throw Error(fmt::format("{} '{}' has {} values, the grid has {} dimensions", option, text, values.size(), grid.dimension()),
                ErrorCategory::usage);
  }
  const auto idx = grid.indices_of(values);
  if (!idx) throw Error(fmt::format("{} '{}' is not on the grid", option, text));
  return *idx;
}

class ExpandCommand final : public Command {
 public:
  std::string_view name() const override { return "expand"; }
  std::string_view summary() const override { return "expand a plant model into the networked system's model"; }
  std::string_view usage() const override { return "plant.sense --rule NAME --delays N,M -o ncs.sense [options]"; }
  std::string_view description() const override {
    return "Applies a construction rule (a plugin: prolonged, time_varying, ...) to a plant model and writes\n"
           "the NCS model in its partitioned form (valid states C, plant step G, shift) as a file of kind\n"
           "'ncs'. Delays count sampling periods: N,M for constant delays, Nmin:Nmax,Mmin:Mmax for ranges.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    visible.add_options()
        ("rule", po::value<std::string>()->required()->value_name("NAME"), "the construction rule")
        ("delays", po::value<std::string>()->required()->value_name("D"), "N,M or Nmin:Nmax,Mmin:Mmax")
        ("rule-option", po::value<std::vector<std::string>>()->composing()->value_name("KEY=VALUE"),
         "an option of the rule (repeatable; see sense-engine plugins --options)")
        ("initial-input", po::value<std::string>()->value_name("U0"),
         "the action kept while the controller has no measurement (user units)")
        ("initial-state", po::value<std::string>()->value_name("X0"), "store the initial NCS state of x0 (needs --initial-input)")
        ("monolithic", "also store the monolithic relation (for exports and checks)")
        ("output,o", po::value<std::string>()->required()->value_name("FILE"), "the NCS model to write");
    hidden.add_options()("plant", po::value<std::string>()->required(), "the plant model");
    positional.add("plant", 1);
  }

  std::string extra_help() const override {
    return plugin_options_help(PluginKind::rule, "Rules (--rule) and their options (--rule-option KEY=VALUE)");
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const auto start = std::chrono::steady_clock::now();
    const DelayBounds delays = parse_delays(vm["delays"].as<std::string>());
    const std::string plant_file = vm["plant"].as<std::string>();
    const Archive plant_archive = read_archive(plant_file, Context::get());
    PlantModel plant = [&] {
      try {
        return plant_model_from(plant_archive);
      } catch (const Error& e) {
        throw Error(fmt::format("{}: {}", plant_file, e.what()));
      }
    }();
    const PluginRegistry registry(globals.plugin_search);
    const std::string rule_name = vm["rule"].as<std::string>();
    const auto rule = registry.create_as<Rule>(PluginKind::rule, rule_name);
    std::map<std::string, OptionValue> given;
    if (vm.count("rule-option")) {
      for (const std::string& kv : vm["rule-option"].as<std::vector<std::string>>()) {
        const std::size_t eq = kv.find('=');
        if (eq == std::string::npos || eq == 0) throw Error(fmt::format("--rule-option '{}': expected KEY=VALUE", kv), ErrorCategory::usage);
        given[kv.substr(0, eq)] = kv.substr(eq + 1);
      }
    }
    const Options options = Options::validate(rule->options(), given, fmt::format("rule '{}'", rule_name));
    const Grid& ugrid = plant.layout->slot(plant.layout->slot_index("u")).grid;
    const Grid& xgrid = plant.layout->slot(plant.layout->slot_index("x")).grid;
    std::optional<std::vector<std::uint64_t>> u0;
    if (vm.count("initial-input")) u0 = grid_indices(ugrid, vm["initial-input"].as<std::string>(), "--initial-input");
    if (vm.count("initial-state") && !u0) throw Error("--initial-state needs --initial-input", ErrorCategory::usage);

    const ExpansionRequest request{plant, delays, u0};
    const NcsModel model = rule->expand(request, options, Context::get());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    std::vector<std::pair<std::string, Set>> lifted;
    for (const auto& [name, set] : plant.sets) lifted.emplace_back("set:" + name, model.lift(set));
    if (vm.count("initial-state")) {
      lifted.emplace_back("initial", model.initial(grid_indices(xgrid, vm["initial-state"].as<std::string>(), "--initial-state"), *u0));
    }
    const bool monolithic = vm.count("monolithic") > 0;
    nlohmann::json provenance = plant_archive.metadata.extra;
    provenance["plant_file"] = plant_file;
    const Count states = model.states(), transitions = model.transitions();
    // Node counts walk the BDDs: each once.
    const std::size_t nodes = model.nodes(), step_nodes = static_cast<std::size_t>(bdd_nodecount(model.step));
    std::vector<bdd> parts = model.valid_parts;
    const std::size_t valid_nodes = static_cast<std::size_t>(bdd_anodecount(parts.data(), static_cast<int>(parts.size())));
    nlohmann::json summary = {{"rule", model.rule},
                              {"delays", {{"sc", {delays.sc_min, delays.sc_max}}, {"ca", {delays.ca_min, delays.ca_max}}}},
                              {"state_slots", delays.sc_max},
                              {"input_slots", delays.ca_max},
                              {"bdd_variables", model.layout->variables().size()},
                              {"states", count_to_json<nlohmann::json>(states)},
                              {"transitions", count_to_json<nlohmann::json>(transitions)},
                              {"bdd_nodes", nodes},
                              {"nodes_valid", valid_nodes},
                              {"valid_parts", model.valid_parts.size()},
                              {"nodes_step", step_nodes},
                              {"raw_codes", model.raw_codes},
                              {"seconds", seconds}};
    provenance["expansion"] = summary;
    Archive out = ncs_archive(model, provenance, lifted, monolithic);
    if (monolithic) summary["monolithic_nodes"] = out.at("monolithic").set.nodes();
    const std::string output = vm["output"].as<std::string>();
    write_archive(output, out);
    summary["file"] = output;
    if (globals.json) {
      std::cout << summary.dump(2) << '\n';
    } else {
      std::vector<std::vector<std::string>> rows = {
          {"rule", model.rule},
          {"delays", fmt::format("sensor [{}, {}], actuator [{}, {}]", delays.sc_min, delays.sc_max, delays.ca_min, delays.ca_max)},
          {"states", states.str()},
          {"transitions", transitions.str()},
          {"BDD nodes", fmt::format("{} (C {} in {} parts, G {})", nodes, valid_nodes, model.valid_parts.size(), step_nodes)},
          {"BDD variables", std::to_string(model.layout->variables().size())},
          {"seconds", fmt::format("{:.3f}", seconds)}};
      if (monolithic) rows.push_back({"monolithic", std::to_string(summary["monolithic_nodes"].get<std::size_t>()) + " nodes"});
      std::cout << fmt::format("{}: NCS model written to {}\n", program, output) << table(rows);
    }
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_expand_command() { return std::make_unique<ExpandCommand>(); }

}  // namespace sense::cli
