#include <sense/automaton_product.hpp>
#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/ncs_state.hpp>
#include <sense/network.hpp>
#include <sense/problem.hpp>
#include <sense/progress.hpp>
#include <sense/simulate_stage.hpp>
#include <sense/text_values.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace sense {
namespace {

using nlohmann::json;

// The NCS model the controller's belief follows: the stage's, or the one the controller names.
NcsFile model_for(const SimulateStage& stage, const ControllerFile& cf) {
  const auto named = stage.model_file ? stage.model_file
                                      : recorded_file(cf.controller.provenance, "ncs_file", stage.controller_file);
  if (!named) throw Error("give the NCS model (--model): the controller does not name the file", ErrorCategory::usage);
  NcsFile nf = read_ncs(*named);
  if (!nf.model.execution) {
    throw Error(
        fmt::format("{}: rule '{}' declares no execution semantics (what the remote controller observes and "
                    "which network its model covers), so its controllers cannot be simulated",
                    *named, nf.model.rule));
  }
  return nf;
}

// The problem file of the plant's ODE: the stage's, the one its plant file names, or the controller's.
std::string problem_file_for(const SimulateStage& stage, const Controller& c) {
  if (stage.problem_file) return *stage.problem_file;
  if (stage.plant_file) {
    const std::string& pfile = *stage.plant_file;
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
  throw Error(fmt::format("give the problem file (--problem): {} does not name it", stage.controller_file),
              ErrorCategory::usage);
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

std::vector<double> initial_state_of(const SimulateStage& stage, const Controller& c, const Problem& problem) {
  if (stage.initial) return *stage.initial;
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

// Runs long enough for the goal to show: reach once, every target twice for visit_each, else 100 steps.
SimulationOptions run_options(const SimulateStage& stage, const Controller& c, std::vector<double> x0) {
  SimulationOptions o;
  o.initial = std::move(x0);
  o.policy = determinization_policy_from(stage.policy);
  using Goal = Acceptance::Goal;
  const Goal goal = c.acceptance.goal;
  const bool live = goal == Goal::reach || goal == Goal::visit_each;
  if (stage.until_visits)
    o.until_visits = *stage.until_visits;
  else if (!stage.steps && live)
    o.until_visits = goal == Goal::reach ? 1 : 2;
  o.max_steps = stage.steps ? *stage.steps : !live && !o.until_visits ? 100 : 10000;
  if (goal == Goal::reach && !o.until_visits) o.until_visits = 1;
  return o;
}

// The disturbance the runs draw: the stage's kind (default: uniform when the problem bounds one)
// within the stage's bound (default: the problem's [disturbance] w).
void set_disturbance(const SimulateStage& stage, const Problem& problem, SimulationOptions& o) {
  std::vector<double> bound = problem.sampling.disturbance;
  if (stage.disturbance_bound) {
    bound = *stage.disturbance_bound;
    if (bound.size() != problem.states.dimension()) {
      throw Error(fmt::format("--disturbance-bound: expected {} values (one per state axis), got {}",
                              problem.states.dimension(), bound.size()),
                  ErrorCategory::usage);
    }
    for (double w : bound)
      if (!std::isfinite(w) || w < 0) throw Error("--disturbance-bound: expected bounds >= 0", ErrorCategory::usage);
  }
  const bool bounded = std::any_of(bound.begin(), bound.end(), [](double w) { return w > 0; });
  const std::string mode = stage.disturbance ? *stage.disturbance : bounded ? "uniform" : "none";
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

json summary_of(const SimulateStage& stage, const SimulationBatch& b, const NetworkBounds& bounds) {
  const SimulationOptions& o = b.options;
  json summary = runs_summary(b.runs, b.target_names, o);
  summary.update(json{{"controller", stage.controller_file},
                      {"delays", stage.delays},
                      {"dropouts", {{"sensor", stage.sensor_dropout}, {"actuator", stage.actuator_dropout}}},
                      {"loss_bound", {{"sensor", bounds.sensor_losses}, {"actuator", bounds.actuator_losses}}},
                      {"policy", stage.policy},
                      {"seed", stage.seed}});
  return summary;
}

}  // namespace

json runs_summary(const std::vector<SimulationRun>& runs, const std::vector<std::string>& target_names,
                  const SimulationOptions& o) {
  const std::size_t targets = target_names.size();
  std::size_t steps = 0, violations = 0, min_steps = SIZE_MAX, max_steps = 0, mismatches = 0, lost_sensor = 0,
              lost_actuator = 0;
  std::vector<std::size_t> min_visits(targets, SIZE_MAX), max_visits(targets, 0);
  std::optional<double> min_distance;
  std::optional<std::size_t> first_violation;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const SimulationRun& r = runs[i];
    steps += r.length;
    min_steps = std::min(min_steps, r.length);
    max_steps = std::max(max_steps, r.length);
    violations += r.violation ? 1 : 0;
    if (r.violation && !first_violation) first_violation = i;
    mismatches += r.mismatches;
    lost_sensor += r.lost_sensor;
    lost_actuator += r.lost_actuator;
    for (std::size_t t = 0; t < targets; ++t) {
      min_visits[t] = std::min(min_visits[t], r.visits[t]);
      max_visits[t] = std::max(max_visits[t], r.visits[t]);
    }
    if (r.min_obstacle_distance)
      min_distance = std::min(min_distance.value_or(*r.min_obstacle_distance), *r.min_obstacle_distance);
  }
  json visits = json::object(), visits_max = json::object();
  for (std::size_t t = 0; t < targets; ++t) {
    visits[target_names[t]] = min_visits[t];
    visits_max[target_names[t]] = max_visits[t];
  }
  json summary = {{"runs", runs.size()},
                  {"steps", steps},
                  {"steps_per_run", {{"min", min_steps}, {"max", max_steps}}},
                  {"violations", violations},
                  {"visits", visits},
                  {"visits_max", visits_max},
                  {"min_obstacle_distance", min_distance ? json(*min_distance) : json()},
                  {"reconstruction_mismatches", mismatches},
                  {"lost_packets", {{"sensor", lost_sensor}, {"actuator", lost_actuator}}},
                  {"initial", o.initial},
                  {"disturbance",
                   {{"mode",
                     o.disturbance == DisturbanceMode::none          ? "none"
                         : o.disturbance == DisturbanceMode::uniform ? "uniform"
                                                                     : "extreme"},
                    {"bound", o.disturbance_bound}}}};
  if (first_violation) {
    const SimulationRun& v = runs[*first_violation];
    summary["first_violation"] = {{"run", *first_violation}, {"step", v.violation->step}, {"what", v.violation->what}};
  } else {
    summary["first_violation"] = nullptr;
  }
  return summary;
}

PreparedLoop::PreparedLoop() = default;
PreparedLoop::~PreparedLoop() = default;

std::unique_ptr<PreparedLoop> prepare_closed_loop(const SimulateStage& stage, const PluginRegistry& registry) {
  auto p = std::make_unique<PreparedLoop>();
  const ControllerFile cf = read_controller(stage.controller_file);
  p->model = model_for(stage, cf);
  // With an automaton specification the loop runs on the product of the model with it.
  ControlledModel cm = controlled_model(cf.controller, p->model.model, Context::get());
  p->model.model = std::move(cm.model);
  p->controller = std::move(cm.controller);
  const Controller& c = p->controller;
  p->problem = checked_problem(problem_file_for(stage, c), c, p->model);

  // The simulated plant: the problem's ODE (substeps: its own RK4 steps). The disturbance is
  // drawn by the runs and passed to the plant; its bound is the abstraction's business.
  Problem truth_problem = p->problem;
  truth_problem.sampling.disturbance.clear();
  if (stage.substeps) {
    truth_problem.sampling.nint = *stage.substeps;
    if (truth_problem.sampling.nint < 1) throw Error("--substeps must be at least 1", ErrorCategory::usage);
  }
  p->plant = make_plant(truth_problem, registry);
  p->evaluator = p->plant->evaluator();
  p->initial = initial_state_of(stage, c, p->problem);
  p->initial_input = initial_input_of(c, p->problem);
  p->loop = std::make_unique<ClosedLoop>(c, p->model.model, *p->evaluator, p->initial_input);
  const Element init = p->loop->initial_state(p->initial);
  if (!p->loop->in_domain(init)) {
    const NcsStateCodec codec(c.layout, c.ncs);
    if (!stage.force) {
      throw Error(
          fmt::format("the initial state {} is outside the controller's domain (its NCS state {}); --force "
                      "simulates anyway until the first violation",
                      values_text(p->initial), codec.text(init)));
    }
    log::warning(
        fmt::format("the initial state {} is outside the controller's domain: simulating until the first "
                    "violation",
                    values_text(p->initial)));
  }
  return p;
}

SimulationOptions simulation_options(const SimulateStage& stage, const PreparedLoop& loop) {
  SimulationOptions o = run_options(stage, loop.controller, loop.initial);
  set_disturbance(stage, loop.problem, o);
  return o;
}

SimulationBatch run_simulate(const SimulateStage& stage, const PluginRegistry& registry) {
  const auto start = std::chrono::steady_clock::now();
  const std::unique_ptr<PreparedLoop> prepared = prepare_closed_loop(stage, registry);
  SimulationBatch b{prepared->controller, prepared->initial, {}, {}, {}, {}, {}};
  const Controller& c = prepared->controller;
  ClosedLoop& loop = *prepared->loop;

  NetworkBounds bounds = network_bounds(c.ncs.delays, loop.semantics());
  if (stage.loss_bound) {
    bounds.sensor_losses = stage.loss_bound->first;
    bounds.actuator_losses = stage.loss_bound->second;
  }
  DelayProfile profile = DelayProfile::uniform;
  std::vector<PacketDelays> trace;
  if (stage.delays == "max") {
    profile = DelayProfile::max;
  } else if (stage.delays == "trace") {
    profile = DelayProfile::trace;
    if (!stage.trace_file) throw Error("--delays trace needs --trace FILE", ErrorCategory::usage);
    trace = read_delay_trace(*stage.trace_file, bounds);
  } else if (stage.delays != "uniform") {
    throw Error(fmt::format("--delays '{}': expected max, uniform or trace", stage.delays), ErrorCategory::usage);
  }
  for (const double p : {stage.sensor_dropout, stage.actuator_dropout})
    if (!(p >= 0 && p <= 1))
      throw Error(fmt::format("--dropouts {}: expected a probability in [0, 1]", format_value(p)),
                  ErrorCategory::usage);
  if ((stage.sensor_dropout > 0 || stage.actuator_dropout > 0) && bounds.sensor_losses == 0 &&
      bounds.actuator_losses == 0) {
    log::warning(fmt::format(
        "rule '{}' covers no lost packets: --dropouts loses none unless --loss-bound allows it (beyond the model)",
        c.ncs.rule));
  }
  b.options = simulation_options(stage, *prepared);
  if (stage.runs == 0) throw Error("--runs must be at least 1", ErrorCategory::usage);
  if (stage.before_runs) stage.before_runs(c);

  // Only the first runs keep their steps; the first violating run keeps them too.
  ProgressStage progress("simulate", stage.runs);
  for (std::size_t r = 0; r < stage.runs; ++r) {
    Network net(bounds, profile, trace, stage.sensor_dropout, stage.actuator_dropout, stage.seed + r);
    b.options.keep_steps = true;
    SimulationRun one = loop.run(b.options, net, (stage.seed + r) * 0x9E3779B97F4A7C15ull + 1);
    if (one.violation && !b.first_violation) b.first_violation = r;
    if (r >= stage.kept_runs && !(b.first_violation && *b.first_violation == r)) {
      one.steps.clear();  // the summary needs the counts only
      one.steps.shrink_to_fit();
    }
    b.runs.push_back(std::move(one));
    progress.update(r + 1, fmt::format("run {} of {}", r + 1, stage.runs));
    if (stage.after_run) stage.after_run(r + 1);
  }
  b.target_names = loop.target_names();
  b.summary = summary_of(stage, b, bounds);
  b.summary["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return b;
}

}  // namespace sense
