// Plants written as expressions in the problem file, evaluated with muparser
// (bytecode, one parser set per thread: muparser objects are not thread-safe).
#include <sense/error.hpp>
#include <sense/problem.hpp>

#include <fmt/format.h>
#include <muParser.h>

#include "detail/parser_errors.hpp"

#include <cmath>

namespace sense {
namespace {

class ExpressionEvaluator;

class ExpressionPlant final : public Plant {
 public:
  ExpressionPlant(ExpressionPlantSpec spec, std::size_t d, std::size_t m, PlantSettings sampling, std::string where)
      : spec_(std::move(spec)), d_(d), m_(m), sampling_(sampling), where_(std::move(where)) {}
  std::size_t state_dimension() const override { return d_; }
  std::size_t input_dimension() const override { return m_; }
  bool deterministic() const override { return spec_.growth == "none"; }
  std::string describe() const override {
    std::string out = spec_.one_step_map ? "x' = (" : "dx = (";
    for (std::size_t i = 0; i < spec_.dynamics.size(); ++i) out += (i ? ", " : "") + spec_.dynamics[i];
    return out + "), growth bound: " + spec_.growth;
  }
  void configure(const PlantSettings& settings, const Options&) override {
    // A disturbance enters the growth bound through the comparison system dr = L r + w̄.
    if (settings.disturbed() && spec_.growth != "matrix") {
      throw Error(fmt::format("{}: [disturbance] needs plant.growth = \"matrix\" (dr = L r + w), not \"{}\"", where_,
                              spec_.growth));
    }
    sampling_ = settings;
  }
  std::unique_ptr<PlantEvaluator> make_evaluator() const override;

  const ExpressionPlantSpec& spec() const { return spec_; }
  std::size_t d() const { return d_; }
  std::size_t m() const { return m_; }
  const PlantSettings& sampling() const { return sampling_; }
  const std::string& where() const { return where_; }

 private:
  ExpressionPlantSpec spec_;
  std::size_t d_, m_;
  PlantSettings sampling_;
  std::string where_;
};

class ExpressionEvaluator final : public PlantEvaluator {
 public:
  explicit ExpressionEvaluator(const ExpressionPlant& p) : p_(p), x_(p.d(), 0.0), u_(p.m(), 0.0), r_(p.d(), 0.0) {
    const auto& s = p.spec();
    setup(dynamics_, join(s.dynamics), "dynamics", true);
    if (s.growth == "radius") setup(growth_, join(s.radius), "radius", false);
    if (s.growth == "matrix") {
      std::vector<std::string> flat;
      for (const auto& row : s.matrix) flat.insert(flat.end(), row.begin(), row.end());
      setup(growth_, join(flat), "matrix", false);
    }
  }

  void post(const double* x, const double* u, double* x_next) override { step(x, u, nullptr, x_next); }
  void post_disturbed(const double* x, const double* u, const double* w, double* x_next) override {
    step(x, u, w, x_next);
  }

  void radius_post(const double* r, const double* u, double* r_next) override {
    for (std::size_t j = 0; j < p_.m(); ++j) u_[j] = u[j];
    const std::size_t d = p_.d();
    const std::string& g = p_.spec().growth;
    if (g == "none") {
      for (std::size_t i = 0; i < d; ++i) r_next[i] = 0;
    } else if (g == "radius") {
      for (std::size_t i = 0; i < d; ++i) r_[i] = r[i];
      const double* v = eval(growth_, d);
      for (std::size_t i = 0; i < d; ++i) r_next[i] = v[i];
    } else {
      const double* l = eval(growth_, d * d);
      const std::vector<double> matrix(l, l + d * d);
      std::vector<double> radius(r, r + d);
      const std::vector<double>& w = p_.sampling().disturbance;
      integrate(radius, [&](const std::vector<double>& at, std::vector<double>& out) {
        for (std::size_t i = 0; i < d; ++i) {
          out[i] = matrix[i * d] * at[0];
          for (std::size_t k = 1; k < d; ++k) out[i] += matrix[i * d + k] * at[k];
          if (!w.empty()) out[i] += w[i];
        }
      });
      for (std::size_t i = 0; i < d; ++i) r_next[i] = radius[i];
    }
  }

 private:
  // One period from x (w: an additive disturbance held over it, or none).
  void step(const double* x, const double* u, const double* w, double* x_next) {
    for (std::size_t j = 0; j < p_.m(); ++j) u_[j] = u[j];
    const std::size_t d = p_.d();
    if (p_.spec().one_step_map) {
      for (std::size_t i = 0; i < d; ++i) x_[i] = x[i];
      const double* v = eval(dynamics_, d);
      for (std::size_t i = 0; i < d; ++i) x_next[i] = w ? v[i] + w[i] : v[i];
      return;
    }
    std::vector<double> state(x, x + d);
    integrate(state, [&](const std::vector<double>& at, std::vector<double>& out) {
      for (std::size_t i = 0; i < d; ++i) x_[i] = at[i];
      const double* v = eval(dynamics_, d);
      for (std::size_t i = 0; i < d; ++i) out[i] = w ? v[i] + w[i] : v[i];
    });
    for (std::size_t i = 0; i < d; ++i) x_next[i] = state[i];
  }

  static std::string join(const std::vector<std::string>& parts) {
    std::string out;
    for (const std::string& p : parts) out += (out.empty() ? "" : ",") + p;
    return out;
  }

  void setup(mu::Parser& parser, const std::string& expr, const char*, bool with_state) {
    for (std::size_t i = 0; i < p_.d(); ++i) {
      if (with_state) parser.DefineVar("x" + std::to_string(i), &x_[i]);
      parser.DefineVar("r" + std::to_string(i), &r_[i]);
    }
    for (std::size_t j = 0; j < p_.m(); ++j) parser.DefineVar("u" + std::to_string(j), &u_[j]);
    for (const auto& [name, value] : p_.spec().constants) parser.DefineConst(name, value);
    parser.DefineConst("tau", p_.sampling().tau);
    parser.SetExpr(expr);
  }

  const double* eval(const mu::Parser& parser, std::size_t expected) {
    int n = 0;
    const double* v = parser.Eval(n);
    if (static_cast<std::size_t>(n) != expected) {
      throw Error(fmt::format("{}: expected {} values from the expressions, got {}", p_.where(), expected, n));
    }
    return v;
  }

  // SCOTS v0.2's RK4, operation for operation.
  template <class Rhs>
  void integrate(std::vector<double>& x, const Rhs& rhs) const {
    const std::size_t d = x.size();
    const double h = p_.sampling().tau / static_cast<double>(p_.sampling().nint);
    std::vector<double> k0(d), k1(d), k2(d), k3(d), tmp(d);
    for (int t = 0; t < p_.sampling().nint; ++t) {
      rhs(x, k0);
      for (std::size_t i = 0; i < d; ++i) tmp[i] = x[i] + h / 2 * k0[i];
      rhs(tmp, k1);
      for (std::size_t i = 0; i < d; ++i) tmp[i] = x[i] + h / 2 * k1[i];
      rhs(tmp, k2);
      for (std::size_t i = 0; i < d; ++i) tmp[i] = x[i] + h * k2[i];
      rhs(tmp, k3);
      for (std::size_t i = 0; i < d; ++i) x[i] = x[i] + (h / 6) * (k0[i] + 2 * k1[i] + 2 * k2[i] + k3[i]);
    }
  }

  const ExpressionPlant& p_;
  std::vector<double> x_, u_, r_;
  mu::Parser dynamics_, growth_;
};

std::unique_ptr<PlantEvaluator> ExpressionPlant::make_evaluator() const {
  return std::make_unique<ExpressionEvaluator>(*this);
}

// Parses one expression alone, to name the key and position of an error.
void check_expression(const std::string& expr, const std::string& key, std::size_t d, std::size_t m,
                      const ExpressionPlantSpec& spec, bool state_vars, bool radius_vars) {
  mu::Parser p;
  std::vector<double> dummy(d + m + d + 1, 0.5);
  for (std::size_t i = 0; i < d; ++i) {
    if (state_vars) p.DefineVar("x" + std::to_string(i), &dummy[i]);
    if (radius_vars) p.DefineVar("r" + std::to_string(i), &dummy[d + m + i]);
  }
  for (std::size_t j = 0; j < m; ++j) p.DefineVar("u" + std::to_string(j), &dummy[d + j]);
  // muparser refuses some names with its own exception type, which is no std::exception: a
  // constant `0 = 0.1` aborted the CLI (found by fuzz_problem).
  for (const auto& [name, value] : spec.constants) {
    try {
      p.DefineConst(name, value);
    } catch (const mu::Parser::exception_type& e) {
      throw Error(fmt::format("{}: constant '{}': {}", key, name, e.GetMsg()));
    }
  }
  p.DefineConst("tau", 1.0);
  try {
    p.SetExpr(expr);
    int n = 0;
    p.Eval(n);
    if (n != 1) throw Error(fmt::format("{}: '{}' is {} expressions, expected one", key, expr, n));
  } catch (const mu::Parser::exception_type& e) {
    throw Error(fmt::format("{}: {}", key, detail::parser_error_text(e, expr)));
  }
}

}  // namespace

std::shared_ptr<Plant> make_expression_plant(const ExpressionPlantSpec& spec, std::size_t d, std::size_t m,
                                             const PlantSettings& sampling, const std::string& where) {
  if (spec.dynamics.size() != d) {
    throw Error(fmt::format("{}: plant.dynamics has {} expressions, the state grid {} dimensions", where,
                            spec.dynamics.size(), d));
  }
  for (std::size_t i = 0; i < d; ++i) {
    check_expression(spec.dynamics[i], fmt::format("{}: plant.dynamics[{}]", where, i), d, m, spec, true, false);
  }
  if (spec.growth == "radius") {
    if (spec.radius.size() != d) {
      throw Error(fmt::format("{}: plant.radius has {} expressions, the state grid {} dimensions", where,
                              spec.radius.size(), d));
    }
    for (std::size_t i = 0; i < d; ++i) {
      check_expression(spec.radius[i], fmt::format("{}: plant.radius[{}]", where, i), d, m, spec, false, true);
    }
  } else if (spec.growth == "matrix") {
    if (spec.matrix.size() != d) {
      throw Error(
          fmt::format("{}: plant.matrix has {} rows, the state grid {} dimensions", where, spec.matrix.size(), d));
    }
    for (std::size_t i = 0; i < d; ++i) {
      if (spec.matrix[i].size() != d) {
        throw Error(
            fmt::format("{}: plant.matrix row {} has {} entries, expected {}", where, i, spec.matrix[i].size(), d));
      }
      for (std::size_t k = 0; k < d; ++k) {
        check_expression(spec.matrix[i][k], fmt::format("{}: plant.matrix[{}][{}]", where, i, k), d, m, spec, false,
                         false);
      }
    }
  } else if (spec.growth != "none") {
    throw Error(
        fmt::format("{}: plant.growth must be \"none\", \"radius\" or \"matrix\" (got \"{}\")", where, spec.growth));
  }
  return std::make_shared<ExpressionPlant>(spec, d, m, sampling, where);
}

}  // namespace sense
