// sense-engine simulate controller.sense: the closed loop over a delaying
// network (sense/simulation.hpp), with a trace, a picture and the
// specification checked along every run.
#include "cli.hpp"
#include "simulation_report.hpp"
#include "text.hpp"

#include <sense/artifact_files.hpp>
#include <sense/archive.hpp>
#include <sense/atomic_file.hpp>
#include <sense/context.hpp>
#include <sense/controller.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/ncs_state.hpp>
#include <sense/network.hpp>
#include <sense/plugin/plant.hpp>
#include <sense/problem.hpp>
#include <sense/simulate_stage.hpp>
#include <sense/simulation.hpp>
#include <sense/text_values.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <ostream>

namespace sense::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void print_table(const json& j, const std::vector<std::string>& names) {
  const std::size_t runs = j["runs"].get<std::size_t>();
  const std::size_t steps = j["steps"].get<std::size_t>();
  std::vector<std::vector<std::string>> rows = {
      {"runs", std::to_string(runs)},
      {"steps",
       runs == 1 ? std::to_string(steps)
                 : fmt::format("{} ({} to {} per run)", steps, j["steps_per_run"]["min"].get<std::size_t>(),
                               j["steps_per_run"]["max"].get<std::size_t>())},
      {"violations", std::to_string(j["violations"].get<std::size_t>())}};
  for (const std::string& name : names) {
    const std::size_t lo = j["visits"][name].get<std::size_t>(), hi = j["visits_max"][name].get<std::size_t>();
    rows.push_back({"visits " + name, runs == 1 ? std::to_string(lo) : fmt::format("{} to {} per run", lo, hi)});
  }
  if (!j["min_obstacle_distance"].is_null()) {
    rows.push_back({"obstacle distance",
                    fmt::format("{:.3f} (minimum, to obstacle cells)", j["min_obstacle_distance"].get<double>())});
  }
  const std::size_t lost_sensor = j["lost_packets"]["sensor"].get<std::size_t>(),
                    lost_actuator = j["lost_packets"]["actuator"].get<std::size_t>();
  if (lost_sensor + lost_actuator)
    rows.push_back({"lost packets", fmt::format("{} sensor, {} actuator", lost_sensor, lost_actuator)});
  if (const std::size_t m = j["reconstruction_mismatches"].get<std::size_t>()) {
    rows.push_back({"mismatches", fmt::format("{} steps where what the controller received contradicts the model", m)});
  }
  rows.push_back({"seconds", fmt::format("{:.3f}", j["seconds"].get<double>())});
  std::cout << "simulate\n" << table(rows);
}

class SimulateCommand final : public Command {
 public:
  std::string_view name() const override { return "simulate"; }
  std::string_view summary() const override {
    return "the closed loop over a delaying network, with the specification checked";
  }
  std::string_view usage() const override {
    return "controller.sense -o DIR [--problem P.toml] [--plant F] [--model F] [--initial X0] [--steps K | --until-visits V]\n"
           "       [--runs R] [--seed S] [--delays max|uniform|trace --trace FILE] [--dropouts P|S,A] [--loss-bound S,A|none]\n"
           "       [--policy NAME] [--project I,J]";
  }
  std::string_view description() const override {
    return "Runs the concrete plant (its ODE, RK4, input held over each period) with the remote controller\n"
           "behind the network its model covers, as the model's rule declares it: packets delayed within the\n"
           "model's bounds, lost at most as often in a row as the model covers (--dropouts P, --loss-bound to\n"
           "go beyond), the actuator applying the newest arrived action and holding its input otherwise.\n"
           "The controller knows only what it received and sent: it tracks the NCS states consistent with\n"
           "that (the model's images met with each observation), follows the modes of a dynamic controller\n"
           "where every consistent state agrees, and picks by --policy an action admissible in all of them.\n"
           "Checked along every run: obstacles and avoid sets never entered, the safe set kept, and the\n"
           "targets visited (reach: once; recurrence: --until-visits times, default 2; persistence: inside\n"
           "at the end). Writes DIR/trace.csv (the first run), DIR/run.svg and DIR/summary.json; exit code 1\n"
           "with the first violating step when a check fails.\n"
           "Delay traces: CSV lines 'sensor,actuator' in sampling periods, one per step, replayed cyclically.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("output,o", po::value<std::string>()->required()->value_name("DIR"), "output folder")
        ("problem", po::value<std::string>()->value_name("FILE"), "problem file (the plant's ODE; default: the one the plant was abstracted from)")
        ("plant", po::value<std::string>()->value_name("FILE"), "a plant model whose problem file to use (default: the controller's)")
        ("model", po::value<std::string>()->value_name("FILE"), "the NCS model (default: the one the controller names)")
        ("initial", po::value<std::string>()->value_name("X0"), "initial plant state, e.g. 10,10 (default: the problem's)")
        ("steps", po::value<std::size_t>()->value_name("K"), "steps per run (with --until-visits: at most K; default 100 for safety, else 10000)")
        ("until-visits", po::value<std::size_t>()->value_name("V"), "stop a run once every target has V visits")
        ("runs", po::value<std::size_t>()->default_value(1)->value_name("R"), "number of seeded runs")
        ("seed", po::value<std::uint64_t>()->default_value(1)->value_name("S"), "seed of run 0 (run r uses S + r)")
        ("delays", po::value<std::string>()->default_value("uniform")->value_name("KIND"), "max | uniform | trace")
        ("trace", po::value<std::string>()->value_name("FILE"), "delay trace for --delays trace")
        ("dropouts", po::value<std::string>()->default_value("0")->value_name("P|S,A"), "probability that a packet is lost (within the loss bound); S,A: per channel, sensor and actuator")
        ("loss-bound", po::value<std::string>()->value_name("S,A"), "the most consecutive lost sensor and actuator packets (default: what the model covers; none: no limit)")
        ("policy", po::value<std::string>()->default_value("random")->value_name("NAME"), "choice among admissible actions: first, last, min, max, random")
        ("substeps", po::value<int>()->value_name("K"), "RK4 sub-steps per period of the simulated plant (default: the abstraction's)")
        ("disturbance", po::value<std::string>()->value_name("KIND"), "none | uniform | extreme: the additive disturbance w, held over each period, uniform within its bound or at a random corner (default: uniform when the problem bounds one)")
        ("disturbance-bound", po::value<std::string>()->value_name("W"), "|w_i| <= W_i per state axis (default: the problem's [disturbance] w; larger: beyond the model)")
        ("project", po::value<std::string>()->value_name("I,J"), "state axes of the picture (default 0,1)")
        ("force", po::bool_switch(), "simulate from an initial state outside the domain, until the first violation");
    // clang-format on
    hidden.add_options()("controller", po::value<std::string>()->required(), "the controller");
    positional.add("controller", 1);
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    SimulateStage stage;
    stage.controller_file = vm["controller"].as<std::string>();
    const std::string& cfile = stage.controller_file;
    if (vm.count("model")) stage.model_file = vm["model"].as<std::string>();
    if (vm.count("problem")) stage.problem_file = vm["problem"].as<std::string>();
    if (vm.count("plant")) stage.plant_file = vm["plant"].as<std::string>();
    if (vm.count("initial")) stage.initial = parse_numbers(vm["initial"].as<std::string>(), "--initial");
    if (vm.count("steps")) stage.steps = vm["steps"].as<std::size_t>();
    if (vm.count("until-visits")) stage.until_visits = vm["until-visits"].as<std::size_t>();
    stage.runs = vm["runs"].as<std::size_t>();
    stage.seed = vm["seed"].as<std::uint64_t>();
    stage.delays = vm["delays"].as<std::string>();
    if (vm.count("trace")) stage.trace_file = vm["trace"].as<std::string>();
    const std::string dropouts_text = vm["dropouts"].as<std::string>();
    const std::vector<double> dropouts = parse_numbers(dropouts_text, "--dropouts");
    if (dropouts.empty() || dropouts.size() > 2)
      throw Error(fmt::format("--dropouts '{}': one probability, or two (sensor,actuator)", dropouts_text),
                  ErrorCategory::usage);
    stage.sensor_dropout = dropouts.front();
    stage.actuator_dropout = dropouts.back();
    if (vm.count("loss-bound")) {
      const std::string lb = vm["loss-bound"].as<std::string>();
      if (lb == "none") {
        stage.loss_bound = std::make_pair(-1, -1);
      } else {
        const std::vector<double> v = parse_numbers(lb, "--loss-bound");
        if (v.size() != 2 || v[0] < 0 || v[1] < 0 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1])) {
          throw Error("--loss-bound: expected S,A (the most consecutive lost sensor and actuator packets) or none",
                      ErrorCategory::usage);
        }
        stage.loss_bound = std::make_pair(static_cast<int>(v[0]), static_cast<int>(v[1]));
      }
    }
    stage.policy = vm["policy"].as<std::string>();
    if (vm.count("substeps")) stage.substeps = vm["substeps"].as<int>();
    if (vm.count("disturbance")) stage.disturbance = vm["disturbance"].as<std::string>();
    if (vm.count("disturbance-bound"))
      stage.disturbance_bound = parse_numbers(vm["disturbance-bound"].as<std::string>(), "--disturbance-bound");
    stage.force = vm["force"].as<bool>();
    const fs::path dir = vm["output"].as<std::string>();
    // Checked before the runs: the picture's axes and the output folder.
    std::size_t ax = 0, ay = 1;
    stage.before_runs = [&](const Controller& c) {
      const auto axes =
          picture_axes(vm.count("project") ? std::optional<std::string>(vm["project"].as<std::string>()) : std::nullopt,
                       c.layout->slot(c.ncs.plant_state).grid);
      ax = axes.first;
      ay = axes.second;
      make_output_folder(dir);
    };
    const PluginRegistry registry(globals.plugin_search);
    SimulationBatch b = run_simulate(stage, registry);
    const Controller& c = b.controller;
    const Grid& xgrid = c.layout->slot(c.ncs.plant_state).grid;
    const Grid& ugrid = c.layout->slot(c.input).grid;
    const NcsStateCodec codec(c.layout, c.ncs);
    json& summary = b.summary;
    summary["trace"] = (dir / "trace.csv").string();
    summary["picture"] = (dir / "run.svg").string();
    std::string violation_line;
    if (b.first_violation) {
      const SimulationRun& v = b.runs[*b.first_violation];
      violation_line =
          fmt::format("VIOLATION in run {} at step {}: {}\n", *b.first_violation, v.violation->step, v.violation->what);
    }

    write_trace(dir / "trace.csv", b.runs[0], codec, ugrid, xgrid.dimension());
    if (b.first_violation && *b.first_violation != 0) {
      const fs::path file = dir / fmt::format("violation-run-{}.csv", *b.first_violation);
      write_trace(file, b.runs[*b.first_violation], codec, ugrid, xgrid.dimension());
      summary["violation_trace"] = file.string();
    }
    const std::string title = fmt::format("{}: {} run{} from {}", fs::path(cfile).filename().string(), stage.runs,
                                          stage.runs == 1 ? "" : "s", values_text(b.initial));
    write_file_atomically(dir / "run.svg", [&](std::ostream& out) { out << run_svg(c, ax, ay, b.runs, title); });
    write_file_atomically(dir / "summary.json", [&](std::ostream& out) { out << summary.dump(2) << '\n'; });

    if (globals.json) {
      std::cout << summary.dump(2) << '\n';
    } else if (globals.quiet) {
      std::cout << violation_line;
    } else {
      print_table(summary, b.target_names);
      if (b.options.disturbance != DisturbanceMode::none) {
        std::cout << fmt::format("disturbance: {} within ±{} per period\n",
                                 b.options.disturbance == DisturbanceMode::uniform ? "uniform" : "extreme (corners)",
                                 values_text(b.options.disturbance_bound));
      }
      std::cout << violation_line;
      std::cout << fmt::format("trace: {}\npicture: {}\n", (dir / "trace.csv").string(), (dir / "run.svg").string());
    }
    return b.first_violation ? exit_bad_input : exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_simulate_command() { return std::make_unique<SimulateCommand>(); }

}  // namespace sense::cli
