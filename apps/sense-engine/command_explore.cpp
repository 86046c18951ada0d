// sense-engine explore FILE --state S: a controller's admissible actions at a
// state, or an NCS model's successor sets under a sequence of actions.
#include "cli.hpp"
#include "text.hpp"

#include <sense/archive.hpp>
#include <sense/automaton_product.hpp>
#include <sense/context.hpp>
#include <sense/controller.hpp>
#include <sense/error.hpp>
#include <sense/hoa.hpp>
#include <sense/ncs_model.hpp>
#include <sense/ncs_state.hpp>
#include <sense/text_values.hpp>

#include <fmt/format.h>

#include <cmath>

#include <fstream>
#include <iostream>
#include <optional>

namespace sense::cli {
namespace {

using nlohmann::json;

// "1,0/0,1" or "1,0,0,1" (split by the input dimension) into input-grid indices.
std::vector<Element> parse_actions(const std::string& text, const Grid& grid) {
  std::vector<std::vector<double>> steps;
  for (const std::string& part : split(text, '/')) steps.push_back(parse_numbers(part, "--inputs"));
  if (steps.size() == 1 && steps[0].size() > grid.dimension() && steps[0].size() % grid.dimension() == 0) {
    const std::vector<double> flat = steps[0];
    steps.clear();
    for (std::size_t i = 0; i < flat.size(); i += grid.dimension()) {
      steps.emplace_back(flat.begin() + static_cast<std::ptrdiff_t>(i),
                         flat.begin() + static_cast<std::ptrdiff_t>(i + grid.dimension()));
    }
  }
  std::vector<Element> out;
  for (const auto& s : steps) {
    if (s.size() != grid.dimension()) {
      throw Error(
          fmt::format("--inputs '{}': each action has {} values (separate actions by '/')", text, grid.dimension()),
          ErrorCategory::usage);
    }
    const auto idx = grid.indices_of(s);
    if (!idx) throw Error(fmt::format("--inputs: action {} is not on the input grid", values_text(s)));
    // Grid points only, as --state asks: snapping 0.5 to 1 without a word hides a typo.
    const std::vector<double> snapped = grid.values_of(*idx);
    for (std::size_t a = 0; a < s.size(); ++a) {
      if (std::abs(snapped[a] - s[a]) > 1e-9 * grid.axis(a).eta)
        throw Error(
            fmt::format("--inputs: action {} is not a grid point (nearest: {})", values_text(s), values_text(snapped)));
    }
    out.push_back(*idx);
  }
  return out;
}

class ExploreCommand final : public Command {
 public:
  std::string_view name() const override { return "explore"; }
  std::string_view summary() const override {
    return "a controller's actions at a state, or a model's successors step by step";
  }
  std::string_view usage() const override { return "FILE --state S [--inputs A/A/...] [--mode K]"; }
  std::string_view description() const override {
    return "States are written slot by slot, separated by '/', values by ',', and q for a state slot that\n"
           "has no packet yet: for a (2,2) model x1/x2/u1/u2, e.g. 10,10/q/1,1/1,1. Values must be grid\n"
           "points (otherwise the nearest one is named and nothing is guessed).\n"
           "  controller file: the mode used at the state and its admissible actions;\n"
           "  NCS model: the successor set after each action of --inputs.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("state", po::value<std::string>()->value_name("S"), "the state (see above)")
        ("states", po::value<std::string>()->value_name("FILE"), "controllers: one state per line of FILE ('#' starts a comment); with --json a JSON array, one entry per state")
        ("mode", po::value<std::size_t>()->default_value(0)->value_name("K"), "the controller's mode before the state")
        ("inputs", po::value<std::string>()->value_name("A/A/..."), "actions, one per step (NCS models)")
        ("limit", po::value<std::size_t>()->default_value(20)->value_name("K"), "print at most K states per step");
    // clang-format on
    hidden.add_options()("file", po::value<std::string>()->required(), "a controller or an NCS model");
    positional.add("file", 1);
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    if (vm.count("state") == vm.count("states"))
      throw Error("give the state: --state S, or --states FILE for a batch", ErrorCategory::usage);
    const std::string file = vm["file"].as<std::string>();
    const Archive a = read_archive(file, Context::get());
    if (a.metadata.kind == ArtifactKind::controller) return controller(a, vm, globals);
    if (a.metadata.kind == ArtifactKind::ncs) return model(a, vm, globals);
    throw Error(fmt::format("{}: explore takes a controller or an NCS model, not a file of kind {}", file,
                            to_string(a.metadata.kind)));
  }

 private:
  int controller(const Archive& a, const po::variables_map& vm, const Globals& globals) {
    const Controller c = controller_from(a);
    if (vm.count("inputs"))
      throw Error("--inputs is for NCS models; a controller lists its actions", ErrorCategory::usage);
    const NcsStateCodec codec(c.layout, c.ncs);
    const std::size_t mode = vm["mode"].as<std::size_t>();
    const Set domain(c.layout, c.state, c.domain);
    const Grid& ug = c.layout->slot(c.input).grid;
    // An automaton specification's memory, by the automaton state's name (its HOA label).
    std::optional<OmegaAutomaton> automaton;
    std::size_t memory_at = 0;  // the memory slot's index in a state Element
    if (c.acceptance.automaton) {
      automaton.emplace(read_hoa(c.acceptance.automaton->hoa, "the controller's specification automaton"));
      const std::size_t memory = c.layout->slot_index(automaton_slot_name);
      for (const SlotRef& r : c.state) {
        if (r.slot == memory) break;
        memory_at += c.layout->slot(r.slot).grid.dimension();
      }
    }
    auto answer = [&](const Element& s) {
      const std::size_t acting = c.effective_mode(s, mode);
      json list = json::array();
      for (const Element& e : c.actions(s, acting)) list.push_back(ug.values_of(e));
      json j = {{"state", codec.to_json(s)},
                {"mode", mode},
                {"acting_mode", acting},
                {"in_domain", domain.contains(s)},
                {"target", c.modes[acting].target},
                {"actions", list}};
      if (automaton) {
        const std::size_t q = s.at(memory_at);
        j["memory"] = {{"state", q}, {"name", q < automaton->states() ? automaton->state_name(q) : ""}};
      }
      return j;
    };
    if (vm.count("states")) {
      // A batch: every line parsed first, so a typo on line 9,000 costs no output.
      const std::string path = vm["states"].as<std::string>();
      std::ifstream in(path);
      if (!in) throw Error(fmt::format("--states {}: cannot read the file", path));
      std::vector<Element> states;
      std::string line;
      for (std::size_t number = 1; std::getline(in, line); ++number) {
        std::string text = line.substr(0, line.find('#'));
        text.erase(0, text.find_first_not_of(" \t\r"));
        text.erase(text.find_last_not_of(" \t\r") + 1);
        if (text.empty()) continue;
        try {
          states.push_back(codec.parse(text));
        } catch (const Error& e) {
          throw Error(fmt::format("--states {}, line {}: {}", path, number, e.what()), e.category());
        }
      }
      json all = json::array();
      for (const Element& s : states) all.push_back(answer(s));
      if (globals.json) {
        std::cout << all.dump(2) << '\n';
        return exit_ok;
      }
      for (std::size_t i = 0; i < states.size(); ++i) {
        std::string actions;
        for (const json& v : all[i]["actions"]) actions += " " + values_text(v.get<std::vector<double>>());
        std::cout << fmt::format("{}  ->{}\n", codec.format(states[i]),
                                 all[i]["in_domain"].get<bool>() ? actions : " not in the domain");
      }
      return exit_ok;
    }
    const Element s = codec.parse(vm["state"].as<std::string>());
    const json j = answer(s);
    const std::size_t acting = j["acting_mode"].get<std::size_t>();
    const bool in_domain = j["in_domain"].get<bool>();
    if (globals.json) {
      std::cout << j.dump(2) << '\n';
      return exit_ok;
    }
    std::cout << fmt::format("state  {}\n", codec.format(s));
    if (automaton) {
      const std::string& name = j["memory"]["name"].get_ref<const std::string&>();
      std::cout << fmt::format("memory automaton state {}{}\n", j["memory"]["state"].get<std::size_t>(),
                               name.empty() ? "" : " (" + name + ")");
    }
    if (c.modes.size() > 1 || !c.modes[0].target.empty()) {
      std::cout << fmt::format("mode   {}{} (towards {})\n", acting,
                               acting != mode ? fmt::format(", advanced from {}", mode) : "", c.modes[acting].target);
    }
    if (!in_domain) {
      std::cout << "not in the controller's domain: no admissible action\n";
      return exit_ok;
    }
    const std::size_t count = j["actions"].size();
    std::cout << fmt::format("{} admissible action{}:\n", count, count == 1 ? "" : "s");
    for (const json& v : j["actions"]) std::cout << "  " << values_text(v.get<std::vector<double>>()) << '\n';
    return exit_ok;
  }

  int model(const Archive& a, const po::variables_map& vm, const Globals& globals) {
    const NcsModel m = ncs_model_from(a);
    const NcsStateCodec codec(m.layout, m);
    const Element s0 = codec.parse(vm["state"].as<std::string>());
    const Space space = m.state_space();
    bdd current = Set::point(m.layout, space, s0).function();
    if ((current & m.valid()) == bddfalse) {
      throw Error(fmt::format("state {} is not a state of the model (its chain is not coherent, or x1 is removed)",
                              codec.format(s0)));
    }
    const Grid& ug = m.layout->slot(m.input).grid;
    const std::vector<Element> actions = vm.count("inputs") ? parse_actions(vm["inputs"].as<std::string>(), ug)
                                                            : std::vector<Element>{};
    const std::size_t limit = vm["limit"].as<std::size_t>();
    std::vector<std::pair<SlotRef, SlotRef>> back;
    Space next_space;
    for (const SlotRef& r : space) {
      back.push_back({{r.slot, Copy::next}, r});
      next_space.push_back({r.slot, Copy::next});
    }
    const Renaming to_current = m.layout->renaming(back);
    Space pair = space;
    pair.push_back({m.input, Copy::current});
    const bdd pair_cube = m.layout->cube(pair);
    const bdd shift = m.shift_constraint();
    json steps = json::array();
    auto report = [&](std::size_t i, const std::optional<Element>& action, const bdd& set) {
      const Set states(m.layout, space, set);
      const Count n = states.count();
      json list = json::array();
      for (const Element& e : states.elements(limit)) list.push_back(codec.to_json(e));
      steps.push_back({{"step", i}, {"count", count_to_json<json>(n)}, {"states", list}});
      if (action) steps.back()["action"] = ug.values_of(*action);
      if (globals.json) return;
      std::cout << fmt::format("step {}{}: {} state{}\n", i,
                               action ? " after " + values_text(ug.values_of(*action)) : "", n.str(),
                               n == 1 ? "" : "s");
      for (const Element& e : states.elements(limit)) std::cout << "  " << codec.format(e) << '\n';
      if (n > limit) std::cout << fmt::format("  ... and {} more\n", (n - limit).str());
    };
    report(0, std::nullopt, current);
    for (std::size_t i = 0; i < actions.size(); ++i) {
      // The image restricted to the current set first: every conjunction stays small.
      bdd f = current & m.layout->point({m.input, Copy::current}, actions[i]);
      for (const bdd& part : m.valid_parts) f &= part;
      f &= m.step;
      f &= shift;
      current = to_current.apply(bdd_exist(f, pair_cube));
      report(i + 1, actions[i], current);
      if (current == bddfalse) {
        if (!globals.json)
          std::cout
              << "no successor: the action is not enabled (no plant transition, or frozen during initialisation)\n";
        break;
      }
    }
    if (globals.json) std::cout << json{{"steps", steps}}.dump(2) << '\n';
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_explore_command() { return std::make_unique<ExploreCommand>(); }

}  // namespace sense::cli
