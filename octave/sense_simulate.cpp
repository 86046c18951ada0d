// r = sense_simulate(c, name, value, ...): the closed loop as `sense-engine simulate` runs it
// (docs/octave.md, docs/simulation.md). Names: runs, seed, initial, steps, until_visits, delays,
// trace, dropouts ([P] or [S A]), loss_bound ([S A] or 'none'), policy, substeps, disturbance,
// disturbance_bound, model, problem, plant, force, keep. r holds the summary of `simulate --json`
// with r.runs, one struct per run (time, state, measurement, action, applied, mode, sensor_delay,
// actuator_delay: a row per step, NaN where a step has none; violation: '' or what happened).
#include "mex_support.hpp"

#include <sense/plugin_registry.hpp>
#include <sense/simulate_stage.hpp>

#include <limits>

namespace {

mxArray* column(const std::vector<double>& v) {
  mxArray* a = mxCreateDoubleMatrix(v.size(), 1, mxREAL);
  std::copy(v.begin(), v.end(), mxGetPr(a));
  return a;
}

// rows x cols, each row a step.
mxArray* matrix(std::size_t rows, std::size_t cols, const std::function<double(std::size_t, std::size_t)>& at) {
  mxArray* a = mxCreateDoubleMatrix(rows, cols, mxREAL);
  double* p = mxGetPr(a);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) p[r + c * rows] = at(r, c);
  return a;
}

void set_option(sense::SimulateStage& s, const std::string& name, const mxArray* v) {
  using sense::Error;
  using sense::ErrorCategory;
  namespace m = sense::mex;
  auto count = [&](const char* what) {
    const double d = m::number_of(v, what);
    if (d < 0 || d != static_cast<double>(static_cast<std::size_t>(d)))
      throw Error(std::string(what) + ": expected a whole number >= 0", ErrorCategory::usage);
    return static_cast<std::size_t>(d);
  };
  if (name == "runs")
    s.runs = count("runs");
  else if (name == "seed")
    s.seed = count("seed");
  else if (name == "initial")
    s.initial = m::numbers_of(v, "initial");
  else if (name == "steps")
    s.steps = count("steps");
  else if (name == "until_visits")
    s.until_visits = count("until_visits");
  else if (name == "delays")
    s.delays = m::text_of(v, "delays");
  else if (name == "trace")
    s.trace_file = m::text_of(v, "trace");
  else if (name == "dropouts") {
    const std::vector<double> d = m::numbers_of(v, "dropouts");
    if (d.empty() || d.size() > 2) throw Error("dropouts: [P] or [S A]", ErrorCategory::usage);
    s.sensor_dropout = d.front();
    s.actuator_dropout = d.back();
  } else if (name == "loss_bound") {
    if (mxIsChar(v)) {
      if (m::text_of(v, "loss_bound") != "none") throw Error("loss_bound: [S A] or 'none'", ErrorCategory::usage);
      s.loss_bound = std::make_pair(-1, -1);
    } else {
      const std::vector<double> d = m::numbers_of(v, "loss_bound");
      if (d.size() != 2 || d[0] < 0 || d[1] < 0) throw Error("loss_bound: [S A] or 'none'", ErrorCategory::usage);
      s.loss_bound = std::make_pair(static_cast<int>(d[0]), static_cast<int>(d[1]));
    }
  } else if (name == "policy")
    s.policy = m::text_of(v, "policy");
  else if (name == "substeps")
    s.substeps = static_cast<int>(count("substeps"));
  else if (name == "disturbance")
    s.disturbance = m::text_of(v, "disturbance");
  else if (name == "disturbance_bound")
    s.disturbance_bound = m::numbers_of(v, "disturbance_bound");
  else if (name == "model")
    s.model_file = m::text_of(v, "model");
  else if (name == "problem")
    s.problem_file = m::text_of(v, "problem");
  else if (name == "plant")
    s.plant_file = m::text_of(v, "plant");
  else if (name == "force")
    s.force = m::number_of(v, "force") != 0;
  else if (name == "keep")
    s.kept_runs = count("keep");
  else
    throw Error("unknown option '" + name + "'", ErrorCategory::usage);
}

}  // namespace

void mexFunction(int nlhs, mxArray* plhs[], int nrhs, const mxArray* prhs[]) {
  (void)nlhs;
  sense::mex::guarded([&] {
    if (nrhs < 1 || nrhs % 2 != 1)
      throw sense::Error("usage: r = sense_simulate(c, name, value, ...)", sense::ErrorCategory::usage);
    sense::SimulateStage stage;
    stage.controller_file = sense::mex::controller_file_of(prhs[0]);
    for (int i = 1; i < nrhs; i += 2) set_option(stage, sense::mex::text_of(prhs[i], "option name"), prhs[i + 1]);
    const sense::PluginRegistry registry;
    const sense::SimulationBatch b = sense::run_simulate(stage, registry);
    nlohmann::json summary = b.summary;
    summary.erase("runs");  // the count: numel(r.runs)
    mxArray* out = sense::mex::from_json(summary);
    const sense::Controller& c = b.controller;
    const std::size_t dims = c.layout->slot(c.ncs.plant_state).grid.dimension();
    const sense::Grid& ugrid = c.layout->slot(c.input).grid;
    const std::size_t m = ugrid.dimension();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const char* fields[] = {"time",         "state",          "measurement", "action",    "applied", "mode",
                            "sensor_delay", "actuator_delay", "visits",      "violation", "length"};
    mxArray* runs = mxCreateStructMatrix(1, b.runs.size(), 11, fields);
    for (std::size_t r = 0; r < b.runs.size(); ++r) {
      const sense::SimulationRun& run = b.runs[r];
      const auto& st = run.steps;
      const std::size_t n = st.size();
      std::vector<double> time, mode, sd, ad;
      std::vector<std::vector<double>> actions;
      for (const sense::SimulationStep& s : st) {
        time.push_back(s.time);
        mode.push_back(static_cast<double>(s.mode));
        sd.push_back(s.sensor_delay.value_or(nan));
        ad.push_back(s.actuator_delay.value_or(nan));
        actions.push_back(s.action ? ugrid.values_of(*s.action) : std::vector<double>(m, nan));
      }
      mxSetField(runs, r, "time", column(time));
      mxSetField(runs, r, "state", matrix(n, dims, [&](std::size_t i, std::size_t k) { return st[i].state.at(k); }));
      mxSetField(runs, r, "measurement", matrix(n, dims, [&](std::size_t i, std::size_t k) {
                   return st[i].measurement.empty() ? nan : st[i].measurement[k];
                 }));
      mxSetField(runs, r, "action", matrix(n, m, [&](std::size_t i, std::size_t k) { return actions[i][k]; }));
      mxSetField(runs, r, "applied", matrix(n, m, [&](std::size_t i, std::size_t k) {
                   return st[i].applied.empty() ? nan : st[i].applied[k];
                 }));
      mxSetField(runs, r, "mode", column(mode));
      mxSetField(runs, r, "sensor_delay", column(sd));
      mxSetField(runs, r, "actuator_delay", column(ad));
      nlohmann::json visits = nlohmann::json::object();
      for (std::size_t t = 0; t < b.target_names.size() && t < run.visits.size(); ++t)
        visits[b.target_names[t]] = run.visits[t];
      mxSetField(runs, r, "visits", sense::mex::from_json(visits));
      mxSetField(runs, r, "violation", mxCreateString(run.violation ? run.violation->what.c_str() : ""));
      mxSetField(runs, r, "length", mxCreateDoubleScalar(static_cast<double>(run.length)));
    }
    mxAddField(out, "runs");
    mxSetField(out, 0, "runs", runs);
    plhs[0] = out;
  });
}
