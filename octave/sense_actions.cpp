// A = sense_actions(c, x [, mode]): the admissible inputs at a state (docs/octave.md).
//   x one row (the slots of c.columns, NaN for a slot with no packet yet): A has one admissible
//   input per row (none outside the domain);
//   x a K-by-n matrix, K > 1: A is K-by-size(c.inputs, 1) logical, A(k, i) when input
//   c.inputs(i, :) is admissible at state k.
// [A, inside] = ...: inside(k) when state k is in the controller's domain.
#include "mex_support.hpp"

#include <vector>

void mexFunction(int nlhs, mxArray* plhs[], int nrhs, const mxArray* prhs[]) {
  sense::mex::guarded([&] {
    if (nrhs < 2 || nrhs > 3)
      throw sense::Error("usage: [A, inside] = sense_actions(c, x [, mode])", sense::ErrorCategory::usage);
    const sense::ControllerQueries& q = sense::mex::controller(sense::mex::controller_file_of(prhs[0]));
    if (!mxIsDouble(prhs[1])) throw sense::Error("x: expected numbers", sense::ErrorCategory::usage);
    const std::size_t rows = mxGetM(prhs[1]), cols = mxGetN(prhs[1]);
    if (cols != q.columns()) {
      throw sense::Error(
          "x: expected rows of " + std::to_string(q.columns()) + " values (c.columns), got " + std::to_string(cols),
          sense::ErrorCategory::usage);
    }
    double mode_value = nrhs == 3 ? sense::mex::number_of(prhs[2], "mode") : 0;
    if (mode_value < 0 || mode_value != static_cast<double>(static_cast<std::size_t>(mode_value)))
      throw sense::Error("mode: a mode number (0, 1, ...)", sense::ErrorCategory::usage);
    const double* x = mxGetPr(prhs[1]);
    std::vector<double> states(rows * cols);  // row-major for the queries
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t k = 0; k < cols; ++k) states[r * cols + k] = x[r + k * rows];
    const std::size_t n = q.action_count();
    std::vector<std::uint8_t> inside(rows), admissible(rows * n);
    q.query(states.data(), rows, static_cast<std::size_t>(mode_value), inside.data(), admissible.data());
    if (rows == 1) {
      std::vector<std::size_t> chosen;
      for (std::size_t i = 0; i < n; ++i)
        if (admissible[i]) chosen.push_back(i);
      const std::size_t m = q.action_values(0).size();
      mxArray* a = mxCreateDoubleMatrix(chosen.size(), m, mxREAL);
      double* p = mxGetPr(a);
      for (std::size_t j = 0; j < chosen.size(); ++j) {
        const std::vector<double> v = q.action_values(chosen[j]);
        for (std::size_t k = 0; k < m; ++k) p[j + k * chosen.size()] = v[k];
      }
      plhs[0] = a;
    } else {
      mxArray* a = mxCreateLogicalMatrix(rows, n);
      mxLogical* p = mxGetLogicals(a);
      for (std::size_t r = 0; r < rows; ++r)
        for (std::size_t i = 0; i < n; ++i) p[r + i * rows] = admissible[r * n + i] != 0;
      plhs[0] = a;
    }
    if (nlhs > 1) {
      mxArray* in = mxCreateLogicalMatrix(rows, 1);
      mxLogical* p = mxGetLogicals(in);
      for (std::size_t r = 0; r < rows; ++r) p[r] = inside[r] != 0;
      plhs[1] = in;
    }
  });
}
