// sense-engine export FILE --format F -o OUT: a plant, NCS model or closed loop
// as an explicit graph (StateVis/mCRL2 FSM, CSV, Graphviz DOT, GraphML).
#include "cli.hpp"
#include "text.hpp"

#include <sense/automaton_product.hpp>
#include <sense/artifact_files.hpp>
#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/graph_export.hpp>
#include <sense/graph_writers.hpp>
#include <sense/ncs_state.hpp>

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <iostream>

namespace sense::cli {
namespace {

using nlohmann::json;

// The sets a file stores for pictures: "set:NAME" payloads (and "obstacles"), over one slot.
std::vector<GraphSet> stored_sets(const Archive& a) {
  std::vector<GraphSet> out;
  for (const Payload& p : a.payloads) {
    if (p.name.rfind("set:", 0) == 0)
      out.push_back({p.name.substr(4), p.set});
    else if (p.name == "obstacles")
      out.push_back({p.name, p.set});
  }
  return out;
}

std::vector<GraphSet> controller_sets(const Controller& c) {
  std::vector<GraphSet> out;
  for (const auto& [name, set] : c.sets) out.push_back({name, set});
  return out;
}

// "x1,x2" on the plant's state grid.
Element parse_plant_state(const PlantModel& plant, const std::string& text) {
  const Grid& grid = plant.layout->slot(plant.transitions.from().at(0)).grid;
  const std::vector<double> values = parse_numbers(text, "--reachable-from");
  if (values.size() != grid.dimension()) {
    throw Error(fmt::format("--reachable-from '{}': a plant state has {} values", text, grid.dimension()),
                ErrorCategory::usage);
  }
  const auto indices = grid.indices_of(values);
  if (!indices) throw Error(fmt::format("--reachable-from '{}' is not a point of the state grid", text));
  // Off-centre values are refused rather than rounded: the state is a cell centre.
  for (std::size_t a = 0; a < values.size(); ++a) {
    const Axis& axis = grid.axis(a);
    if (std::abs(axis.value((*indices)[a]) - values[a]) > 1e-9 * axis.eta) {
      throw Error(fmt::format("--reachable-from '{}': {} is not a grid value (nearest: {})", text,
                              format_value(values[a]), format_value(axis.value((*indices)[a]))));
    }
  }
  return *indices;
}

// As --json writes it (the text summary writes "closed loop").
std::string kind_name(GraphSource::Kind k) {
  switch (k) {
    case GraphSource::Kind::plant: return "plant";
    case GraphSource::Kind::ncs: return "ncs";
    case GraphSource::Kind::closed_loop: return "closed_loop";
  }
  return "?";
}

// What export reads: the graph's source, a parser of its state text, and the
// NCS model file of a controller.
struct Loaded {
  GraphSource source;
  std::function<Element(const std::string&)> parse_state;
  std::string model_file;
};

Loaded load(const Archive& a, const std::string& file, const po::variables_map& vm, bool with_modes) {
  if (a.metadata.kind == ArtifactKind::plant) {
    auto plant = std::make_shared<PlantModel>(plant_model_from(a));
    return {GraphSource::plant(*plant, stored_sets(a)),
            [plant](const std::string& text) { return parse_plant_state(*plant, text); },
            {}};
  }
  const bool is_controller = a.metadata.kind == ArtifactKind::controller;
  if (a.metadata.kind != ArtifactKind::ncs && !is_controller) {
    throw Error(fmt::format("{}: export takes a plant, an NCS model or a controller, not a file of kind {}", file,
                            to_string(a.metadata.kind)));
  }
  std::optional<Controller> controller;
  std::optional<NcsModel> model;
  std::string model_file;
  if (is_controller) {
    controller = controller_from(a);
    if (const auto named = ncs_file_for(vm, "model", controller->provenance, file)) {
      model_file = *named;
    } else {
      throw Error("give the NCS model (--model): the controller does not name the file it was synthesized from",
                  ErrorCategory::usage);
    }
    model = read_ncs(model_file).model;
  } else {
    model = ncs_model_from(a);
    if (vm.count("controlled")) controller = read_controller(vm["controlled"].as<std::string>()).controller;
  }
  std::optional<GraphSource> source;
  if (controller) {
    // With an automaton specification the graph is the product's (its memory a slot).
    ControlledModel cm = controlled_model(*controller, *model, Context::get());
    model = std::move(cm.model);
    const Controller& on_model = cm.controller;
    source = GraphSource::closed_loop(*model, on_model, controller_sets(on_model),
                                      with_modes ? GraphSource::Modes::product : GraphSource::Modes::merged);
  } else {
    source = GraphSource::ncs(*model, stored_sets(a));
  }
  auto codec = std::make_shared<NcsStateCodec>(model->layout, *model);
  const std::size_t modes = source->modes();
  const std::size_t mode = vm.count("mode") ? vm["mode"].as<std::size_t>() : 0;
  if (modes > 0 && mode >= modes) {
    throw Error(fmt::format("--mode {}: the controller has {} mode{}", mode, modes, modes == 1 ? "" : "s"));
  }
  // With modes, the start state is the NCS state in the mode given.
  auto parse = [codec, modes, mode](const std::string& text) {
    Element e = codec->parse(text);
    if (modes > 0) e.push_back(mode);
    return e;
  };
  return {*source, parse, model_file};
}

class ExportCommand final : public Command {
 public:
  std::string_view name() const override { return "export"; }
  std::string_view summary() const override {
    return "write a model or a closed loop as a graph (FSM, CSV, DOT, GraphML)";
  }
  std::string_view usage() const override {
    return "FILE --format fsm|csv|dot|graphml -o OUT [--reachable-from S [--depth K]] [--controlled C | --model M] "
           "[--modes [--mode K]] [--limit N] [--force]";
  }
  std::string_view description() const override {
    return "Builds the explicit graph of a plant model, an NCS model or a controller's closed loop (states\n"
           "decoded in user units, transitions labelled with their input) and writes it as\n"
           "  fsm      StateVis / mCRL2 ltsgraph, ltsview (the initial state first)\n"
           "  csv      a directory OUT with nodes.csv and edges.csv (Gephi, spreadsheets)\n"
           "  dot      Graphviz (dot -Tsvg OUT > graph.svg); the file's sets coloured\n"
           "  graphml  Gephi, yEd, Cytoscape; set membership as boolean attributes in_NAME\n"
           "A controller file exports its closed loop on its NCS model (--model, else the file it was\n"
           "synthesized from); --controlled C does the same from the NCS model's side. Either way a\n"
           "state's transitions are those under the actions some mode of the controller admits, or\n"
           "with --modes, states are (NCS state, mode) and follow the controller's mode logic.\n"
           "States are written as explore's --state reads them: x1,x2 for plants, 10,10/q/1,1/1,1\n"
           "for NCS states. Graphs beyond --limit transitions (or states) are refused, whole models\n"
           "before anything is enumerated.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("format,f", po::value<std::string>()->required()->value_name("F"), "fsm, csv, dot or graphml")
        ("output,o", po::value<std::string>()->required()->value_name("OUT"), "the file to write (csv: a directory)")
        ("reachable-from", po::value<std::string>()->value_name("S"), "only the part reachable from state S")
        ("depth", po::value<std::size_t>()->value_name("K"), "with --reachable-from: only states within K steps")
        ("controlled", po::value<std::string>()->value_name("C"), "NCS models: only the transitions controller C allows")
        ("model", po::value<std::string>()->value_name("M"), "controllers: the NCS model (default: the one it was synthesized from)")
        ("modes", po::bool_switch(), "closed loops: states carry the controller's mode (its mode logic, exact)")
        ("mode", po::value<std::size_t>()->value_name("K"), "with --modes: the mode before the start state (default 0)")
        ("limit", po::value<std::uint64_t>()->default_value(100000)->value_name("N"), "refuse graphs of more than N transitions or states")
        ("force", po::bool_switch(), "export whatever the size");
    // clang-format on
    hidden.add_options()("file", po::value<std::string>()->required(), "a plant, NCS or controller file");
    positional.add("file", 1);
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const auto start_time = std::chrono::steady_clock::now();
    const GraphFormat format = graph_format_from(vm["format"].as<std::string>());
    const std::string file = vm["file"].as<std::string>();
    const std::string output = vm["output"].as<std::string>();
    if (vm.count("depth") && !vm.count("reachable-from"))
      throw Error("--depth needs --reachable-from", ErrorCategory::usage);
    const Archive a = read_archive(file, Context::get());
    const bool is_controller = a.metadata.kind == ArtifactKind::controller;
    if (vm.count("controlled") && a.metadata.kind != ArtifactKind::ncs) {
      throw Error(
          fmt::format("--controlled applies a controller to an NCS model; {} is of kind {}{}", file,
                      to_string(a.metadata.kind), is_controller ? " (a controller exports its closed loop as is)" : ""),
          ErrorCategory::usage);
    }
    if (vm.count("model") && !is_controller) {
      throw Error("--model names the NCS model of a controller file; give the model itself as FILE",
                  ErrorCategory::usage);
    }
    const bool with_modes = vm["modes"].as<bool>();
    if (with_modes && !is_controller && !vm.count("controlled")) {
      throw Error("--modes is for closed loops (a controller file, or --controlled)", ErrorCategory::usage);
    }
    if (vm.count("mode") && (!with_modes || !vm.count("reachable-from"))) {
      throw Error("--mode is the mode before the start state: it needs --modes and --reachable-from",
                  ErrorCategory::usage);
    }

    const Loaded loaded = load(a, file, vm, with_modes);
    const GraphSource& source = loaded.source;
    const std::string& model_file = loaded.model_file;

    GraphRequest request;
    request.limit = vm["limit"].as<std::uint64_t>();
    request.force = vm["force"].as<bool>();
    if (vm.count("reachable-from")) request.start = loaded.parse_state(vm["reachable-from"].as<std::string>());
    if (vm.count("depth")) request.depth = vm["depth"].as<std::size_t>();
    const ExportGraph graph = [&] {
      try {
        return build_export_graph(source, request);
      } catch (const GraphTooLarge& e) {
        throw Error(
            fmt::format("{}: narrow it with --reachable-from STATE (and --depth K), raise --limit, or give --force "
                        "to export it anyway",
                        e.what()));
      }
    }();
    write_graph(output, format, graph);

    const std::size_t states = boost::num_vertices(graph.graph), transitions = boost::num_edges(graph.graph);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
    json j = {{"file", file},
              {"kind", kind_name(source.kind())},
              {"format", to_string(format)},
              {"output", output},
              {"states", states},
              {"transitions", transitions},
              {"initial", states ? json(graph.graph[0].label) : json()},
              {"sets", graph.sets},
              {"seconds", seconds}};
    if (!model_file.empty()) j["model"] = model_file;
    if (request.depth) j["depth"] = *request.depth;
    if (source.modes() > 0) j["modes"] = source.modes();
    if (globals.json) {
      std::cout << j.dump(2) << '\n';
      return exit_ok;
    }
    if (globals.quiet) return exit_ok;
    std::vector<std::vector<std::string>> rows = {
        {"graph",
         (source.kind() == GraphSource::Kind::closed_loop ? std::string("closed loop") : kind_name(source.kind())) +
             (request.start ? fmt::format(", reachable from {}", graph.graph[0].label) : "") +
             (request.depth ? fmt::format(" within {} steps", *request.depth) : "")},
        {"states", std::to_string(states)},
        {"transitions", std::to_string(transitions)},
        {"seconds", fmt::format("{:.3f}", seconds)}};
    if (!model_file.empty()) rows.insert(rows.begin() + 1, {"model", model_file});
    std::cout << fmt::format("{}: {} graph written to {}\n", program, to_string(format), output) << table(rows);
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_export_command() { return std::make_unique<ExportCommand>(); }

}  // namespace sense::cli
