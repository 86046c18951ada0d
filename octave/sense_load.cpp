// c = sense_load(file): a controller file as a struct (docs/octave.md).
#include "mex_support.hpp"

void mexFunction(int nlhs, mxArray* plhs[], int nrhs, const mxArray* prhs[]) {
  (void)nlhs;
  sense::mex::guarded([&] {
    if (nrhs != 1) throw sense::Error("usage: c = sense_load(file)", sense::ErrorCategory::usage);
    const std::string file = sense::mex::text_of(prhs[0], "file");
    const sense::ControllerQueries& q = sense::mex::controller(file);
    const sense::Controller& c = q.controller();
    const char* fields[] = {"file",    "spec",   "rule",    "modes",  "slots",
                            "columns", "inputs", "targets", "delays", "domain_size"};
    mxArray* s = mxCreateStructMatrix(1, 1, 10, fields);
    mxSetField(s, 0, "file", mxCreateString(file.c_str()));
    mxSetField(s, 0, "spec", mxCreateString(c.spec.c_str()));
    mxSetField(s, 0, "rule", mxCreateString(c.ncs.rule.c_str()));
    mxSetField(s, 0, "modes", mxCreateDoubleScalar(static_cast<double>(c.modes.size())));
    std::vector<std::string> slots, targets;
    for (const sense::WrittenSlot& w : q.written()) slots.push_back(w.name);
    for (const auto& t : c.acceptance.targets) targets.push_back(t.first);
    mxSetField(s, 0, "slots", sense::mex::strings(slots));
    mxSetField(s, 0, "columns", sense::mex::strings(q.column_names()));
    const std::size_t n = q.action_count(), m = q.action_values(0).size();
    mxArray* inputs = mxCreateDoubleMatrix(n, m, mxREAL);
    double* p = mxGetPr(inputs);
    for (std::size_t i = 0; i < n; ++i) {
      const std::vector<double> v = q.action_values(i);
      for (std::size_t k = 0; k < m; ++k) p[i + k * n] = v[k];  // column-major
    }
    mxSetField(s, 0, "inputs", inputs);
    mxSetField(s, 0, "targets", sense::mex::strings(targets));
    mxArray* delays = mxCreateDoubleMatrix(2, 2, mxREAL);
    double* d = mxGetPr(delays);
    d[0] = c.ncs.delays.sc_min;
    d[1] = c.ncs.delays.ca_min;
    d[2] = c.ncs.delays.sc_max;
    d[3] = c.ncs.delays.ca_max;
    mxSetField(s, 0, "delays", delays);
    mxSetField(s, 0, "domain_size", mxCreateDoubleScalar(c.domain_size().convert_to<double>()));
    plhs[0] = s;
  });
}
