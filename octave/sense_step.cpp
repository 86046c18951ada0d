// The remote controller step by step (docs/octave.md):
//   id = sense_step(c [, x0])          a new remote controller (x0: default the controller's)
//   [u, info] = sense_step(id, P)      one sampling instant: P has one row per measurement packet
//                                      that arrived since the last step, [taken_at, state] or, with
//                                      acknowledgements, [taken_at, state, applied_before]; u is
//                                      the action to send ([] when none is admissible: info.why)
//   sense_step(id, 'close')            forget it
// info: mode, consistent_states, contradicted, why, admissible (one input per row).
#include "mex_support.hpp"

#include <sense/plugin_registry.hpp>
#include <sense/simulate_stage.hpp>

#include <map>

namespace {

struct Remote {
  std::unique_ptr<sense::PreparedLoop> prepared;
  std::unique_ptr<sense::RemoteSession> session;
};

// Never destroyed: at exit the engine's BDD package may be gone before this library's statics.
std::map<int, Remote>& sessions() {
  static auto& all = *new std::map<int, Remote>;
  return all;
}

int start(const mxArray* controller, const mxArray* x0) {
  sense::SimulateStage stage;
  stage.controller_file = sense::mex::controller_file_of(controller);
  if (x0) stage.initial = sense::mex::numbers_of(x0, "x0");
  Remote r;
  const sense::PluginRegistry registry;
  r.prepared = sense::prepare_closed_loop(stage, registry);
  r.session = std::make_unique<sense::RemoteSession>(*r.prepared->loop, r.prepared->initial);
  static int next = 1;
  sessions()[next] = std::move(r);
  return next++;
}

mxArray* values_row(const std::vector<double>& v) {
  mxArray* a = mxCreateDoubleMatrix(1, v.size(), mxREAL);
  std::copy(v.begin(), v.end(), mxGetPr(a));
  return a;
}

}  // namespace

void mexFunction(int nlhs, mxArray* plhs[], int nrhs, const mxArray* prhs[]) {
  sense::mex::guarded([&] {
    using sense::Error;
    using sense::ErrorCategory;
    if (nrhs < 1 || nrhs > 2)
      throw Error("usage: id = sense_step(c [, x0]); [u, info] = sense_step(id, P)", ErrorCategory::usage);
    if (mxIsStruct(prhs[0]) || mxIsChar(prhs[0])) {
      plhs[0] = mxCreateDoubleScalar(start(prhs[0], nrhs == 2 ? prhs[1] : nullptr));
      return;
    }
    const int id = static_cast<int>(sense::mex::number_of(prhs[0], "id"));
    const auto it = sessions().find(id);
    if (it == sessions().end())
      throw Error("no remote controller " + std::to_string(id) + " (sense_step(c) starts one)", ErrorCategory::usage);
    if (nrhs == 2 && mxIsChar(prhs[1])) {
      if (sense::mex::text_of(prhs[1], "command") != "close") throw Error("commands: 'close'", ErrorCategory::usage);
      sessions().erase(it);
      return;
    }
    Remote& r = it->second;
    const sense::Controller& c = r.prepared->controller;
    const std::size_t n = c.layout->slot(c.ncs.plant_state).grid.dimension();
    const sense::Grid& ugrid = c.layout->slot(c.input).grid;
    const std::size_t m = ugrid.dimension();
    std::vector<sense::ReceivedMeasurement> arrived;
    if (nrhs == 2 && mxGetNumberOfElements(prhs[1]) > 0) {
      if (!mxIsDouble(prhs[1])) throw Error("P: expected numbers", ErrorCategory::usage);
      const std::size_t rows = mxGetM(prhs[1]), cols = mxGetN(prhs[1]);
      if (cols != 1 + n && cols != 1 + n + m) {
        throw Error("P: rows [taken_at, state] (" + std::to_string(1 + n) +
                        " values) or [taken_at, state, "
                        "applied_before] (" +
                        std::to_string(1 + n + m) + ")",
                    ErrorCategory::usage);
      }
      const double* p = mxGetPr(prhs[1]);
      for (std::size_t i = 0; i < rows; ++i) {
        const double at = p[i];
        if (at < 0 || at != static_cast<double>(static_cast<std::size_t>(at)))
          throw Error("P: a time stamp is a step (0, 1, ...)", ErrorCategory::usage);
        sense::ReceivedMeasurement rm;
        rm.taken_at = static_cast<std::size_t>(at);
        for (std::size_t k = 0; k < n; ++k) rm.state.push_back(p[i + (1 + k) * rows]);
        if (cols == 1 + n + m) {
          std::vector<double> u;
          for (std::size_t k = 0; k < m; ++k) u.push_back(p[i + (1 + n + k) * rows]);
          rm.applied_before = u;
        }
        arrived.push_back(rm);
      }
    }
    const sense::RemoteDecision d = r.session->step(arrived);
    plhs[0] = d.action ? values_row(ugrid.values_of(*d.action)) : mxCreateDoubleMatrix(0, 0, mxREAL);
    if (nlhs > 1) {
      const char* fields[] = {"mode", "consistent_states", "contradicted", "why", "admissible"};
      mxArray* info = mxCreateStructMatrix(1, 1, 5, fields);
      mxSetField(info, 0, "mode", mxCreateDoubleScalar(static_cast<double>(d.mode)));
      mxSetField(info, 0, "consistent_states", mxCreateDoubleScalar(static_cast<double>(d.consistent_states)));
      mxSetField(info, 0, "contradicted", mxCreateLogicalScalar(d.contradicted));
      mxSetField(info, 0, "why", mxCreateString(d.why.c_str()));
      mxArray* adm = mxCreateDoubleMatrix(d.admissible.size(), m, mxREAL);
      double* q = mxGetPr(adm);
      for (std::size_t i = 0; i < d.admissible.size(); ++i) {
        const std::vector<double> v = ugrid.values_of(d.admissible[i]);
        for (std::size_t k = 0; k < m; ++k) q[i + k * d.admissible.size()] = v[k];
      }
      mxSetField(info, 0, "admissible", adm);
      plhs[1] = info;
    }
  });
}
