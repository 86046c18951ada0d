// sense-engine simulate controller.sense: the closed loop over a delaying
// network (sense/simulation.hpp), with a trace, a picture and the
// specification checked along every run.
#include "cli.hpp"
#include "projection.hpp"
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
#include <sense/simulation.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <ostream>

#include <unistd.h>

namespace sense::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string values_text(const std::vector<double>& v) {
  std::vector<std::string> parts;
  for (double x : v) parts.push_back(format_value(x));
  return fmt::format("({})", fmt::join(parts, ", "));
}

// The NCS state as the command line writes it: "10,10/q/1,1/1,1".
std::string state_text(const NcsStateCodec& codec, const Element& s) {
  const json j = codec.to_json(s);
  std::vector<std::string> slots;
  for (const std::string& name : codec.written_slots()) {
    const json& v = j.at(name);
    if (v.is_string()) {
      slots.push_back(v.get<std::string>());
    } else {
      std::vector<std::string> parts;
      for (const json& x : v) parts.push_back(format_value(x.get<double>()));
      slots.push_back(fmt::format("{}", fmt::join(parts, ",")));
    }
  }
  return fmt::format("{}", fmt::join(slots, "/"));
}

void write_trace(const fs::path& file, const SimulationRun& run, const NcsStateCodec& codec, const Grid& ugrid,
                 std::size_t dims) {
  write_file_atomically(file, [&](std::ostream& o) {
    o << "step,time";
    for (std::size_t i = 0; i < dims; ++i) o << ",x" << i;
    o << ",measured_at";
    for (std::size_t i = 0; i < dims; ++i) o << ",y" << i;
    o << ",ncs_state,mode";
    for (std::size_t i = 0; i < ugrid.dimension(); ++i) o << ",action" << i;
    for (std::size_t i = 0; i < ugrid.dimension(); ++i) o << ",applied" << i;
    o << ",sensor_delay,actuator_delay,consistent_states\n";
    for (const SimulationStep& s : run.steps) {
      o << s.step << ',' << format_value(s.time);
      for (double v : s.state) o << ',' << format_value(v);
      o << ',' << (s.measurement_step ? std::to_string(*s.measurement_step) : "");
      for (std::size_t i = 0; i < dims; ++i) o << ',' << (s.measurement.empty() ? "" : format_value(s.measurement[i]));
      o << ",\"" << (s.ncs_state.empty() ? "" : state_text(codec, s.ncs_state)) << "\"," << s.mode;
      const std::vector<double> a = s.action ? ugrid.values_of(*s.action) : std::vector<double>{};
      for (std::size_t i = 0; i < ugrid.dimension(); ++i) o << ',' << (a.empty() ? "" : format_value(a[i]));
      for (std::size_t i = 0; i < ugrid.dimension(); ++i)
        o << ',' << (s.applied.empty() ? "" : format_value(s.applied[i]));
      auto delay = [](const std::optional<double>& d) { return d ? fmt::format("{:.4f}", *d) : std::string("lost"); };
      const bool last = !s.action;
      o << ',' << (last && !s.sensor_delay ? "" : delay(s.sensor_delay)) << ','
        << (last && !s.actuator_delay ? "" : delay(s.actuator_delay)) << ',' << s.consistent_states << '\n';
    }
  });
}

std::string run_svg(const Controller& c, std::size_t ax, std::size_t ay, const std::vector<SimulationRun>& runs,
                    const std::string& title) {
  const std::size_t x1 = c.ncs.plant_state;
  const Grid& g = c.layout->slot(x1).grid;
  const Projector proj(c, x1, ax, ay);
  const bool planar = g.dimension() == 2;
  Raster obstacles{g.axis(ax).points, g.axis(ay).points,
                   std::vector<std::uint8_t>(g.axis(ax).points * g.axis(ay).points, 0)};
  for (const auto& [name, set] : c.sets) {
    if (name == "obstacles" && planar) obstacles = proj.raster(set.function());
  }
  std::vector<std::pair<std::string, Raster>> targets;
  for (const auto& [name, set] : c.acceptance.targets) targets.emplace_back(name, proj.raster(set.function()));
  std::vector<std::pair<std::string, Raster>> avoid;
  for (const auto& [name, set] : c.acceptance.avoid) avoid.emplace_back(name, proj.raster(set.function()));

  const double cell = std::max(2.0, std::min(12.0, 720.0 / static_cast<double>(std::max(obstacles.w, obstacles.h))));
  const double margin = 40, width = cell * static_cast<double>(obstacles.w),
               height = cell * static_cast<double>(obstacles.h);
  const Axis& X = g.axis(ax);
  const Axis& Y = g.axis(ay);
  auto px = [&](double v) { return margin + cell * ((v - X.first) / X.eta + 0.5); };
  auto py = [&](double v) { return margin + cell * (static_cast<double>(obstacles.h) - 0.5 - (v - Y.first) / Y.eta); };
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<title>{}</title>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      width + 2 * margin, height + 2 * margin + 40, title);
  auto rect = [&](std::uint64_t x, std::uint64_t y, const char* fill, const char* extra) {
    out += fmt::format("<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"{}\"{}/>\n",
                       margin + cell * static_cast<double>(x), margin + cell * static_cast<double>(obstacles.h - 1 - y),
                       cell, cell, fill, extra);
  };
  for (std::uint64_t y = 0; y < obstacles.h; ++y) {
    for (std::uint64_t x = 0; x < obstacles.w; ++x) {
      if (obstacles.at(x, y)) rect(x, y, "#444444", "");
      for (const auto& [name, r] : avoid) {
        if (r.at(x, y)) rect(x, y, "#d62728", " fill-opacity=\"0.4\"");
      }
      for (std::size_t t = 0; t < targets.size(); ++t) {
        if (targets[t].second.at(x, y)) rect(x, y, target_colour(t).hex, " fill-opacity=\"0.45\"");
      }
    }
  }
  // Up to 20 runs: the first in black, the others light.
  for (std::size_t r = std::min<std::size_t>(runs.size(), 20); r-- > 0;) {
    std::string points;
    for (const SimulationStep& s : runs[r].steps)
      points += fmt::format("{:.2f},{:.2f} ", px(s.state[ax]), py(s.state[ay]));
    out +=
        fmt::format("<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-opacity=\"{}\"/>\n",
                    points, r == 0 ? "black" : "#555555", r == 0 ? 1.5 : 0.8, r == 0 ? 1.0 : 0.35);
  }
  if (!runs.empty() && !runs[0].steps.empty()) {
    const auto& s0 = runs[0].steps.front().state;
    out += fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"red\" stroke=\"black\"/>\n", px(s0[ax]),
                       py(s0[ay]), std::max(3.0, cell * 0.6));
    if (runs[0].violation) {
      const auto& v = runs[0].steps.back().state;
      out +=
          fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" fill=\"red\" font-size=\"16\">✗</text>\n", px(v[ax]), py(v[ay]));
    }
  }
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"none\" stroke=\"black\"/>\n",
                     margin, margin, width, height);
  out += fmt::format("<text x=\"{}\" y=\"{:.2f}\">{}</text>\n", margin, margin + height + 16, format_value(X.first));
  out += fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" text-anchor=\"end\">{} (axis {})</text>\n", margin + width,
                     margin + height + 16, format_value(X.last()), ax);
  out += fmt::format("<text x=\"{}\" y=\"{:.2f}\" text-anchor=\"end\">{}</text>\n", margin - 4, margin + height,
                     format_value(Y.first));
  out += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>\n", margin - 4, margin + 10,
                     format_value(Y.last()));
  out += vertical_axis_title(margin, height, ay);
  out += fmt::format("<text x=\"{}\" y=\"24\" font-size=\"14\">{}</text>\n", margin, title);
  std::string legend = planar ? "dark: obstacle" : "obstacles not drawn (projection)";
  for (std::size_t t = 0; t < targets.size(); ++t)
    legend += fmt::format("  {}: {}", target_colour(t).name, targets[t].first);
  legend += "  line: trajectory  dot: start";
  out += fmt::format("<text x=\"{}\" y=\"{:.2f}\">{}</text>\n</svg>\n", margin, margin + height + 34, legend);
  return out;
}

// The NCS model the controller's belief follows: --model, or the one the controller names.
NcsFile model_for(const po::variables_map& vm, const ControllerFile& cf, const std::string& cfile) {
  const auto named = ncs_file_for(vm, "model", cf.controller.provenance, cfile);
  if (!named) throw Error("give the NCS model (--model): the controller does not name the file", ErrorCategory::usage);
  const std::string& mfile = *named;
  NcsFile nf = read_ncs(mfile);
  if (!nf.model.execution) {
    throw Error(
        fmt::format("{}: rule '{}' declares no execution semantics (what the remote controller observes and "
                    "which network its model covers), so its controllers cannot be simulated",
                    mfile, nf.model.rule));
  }
  return nf;
}

// The problem file of the plant's ODE: --problem, the one --plant's file names, or the controller's.
std::string problem_file_for(const po::variables_map& vm, const Controller& c, const std::string& cfile) {
  if (vm.count("problem")) return vm["problem"].as<std::string>();
  if (vm.count("plant")) {
    const std::string pfile = vm["plant"].as<std::string>();
    const Archive pa = read_archive(pfile, Context::get());
    if (pa.metadata.kind != ArtifactKind::plant) {
      throw Error(
          fmt::format("{}: expected a plant model, found a file of kind {}", pfile, to_string(pa.metadata.kind)));
    }
    if (!pa.metadata.extra.contains("problem_file"))
      throw Error(fmt::format("give the problem file (--problem): {} does not name it", pfile), ErrorCategory::usage);
    return pa.metadata.extra["problem_file"].get<std::string>();
  }
  if (c.provenance.contains("problem_file")) return c.provenance["problem_file"].get<std::string>();
  throw Error(fmt::format("give the problem file (--problem): {} does not name it", cfile), ErrorCategory::usage);
}

// The problem, checked against the controller's grids and sampling period.
Problem checked_problem(const std::string& file, const Controller& c, const NcsFile& nf) {
  Problem problem = load_problem(file);
  const Grid& xgrid = c.layout->slot(c.ncs.plant_state).grid;
  const Grid& ugrid = c.layout->slot(c.input).grid;
  if (!(problem.states == xgrid) || !(problem.inputs == ugrid)) {
    throw Error(fmt::format("{} does not match the controller's plant: its {} grid differs", file,
                            problem.states == xgrid ? "input" : "state"));
  }
  const std::optional<double> tau = c.tau ? c.tau : nf.archive.metadata.tau;
  if (tau && std::abs(*tau - problem.sampling.tau) > 1e-12 * std::max(1.0, *tau)) {
    throw Error(fmt::format("{} does not match the controller's plant: tau {} (the model's: {})", file,
                            format_value(problem.sampling.tau), format_value(*tau)));
  }
  if (c.provenance.contains("nint")) problem.sampling.nint = c.provenance["nint"].get<int>();
  return problem;
}

std::vector<double> initial_state_of(const po::variables_map& vm, const Controller& c, const Problem& problem) {
  if (vm.count("initial")) return parse_numbers(vm["initial"].as<std::string>(), "--initial");
  if (c.provenance.contains("initial_state")) return c.provenance["initial_state"].get<std::vector<double>>();
  if (problem.pipeline.initial_state) return *problem.pipeline.initial_state;
  throw Error("give the initial state (--initial X0)", ErrorCategory::usage);
}

std::vector<double> initial_input_of(const Controller& c, const Problem& problem) {
  if (c.provenance.contains("initial_input")) return c.provenance["initial_input"].get<std::vector<double>>();
  if (problem.pipeline.initial_input) return *problem.pipeline.initial_input;
  const Grid& ugrid = c.layout->slot(c.input).grid;
  return ugrid.values_of(std::vector<std::uint64_t>(ugrid.dimension(), 0));
}

// The network: the model's delay and loss bounds, --loss-bound going beyond.
NetworkBounds bounds_for(const po::variables_map& vm, const Controller& c, const ClosedLoop& loop) {
  NetworkBounds bounds = network_bounds(c.ncs.delays, loop.semantics());
  if (!vm.count("loss-bound")) return bounds;
  const std::string lb = vm["loss-bound"].as<std::string>();
  if (lb == "none") {
    bounds.sensor_losses = bounds.actuator_losses = -1;
    return bounds;
  }
  const std::vector<double> v = parse_numbers(lb, "--loss-bound");
  if (v.size() != 2 || v[0] < 0 || v[1] < 0 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1])) {
    throw Error("--loss-bound: expected S,A (the most consecutive lost sensor and actuator packets) or none",
                ErrorCategory::usage);
  }
  bounds.sensor_losses = static_cast<int>(v[0]);
  bounds.actuator_losses = static_cast<int>(v[1]);
  return bounds;
}

struct DelayChoice {
  std::string kind;
  DelayProfile profile = DelayProfile::uniform;
  std::vector<PacketDelays> trace;
};
DelayChoice delays_for(const po::variables_map& vm, const NetworkBounds& bounds) {
  DelayChoice d{vm["delays"].as<std::string>(), DelayProfile::uniform, {}};
  if (d.kind == "max") {
    d.profile = DelayProfile::max;
  } else if (d.kind == "trace") {
    d.profile = DelayProfile::trace;
    if (!vm.count("trace")) throw Error("--delays trace needs --trace FILE", ErrorCategory::usage);
    d.trace = read_delay_trace(vm["trace"].as<std::string>(), bounds);
  } else if (d.kind != "uniform") {
    throw Error(fmt::format("--delays '{}': expected max, uniform or trace", d.kind), ErrorCategory::usage);
  }
  return d;
}

// The state axes the picture shows.
std::pair<std::size_t, std::size_t> picture_axes(const po::variables_map& vm, const Grid& xgrid) {
  std::size_t ax = 0, ay = 1;
  if (vm.count("project")) {
    const std::vector<double> p = parse_numbers(vm["project"].as<std::string>(), "--project");
    if (p.size() != 2 || p[0] < 0 || p[1] < 0 || p[0] != std::floor(p[0]) || p[1] != std::floor(p[1]) || p[0] == p[1]) {
      throw Error("--project: expected two different axis indices I,J", ErrorCategory::usage);
    }
    ax = static_cast<std::size_t>(p[0]);
    ay = static_cast<std::size_t>(p[1]);
  }
  if (ax >= xgrid.dimension() || ay >= xgrid.dimension()) {
    if (vm.count("project") || xgrid.dimension() >= 2) {
      throw Error(fmt::format("--project {},{}: the plant has {} state axes (0..{})", ax, ay, xgrid.dimension(),
                              xgrid.dimension() - 1),
                  ErrorCategory::usage);
    }
    ay = ax;  // 1-D plants: a degenerate picture
  }
  return {ax, ay};
}

// Runs long enough for the goal to show: reach once, every target twice for visit_each, else 100 steps.
SimulationOptions run_options(const po::variables_map& vm, const Controller& c, std::vector<double> x0) {
  SimulationOptions o;
  o.initial = std::move(x0);
  o.policy = determinization_policy_from(vm["policy"].as<std::string>());
  using Goal = Acceptance::Goal;
  const Goal goal = c.acceptance.goal;
  const bool live = goal == Goal::reach || goal == Goal::visit_each;
  if (vm.count("until-visits"))
    o.until_visits = vm["until-visits"].as<std::size_t>();
  else if (!vm.count("steps") && live)
    o.until_visits = goal == Goal::reach ? 1 : 2;
  o.max_steps = vm.count("steps") ? vm["steps"].as<std::size_t>() : !live && !o.until_visits ? 100 : 10000;
  if (goal == Goal::reach && !o.until_visits) o.until_visits = 1;
  return o;
}

// The disturbance the runs draw: --disturbance (default: uniform when the problem bounds one) within
// --disturbance-bound (default: the problem's [disturbance] w).
void set_disturbance(const po::variables_map& vm, const Problem& problem, SimulationOptions& o) {
  std::vector<double> bound = problem.sampling.disturbance;
  if (vm.count("disturbance-bound")) {
    bound = parse_numbers(vm["disturbance-bound"].as<std::string>(), "--disturbance-bound");
    if (bound.size() != problem.states.dimension())
      throw Error(fmt::format("--disturbance-bound: expected {} values (one per state axis), got {}",
                              problem.states.dimension(), bound.size()),
                  ErrorCategory::usage);
    for (double w : bound) {
      if (!std::isfinite(w) || w < 0) throw Error("--disturbance-bound: expected bounds >= 0", ErrorCategory::usage);
    }
  }
  const bool bounded = std::any_of(bound.begin(), bound.end(), [](double w) { return w > 0; });
  const std::string mode = vm.count("disturbance") ? vm["disturbance"].as<std::string>() : bounded ? "uniform" : "none";
  if (mode == "none") return;
  if (mode != "uniform" && mode != "extreme")
    throw Error(fmt::format("--disturbance {}: expected none, uniform or extreme", mode), ErrorCategory::usage);
  if (!bounded) {
    throw Error(fmt::format("--disturbance {}: the problem bounds no disturbance ([disturbance] w = [...]); give "
                            "--disturbance-bound",
                            mode),
                ErrorCategory::usage);
  }
  o.disturbance = mode == "uniform" ? DisturbanceMode::uniform : DisturbanceMode::extreme;
  o.disturbance_bound = bound;
}

// What the runs add up to.
struct Totals {
  std::size_t steps = 0, violations = 0, min_steps = SIZE_MAX, max_steps = 0, mismatches = 0, lost_sensor = 0,
              lost_actuator = 0;
  std::vector<std::size_t> min_visits, max_visits;
  std::optional<double> min_distance;
};
Totals totals_of(const std::vector<SimulationRun>& results, std::size_t targets) {
  Totals t;
  t.min_visits.assign(targets, SIZE_MAX);
  t.max_visits.assign(targets, 0);
  for (const SimulationRun& r : results) {
    t.steps += r.length;
    t.min_steps = std::min(t.min_steps, r.length);
    t.max_steps = std::max(t.max_steps, r.length);
    t.violations += r.violation ? 1 : 0;
    t.mismatches += r.mismatches;
    t.lost_sensor += r.lost_sensor;
    t.lost_actuator += r.lost_actuator;
    for (std::size_t i = 0; i < targets; ++i) {
      t.min_visits[i] = std::min(t.min_visits[i], r.visits[i]);
      t.max_visits[i] = std::max(t.max_visits[i], r.visits[i]);
    }
    if (r.min_obstacle_distance)
      t.min_distance = std::min(t.min_distance.value_or(*r.min_obstacle_distance), *r.min_obstacle_distance);
  }
  return t;
}

void print_table(const Totals& t, std::size_t runs, const std::vector<std::string>& names, double seconds) {
  std::vector<std::vector<std::string>> rows = {
      {"runs", std::to_string(runs)},
      {"steps",
       runs == 1 ? std::to_string(t.steps) : fmt::format("{} ({} to {} per run)", t.steps, t.min_steps, t.max_steps)},
      {"violations", std::to_string(t.violations)}};
  for (std::size_t i = 0; i < names.size(); ++i) {
    rows.push_back({"visits " + names[i],
                    runs == 1 ? std::to_string(t.min_visits[i])
                              : fmt::format("{} to {} per run", t.min_visits[i], t.max_visits[i])});
  }
  if (t.min_distance)
    rows.push_back({"obstacle distance", fmt::format("{:.3f} (minimum, to obstacle cells)", *t.min_distance)});
  if (t.lost_sensor + t.lost_actuator)
    rows.push_back({"lost packets", fmt::format("{} sensor, {} actuator", t.lost_sensor, t.lost_actuator)});
  if (t.mismatches) {
    rows.push_back(
        {"mismatches", fmt::format("{} steps where what the controller received contradicts the model", t.mismatches)});
  }
  rows.push_back({"seconds", fmt::format("{:.3f}", seconds)});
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
    const auto start = std::chrono::steady_clock::now();
    const std::string cfile = vm["controller"].as<std::string>();
    const ControllerFile cf = read_controller(cfile);
    const NcsFile nf = model_for(vm, cf, cfile);
    const Controller c = rebase(cf.controller, nf.model.layout);
    const std::string problem_file = problem_file_for(vm, c, cfile);
    const Problem problem = checked_problem(problem_file, c, nf);
    const Grid& xgrid = c.layout->slot(c.ncs.plant_state).grid;
    const Grid& ugrid = c.layout->slot(c.input).grid;

    // The simulated plant: the problem's ODE (--substeps: its own RK4 steps).
    const PluginRegistry registry(globals.plugin_search);
    Problem truth_problem = problem;
    // The disturbance is drawn by the runs and passed to the plant; its bound is the abstraction's business.
    truth_problem.sampling.disturbance.clear();
    if (vm.count("substeps")) {
      truth_problem.sampling.nint = vm["substeps"].as<int>();
      if (truth_problem.sampling.nint < 1) throw Error("--substeps must be at least 1", ErrorCategory::usage);
    }
    const auto truth_plant = make_plant(truth_problem, registry);
    auto truth = truth_plant->evaluator();

    const std::vector<double> x0 = initial_state_of(vm, c, problem);
    ClosedLoop loop(c, nf.model, *truth, initial_input_of(c, problem));
    const Element init = loop.initial_state(x0);
    const NcsStateCodec codec(c.layout, c.ncs);
    if (!loop.in_domain(init)) {
      if (!vm["force"].as<bool>()) {
        throw Error(
            fmt::format("the initial state {} is outside the controller's domain (its NCS state {}); --force "
                        "simulates anyway until the first violation",
                        values_text(x0), state_text(codec, init)));
      }
      log::warning(
          fmt::format("the initial state {} is outside the controller's domain: simulating until the first violation",
                      values_text(x0)));
    }

    const NetworkBounds bounds = bounds_for(vm, c, loop);
    const DelayChoice delays = delays_for(vm, bounds);
    const std::string dropouts_text = vm["dropouts"].as<std::string>();
    const std::vector<double> dropouts = parse_numbers(dropouts_text, "--dropouts");
    if (dropouts.empty() || dropouts.size() > 2)
      throw Error(fmt::format("--dropouts '{}': one probability, or two (sensor,actuator)", dropouts_text),
                  ErrorCategory::usage);
    for (const double p : dropouts)
      if (!(p >= 0 && p <= 1))
        throw Error(fmt::format("--dropouts {}: expected a probability in [0, 1]", format_value(p)),
                    ErrorCategory::usage);
    const double sensor_dropout = dropouts.front(), actuator_dropout = dropouts.back();
    if ((sensor_dropout > 0 || actuator_dropout > 0) && bounds.sensor_losses == 0 && bounds.actuator_losses == 0) {
      log::warning(fmt::format(
          "rule '{}' covers no lost packets: --dropouts loses none unless --loss-bound allows it (beyond the model)",
          c.ncs.rule));
    }
    const auto axes = picture_axes(vm, xgrid);
    const std::size_t ax = axes.first, ay = axes.second;  // not a structured binding: lambdas capture them (clang 14)
    SimulationOptions o = run_options(vm, c, x0);
    set_disturbance(vm, problem, o);
    const std::size_t runs = vm["runs"].as<std::size_t>();
    if (runs == 0) throw Error("--runs must be at least 1", ErrorCategory::usage);
    const std::uint64_t seed = vm["seed"].as<std::uint64_t>();
    const fs::path dir = vm["output"].as<std::string>();
    make_output_folder(dir);

    // The runs. Only the first ones keep their steps (the picture draws up to 20); the first
    // violating run keeps its trace too.
    std::vector<SimulationRun> results;
    std::optional<std::size_t> first_violation;
    const bool progress = globals.progress && runs > 1 && ::isatty(2);  // a counter on a terminal only
    for (std::size_t r = 0; r < runs; ++r) {
      Network net(bounds, delays.profile, delays.trace, sensor_dropout, actuator_dropout, seed + r);
      o.keep_steps = true;
      SimulationRun one = loop.run(o, net, (seed + r) * 0x9E3779B97F4A7C15ull + 1);
      if (one.violation && !first_violation) first_violation = r;
      if (r >= 20 && !(first_violation && *first_violation == r)) {
        one.steps.clear();  // the summary needs the counts only
        one.steps.shrink_to_fit();
      }
      results.push_back(std::move(one));
      if (progress && (r + 1) % 50 == 0) std::cerr << fmt::format("\r  run {}/{}", r + 1, runs) << std::flush;
    }
    if (progress) std::cerr << "\r" << std::string(30, ' ') << "\r";

    // Summary.
    const auto names = loop.target_names();
    const Totals t = totals_of(results, names.size());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    json visits = json::object(), visits_max = json::object();
    for (std::size_t i = 0; i < names.size(); ++i) {
      visits[names[i]] = t.min_visits[i];
      visits_max[names[i]] = t.max_visits[i];
    }
    json summary = {{"controller", cfile},
                    {"runs", runs},
                    {"steps", t.steps},
                    {"steps_per_run", {{"min", t.min_steps}, {"max", t.max_steps}}},
                    {"violations", t.violations},
                    {"visits", visits},
                    {"visits_max", visits_max},
                    {"min_obstacle_distance", t.min_distance ? json(*t.min_distance) : json()},
                    {"reconstruction_mismatches", t.mismatches},
                    {"lost_packets", {{"sensor", t.lost_sensor}, {"actuator", t.lost_actuator}}},
                    {"initial", x0},
                    {"delays", delays.kind},
                    {"dropouts", {{"sensor", sensor_dropout}, {"actuator", actuator_dropout}}},
                    {"disturbance",
                     {{"mode",
                       o.disturbance == DisturbanceMode::none          ? "none"
                           : o.disturbance == DisturbanceMode::uniform ? "uniform"
                                                                       : "extreme"},
                      {"bound", o.disturbance_bound}}},
                    {"loss_bound", {{"sensor", bounds.sensor_losses}, {"actuator", bounds.actuator_losses}}},
                    {"policy", vm["policy"].as<std::string>()},
                    {"seed", seed},
                    {"trace", (dir / "trace.csv").string()},
                    {"picture", (dir / "run.svg").string()},
                    {"seconds", seconds}};
    std::string violation_line;
    if (first_violation) {
      const SimulationRun& v = results[*first_violation];
      summary["first_violation"] = {
          {"run", *first_violation}, {"step", v.violation->step}, {"what", v.violation->what}};
      violation_line =
          fmt::format("VIOLATION in run {} at step {}: {}\n", *first_violation, v.violation->step, v.violation->what);
    } else {
      summary["first_violation"] = nullptr;
    }

    write_trace(dir / "trace.csv", results[0], codec, ugrid, xgrid.dimension());
    if (first_violation && *first_violation != 0) {
      write_trace(dir / fmt::format("violation-run-{}.csv", *first_violation), results[*first_violation], codec, ugrid,
                  xgrid.dimension());
      summary["violation_trace"] = (dir / fmt::format("violation-run-{}.csv", *first_violation)).string();
    }
    const std::string title = fmt::format("{}: {} run{} from {}", fs::path(cfile).filename().string(), runs,
                                          runs == 1 ? "" : "s", values_text(x0));
    write_file_atomically(dir / "run.svg", [&](std::ostream& out) { out << run_svg(c, ax, ay, results, title); });
    write_file_atomically(dir / "summary.json", [&](std::ostream& out) { out << summary.dump(2) << '\n'; });

    if (globals.json) {
      std::cout << summary.dump(2) << '\n';
    } else if (globals.quiet) {
      std::cout << violation_line;
    } else {
      print_table(t, runs, names, seconds);
      if (o.disturbance != DisturbanceMode::none) {
        std::cout << fmt::format("disturbance: {} within ±{} per period\n",
                                 o.disturbance == DisturbanceMode::uniform ? "uniform" : "extreme (corners)",
                                 values_text(o.disturbance_bound));
      }
      std::cout << violation_line;
      std::cout << fmt::format("trace: {}\npicture: {}\n", (dir / "trace.csv").string(), (dir / "run.svg").string());
    }
    return first_violation ? exit_bad_input : exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_simulate_command() { return std::make_unique<SimulateCommand>(); }

}  // namespace sense::cli
