// sense-ns3: a synthesized controller's closed loop over a simulated network
// (ns-3), and the calibration that finds the delay and loss bounds a channel
// needs (docs/simulation.md, "Over a simulated network").
#include "calibration.hpp"
#include "channel_config.hpp"
#include "co_simulation.hpp"
#include "output_folder.hpp"
#include "simulation_report.hpp"
#include "text.hpp"

#include <sense/atomic_file.hpp>
#include <sense/error.hpp>
#include <sense/ncs_state.hpp>
#include <sense/problem.hpp>
#include <sense/progress.hpp>
#include <sense/text_values.hpp>
#include <sense/version.hpp>

#include <boost/program_options.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;
using nlohmann::json;

constexpr int exit_ok = 0, exit_failed = 1, exit_usage = 2, exit_internal = 3;

const char* const overview =
    "sense-ns3: a controller's closed loop over a simulated network (ns-3)\n"
    "\n"
    "usage: sense-ns3 run CONTROLLER -o DIR --channel CHANNEL [options]\n"
    "       sense-ns3 calibrate -o DIR --channel CHANNEL (--problem P.toml | --tau T) [options]\n"
    "       sense-ns3 COMMAND --help\n"
    "\n"
    "  run        the plant, the remote controller and the actuator as nodes of an ns-3 network,\n"
    "             the specification checked along every run, the network's delays and losses\n"
    "             measured against the model's bounds\n"
    "  calibrate  the channel under the loop's traffic without a controller: the delay and loss\n"
    "             bounds a model must cover for it (what to give `sense-engine expand`)\n"
    "\n"
    "CHANNEL: csma, wifi (the built-in set-ups) or a channel file (.toml, docs/simulation.md).\n"
    "Exit codes: 0 done (run: no violation), 1 a violation or bad input, 2 bad usage, 3 internal error.\n";

struct Common {
  bool json = false, quiet = false;
};

void add_common(po::options_description& o) {
  // clang-format off
  o.add_options()
      ("help,h", "this help")
      ("output,o", po::value<std::string>()->required()->value_name("DIR"), "output folder")
      ("channel", po::value<std::string>()->required()->value_name("CHANNEL"), "csma, wifi or a channel file (.toml)")
      ("phase", po::value<double>()->default_value(0.5, "0.5")->value_name("F"), "the controller runs F periods after each sampling instant (0 < F < 1)")
      ("steps", po::value<std::size_t>()->value_name("K"), "steps per run")
      ("runs", po::value<std::size_t>()->default_value(1)->value_name("R"), "number of runs (run r: ns-3 run number S + r)")
      ("seed", po::value<std::uint64_t>()->default_value(1)->value_name("S"), "seed of run 0")
      ("json", po::bool_switch(), "the summary as JSON on standard output")
      ("quiet,q", po::bool_switch(), "no summary (errors and violations only)");
  // clang-format on
}

po::variables_map parse(int argc, char** argv, const po::options_description& visible,
                        const po::options_description& hidden, const po::positional_options_description& positional,
                        const std::string& help) {
  po::options_description all;
  all.add(visible).add(hidden);
  po::variables_map vm;
  po::store(po::command_line_parser(argc, argv).options(all).positional(positional).run(), vm);
  if (vm.count("help")) {
    std::cout << help << "\n\n" << visible << '\n';
    std::exit(exit_ok);
  }
  po::notify(vm);
  return vm;
}

void print_channel(const char* name, const json& c) {
  const json& d = c["delay_seconds"];
  std::cout << fmt::format("{}: {} sent, {} delivered, {} lost", name, c["sent"].get<std::size_t>(),
                           c["delivered"].get<std::size_t>(), c["lost"].get<std::size_t>());
  if (c.contains("bound")) std::cout << fmt::format(", {} beyond the delay bound", c["late"].get<std::size_t>());
  std::cout << '\n';
  if (!d.is_null()) {
    std::cout << fmt::format("  delay (s): min {:.6f}  p50 {:.6f}  p99 {:.6f}  max {:.6f}\n", d["min"].get<double>(),
                             d["p50"].get<double>(), d["p99"].get<double>(), d["max"].get<double>());
  }
  std::string histogram;
  for (const auto& [p, n] : c["periods"].items()) histogram += fmt::format("  {}: {}", p, n.get<std::size_t>());
  std::cout << "  periods (as the model counts them):" << histogram << '\n';
  std::cout << fmt::format("  longest run of lost or late packets: {}\n", c["longest_loss_run"].get<std::size_t>());
}

// Every packet of both channels: when it was sent and arrived (simulated seconds) and its delay
// as the model counts it.
void write_packets(const fs::path& file, const std::vector<sense::ns3cosim::PacketRecord>& sensor,
                   const std::vector<sense::ns3cosim::PacketRecord>& actuator) {
  sense::write_file_atomically(file, [&](std::ostream& out) {
    out << "channel,run,step,sent,arrived,periods\n";
    for (const auto& [name, packets] : {std::pair{"sensor", &sensor}, std::pair{"actuator", &actuator}}) {
      for (const sense::ns3cosim::PacketRecord& p : *packets) {
        out << name << ',' << p.run << ',' << p.step << ',' << fmt::format("{:.9f}", p.sent) << ','
            << (p.arrived ? fmt::format("{:.9f}", *p.arrived) : "lost") << ','
            << (p.periods ? std::to_string(*p.periods) : "") << '\n';
      }
    }
  });
}

int run_command(int argc, char** argv) {
  po::options_description visible("sense-ns3 run options");
  add_common(visible);
  // clang-format off
  visible.add_options()
      ("problem", po::value<std::string>()->value_name("FILE"), "problem file (the plant's ODE; default: the controller's)")
      ("plant", po::value<std::string>()->value_name("FILE"), "a plant model whose problem file to use")
      ("model", po::value<std::string>()->value_name("FILE"), "the NCS model (default: the one the controller names)")
      ("initial", po::value<std::string>()->value_name("X0"), "initial plant state (default: the problem's)")
      ("until-visits", po::value<std::size_t>()->value_name("V"), "stop a run once every target has V visits")
      ("policy", po::value<std::string>()->default_value("random")->value_name("NAME"), "choice among admissible actions: first, last, min, max, random")
      ("substeps", po::value<int>()->value_name("K"), "RK4 sub-steps per period of the simulated plant")
      ("disturbance", po::value<std::string>()->value_name("KIND"), "none | uniform | extreme (default: uniform when the problem bounds one)")
      ("disturbance-bound", po::value<std::string>()->value_name("W"), "|w_i| <= W_i per state axis (default: the problem's)")
      ("project", po::value<std::string>()->value_name("I,J"), "state axes of the picture (default 0,1)")
      ("plugin-path", po::value<std::vector<std::string>>()->composing()->value_name("DIR"), "also load plugins from DIR")
      ("force", po::bool_switch(), "run from an initial state outside the domain, until the first violation");
  // clang-format on
  po::options_description hidden;
  hidden.add_options()("controller", po::value<std::string>()->required(), "the controller");
  po::positional_options_description positional;
  positional.add("controller", 1);
  const po::variables_map vm =
      parse(argc, argv, visible, hidden, positional,
            "usage: sense-ns3 run CONTROLLER -o DIR --channel CHANNEL [options]\n\n"
            "Runs the controller's closed loop over an ns-3 network: the plant (the problem's ODE, with its\n"
            "disturbance) samples every tau and sends its state in a timestamped UDP packet; the remote\n"
            "controller runs phase*tau later on the packets that have arrived (it knows what it received and\n"
            "sent, nothing else: sense's RemoteSession, the step function codegen emits); the actuator applies\n"
            "the newest action that has arrived at a sampling instant. The channel carries cross traffic as\n"
            "configured. Checked along every run as `sense-engine simulate` checks it; measured: each packet's\n"
            "delay as the model counts it and whether it stayed within the model's bounds.\n"
            "Writes DIR/trace.csv (the first run), DIR/run.svg, DIR/packets.csv, DIR/summary.json and, when\n"
            "run 0 lost no packet, DIR/delays.csv (its delays, for `sense-engine simulate --delays trace`).\n"
            "Exit code 1 when a run violates the specification.");
  const Common common{vm["json"].as<bool>(), vm["quiet"].as<bool>()};

  sense::ns3cosim::CoSimulation cosim;
  sense::SimulateStage& stage = cosim.stage;
  stage.controller_file = vm["controller"].as<std::string>();
  if (vm.count("model")) stage.model_file = vm["model"].as<std::string>();
  if (vm.count("problem")) stage.problem_file = vm["problem"].as<std::string>();
  if (vm.count("plant")) stage.plant_file = vm["plant"].as<std::string>();
  if (vm.count("initial")) stage.initial = sense::parse_numbers(vm["initial"].as<std::string>(), "--initial");
  if (vm.count("steps")) stage.steps = vm["steps"].as<std::size_t>();
  if (vm.count("until-visits")) stage.until_visits = vm["until-visits"].as<std::size_t>();
  stage.runs = vm["runs"].as<std::size_t>();
  stage.seed = vm["seed"].as<std::uint64_t>();
  stage.policy = vm["policy"].as<std::string>();
  if (vm.count("substeps")) stage.substeps = vm["substeps"].as<int>();
  if (vm.count("disturbance")) stage.disturbance = vm["disturbance"].as<std::string>();
  if (vm.count("disturbance-bound"))
    stage.disturbance_bound = sense::parse_numbers(vm["disturbance-bound"].as<std::string>(), "--disturbance-bound");
  stage.force = vm["force"].as<bool>();
  cosim.channel = sense::ns3cosim::read_channel(vm["channel"].as<std::string>());
  cosim.phase = vm["phase"].as<double>();
  const fs::path dir = vm["output"].as<std::string>();
  const std::optional<std::string> project =
      vm.count("project") ? std::optional<std::string>(vm["project"].as<std::string>()) : std::nullopt;
  std::size_t ax = 0, ay = 1;
  stage.before_runs = [&](const sense::Controller& c) {
    std::tie(ax, ay) = sense::cli::picture_axes(project, c.layout->slot(c.ncs.plant_state).grid);
    sense::cli::make_output_folder(dir);
  };
  sense::set_terminal_progress(!common.quiet && !common.json);
  sense::PluginSearch search;
  if (vm.count("plugin-path")) {
    for (const std::string& p : vm["plugin-path"].as<std::vector<std::string>>()) search.paths.emplace_back(p);
  }
  const sense::PluginRegistry registry(search);
  sense::ns3cosim::CoSimulationResult r = sense::ns3cosim::co_simulate(cosim, registry);

  const sense::Controller& c = r.controller;
  const sense::Grid& xgrid = c.layout->slot(c.ncs.plant_state).grid;
  const sense::Grid& ugrid = c.layout->slot(c.input).grid;
  const sense::NcsStateCodec codec(c.layout, c.ncs);
  json& summary = r.summary;
  summary["channel"] = sense::ns3cosim::to_json(cosim.channel);
  summary["trace"] = (dir / "trace.csv").string();
  summary["picture"] = (dir / "run.svg").string();
  summary["packets"] = (dir / "packets.csv").string();
  sense::cli::write_trace(dir / "trace.csv", r.runs[0], codec, ugrid, xgrid.dimension());
  const std::string title = fmt::format("{} over {}: {} run{} from {}",
                                        fs::path(stage.controller_file).filename().string(),
                                        summary["channel"]["type"].get<std::string>(), stage.runs,
                                        stage.runs == 1 ? "" : "s", sense::values_text(r.initial));
  sense::write_file_atomically(dir / "run.svg",
                               [&](std::ostream& out) { out << sense::cli::run_svg(c, ax, ay, r.runs, title); });
  write_packets(dir / "packets.csv", r.sensor_packets, r.actuator_packets);
  if (r.replay) {
    summary["replay_trace"] = (dir / "delays.csv").string();
    sense::write_file_atomically(dir / "delays.csv", [&](std::ostream& out) {
      out << "# the delays of run 0 in sampling periods: sense-engine simulate --delays trace --trace delays.csv\n"
             "sensor,actuator\n";
      for (const auto& [sensor, actuator] : *r.replay) out << sensor << ',' << actuator << '\n';
    });
  } else {
    summary["replay_trace"] = nullptr;  // a packet of run 0 was lost or late: no trace replays it
    std::error_code ec;
    fs::remove(dir / "delays.csv", ec);  // an earlier run's would not belong to this one
  }
  sense::write_file_atomically(dir / "summary.json", [&](std::ostream& out) { out << summary.dump(2) << '\n'; });

  std::string violation;
  if (r.first_violation) {
    const sense::SimulationRun& v = r.runs[*r.first_violation];
    violation =
        fmt::format("VIOLATION in run {} at step {}: {}\n", *r.first_violation, v.violation->step, v.violation->what);
  }
  const bool within = summary["network"]["within_bounds"].get<bool>();
  const std::string beyond = within ? ""
                                    : "the network went beyond the model's bounds (packets later than the delay "
                                      "bound or more lost in a row than the model covers)\n";
  if (common.json) {
    std::cout << summary.dump(2) << '\n';
  } else if (common.quiet) {
    std::cout << violation;
  } else {
    std::vector<std::vector<std::string>> rows = {
        {"runs", std::to_string(stage.runs)},
        {"steps", std::to_string(summary["steps"].get<std::size_t>())},
        {"violations", std::to_string(summary["violations"].get<std::size_t>())},
        {"mismatches", std::to_string(summary["reconstruction_mismatches"].get<std::size_t>())},
        {"beyond bounds",
         fmt::format("{} of {} runs",
                     std::count_if(summary["network"]["per_run"].begin(), summary["network"]["per_run"].end(),
                                   [](const json& r) { return !r["within_bounds"].get<bool>(); }),
                     stage.runs)},
        {"simulated", fmt::format("{:.1f} s", summary["network"]["simulated_seconds"].get<double>())},
        {"seconds", fmt::format("{:.3f}", summary["seconds"].get<double>())}};
    for (const auto& [name, v] : summary["visits"].items())
      rows.insert(rows.begin() + 3, {"visits " + name, std::to_string(v.get<std::size_t>()) + " (fewest in a run)"});
    std::cout << "sense-ns3 run\n" << sense::cli::table(rows);
    print_channel("sensor to controller", summary["network"]["sensor"]);
    print_channel("controller to actuator", summary["network"]["actuator"]);
    std::cout << beyond << violation;
    std::cout << fmt::format("trace: {}\npicture: {}\npackets: {}\n", (dir / "trace.csv").string(),
                             (dir / "run.svg").string(), (dir / "packets.csv").string());
  }
  if (!within && !common.json) std::cerr << "warning: " << beyond;
  return r.first_violation ? exit_failed : exit_ok;
}

int calibrate_command(int argc, char** argv) {
  po::options_description visible("sense-ns3 calibrate options");
  add_common(visible);
  // clang-format off
  visible.add_options()
      ("problem", po::value<std::string>()->value_name("FILE"), "the loop's problem file: tau and the packet sizes")
      ("acks", po::bool_switch(), "measurements carry the applied input (rule option acks=true)")
      ("tau", po::value<double>()->value_name("T"), "sampling period (seconds), without --problem")
      ("measurement-bytes", po::value<std::size_t>()->value_name("B"), "measurement packet payload, without --problem")
      ("action-bytes", po::value<std::size_t>()->value_name("B"), "action packet payload, without --problem")
      ("quantile", po::value<double>()->default_value(1.0, "1")->value_name("Q"), "the share of delivered packets the delay bounds cover; the rest count as lost");
  // clang-format on
  const po::variables_map vm =
      parse(argc, argv, visible, {}, {},
            "usage: sense-ns3 calibrate -o DIR --channel CHANNEL (--problem P.toml | --tau T) [options]\n\n"
            "Runs the channel with the loop's traffic (one measurement at each sampling instant, one action\n"
            "phase*tau later, of the loop's packet sizes, the channel's cross traffic) and no controller, and\n"
            "measures each packet's delay as a model counts it (sampling periods). Suggests the delay bounds\n"
            "covering the --quantile of the delivered packets, and the loss bounds that count every packet\n"
            "beyond them as lost, as options for `sense-engine expand`. Writes DIR/histogram.csv,\n"
            "DIR/packets.csv and DIR/summary.json. Default 1000 steps.");
  const Common common{vm["json"].as<bool>(), vm["quiet"].as<bool>()};
  sense::ns3cosim::Calibration cal;
  cal.channel = sense::ns3cosim::read_channel(vm["channel"].as<std::string>());
  cal.phase = vm["phase"].as<double>();
  if (vm.count("steps")) cal.steps = vm["steps"].as<std::size_t>();
  cal.runs = vm["runs"].as<std::size_t>();
  cal.seed = vm["seed"].as<std::uint64_t>();
  cal.quantile = vm["quantile"].as<double>();
  if (vm.count("problem")) {
    if (vm.count("tau") || vm.count("measurement-bytes") || vm.count("action-bytes"))
      throw sense::Error(
          "--problem gives tau and the packet sizes: not with --tau, --measurement-bytes, --action-bytes",
          sense::ErrorCategory::usage);
    const sense::Problem p = sense::load_problem(vm["problem"].as<std::string>());
    cal.tau = p.sampling.tau;
    cal.measurement_bytes =
        sense::ns3cosim::measurement_bytes(p.states.dimension(), p.inputs.dimension(), vm["acks"].as<bool>());
    cal.action_bytes = sense::ns3cosim::action_bytes(p.inputs.dimension());
  } else {
    if (!vm.count("tau")) throw sense::Error("give --problem P.toml or --tau T", sense::ErrorCategory::usage);
    cal.tau = vm["tau"].as<double>();
    if (vm.count("measurement-bytes")) cal.measurement_bytes = vm["measurement-bytes"].as<std::size_t>();
    if (vm.count("action-bytes")) cal.action_bytes = vm["action-bytes"].as<std::size_t>();
  }
  const fs::path dir = vm["output"].as<std::string>();
  sense::cli::make_output_folder(dir);
  sense::set_terminal_progress(!common.quiet && !common.json);
  const sense::ns3cosim::CalibrationResult r = sense::ns3cosim::calibrate(cal);
  json summary = r.summary;
  summary["histogram"] = (dir / "histogram.csv").string();
  summary["packets"] = (dir / "packets.csv").string();
  sense::write_file_atomically(dir / "histogram.csv", [&](std::ostream& out) {
    out << "channel,periods,packets\n";
    for (const auto& [name, report] : {std::pair{"sensor", &r.sensor}, std::pair{"actuator", &r.actuator}}) {
      for (const auto& [p, n] : report->periods) out << name << ',' << p << ',' << n << '\n';
      out << name << ",lost," << report->lost << '\n';
    }
  });
  write_packets(dir / "packets.csv", r.sensor_packets, r.actuator_packets);
  sense::write_file_atomically(dir / "summary.json", [&](std::ostream& out) { out << summary.dump(2) << '\n'; });
  if (common.json) {
    std::cout << summary.dump(2) << '\n';
  } else if (!common.quiet) {
    std::cout << fmt::format("sense-ns3 calibrate: {} steps x {} run{}, tau {} s\n", cal.steps, cal.runs,
                             cal.runs == 1 ? "" : "s", sense::format_value(cal.tau));
    print_channel("sensor to controller", summary["sensor"]);
    print_channel("controller to actuator", summary["actuator"]);
    std::cout << fmt::format(
        "bounds covering {} of the delivered packets: --sc {}:{} --ca {}:{}, losses {} (sensor) {} (actuator)\n",
        sense::format_value(cal.quantile), r.bounds.sc_min, r.bounds.sc_max, r.bounds.ca_min, r.bounds.ca_max,
        r.sensor_losses, r.actuator_losses);
    std::cout << "expand " << summary["expand"]["information"].get<std::string>() << '\n';
    if (!summary["expand"]["prolonged"].is_null())
      std::cout << "expand " << summary["expand"]["prolonged"].get<std::string>() << '\n';
    std::cout << fmt::format("histogram: {}\npackets: {}\n", (dir / "histogram.csv").string(),
                             (dir / "packets.csv").string());
  }
  return exit_ok;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string command = argc > 1 ? argv[1] : "";
  try {
    if (command == "run") return run_command(argc - 1, argv + 1);
    if (command == "calibrate") return calibrate_command(argc - 1, argv + 1);
    if (command == "--version") {
      std::cout << "sense-ns3 " << sense::version_string << "\n";
      return exit_ok;
    }
    if (command == "--help" || command == "-h" || command == "help") {
      std::cout << overview;
      return exit_ok;
    }
    std::cerr << (command.empty() ? std::string("sense-ns3: no command")
                                  : "sense-ns3: unknown command '" + command + "'")
              << " (run, calibrate; sense-ns3 --help)\n";
    return exit_usage;
  } catch (const po::error& e) {
    std::cerr << "sense-ns3 " << command << ": " << e.what() << "\nTry 'sense-ns3 " << command << " --help'\n";
    return exit_usage;
  } catch (const sense::Error& e) {
    std::cerr << "sense-ns3 " << command << ": " << e.what() << '\n';
    return e.category() == sense::ErrorCategory::usage   ? exit_usage
        : e.category() == sense::ErrorCategory::internal ? exit_internal
                                                         : exit_failed;
  } catch (const std::bad_alloc&) {
    std::cerr << "sense-ns3 " << command << ": out of memory\n";
    return exit_failed;
  } catch (const std::exception& e) {
    std::cerr << "sense-ns3 " << command << ": internal error: " << e.what() << '\n';
    return exit_internal;
  }
}
