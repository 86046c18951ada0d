#pragma once
// OdePlant<N, M, Derived>: the plant SDK for fixed-size dynamics. Derived
// supplies, as const member functions on Eigen fixed-size vectors:
//   State f(const State& x, const Input& u)            the ODE right-hand side
//     (or, with `static constexpr bool one_step_map = true`,
//      State step(const State& x, const Input& u)       the map over one period);
// and the growth bound, one of (chosen by `static constexpr Growth growth`):
//   Growth::none                                       deterministic (r' = 0)
//   Growth::matrix:  Matrix L(const Input& u)          dr/dt = L(u) r, integrated like the ODE
//   Growth::closed:  State radius(const State& r, const Input& u)   r' in closed form
// Optional: void set_options(const Options&) and std::vector<OptionSpec> parameters().
//
// Integration is SCOTS v0.2's RK4, operation for operation (nint steps of
// h = tau/nint, input held), so that abstractions agree with SCOTS bit for bit.
#include <sense/plugin/plant.hpp>

#include <Eigen/Core>

#include <memory>

namespace sense {

enum class Growth { none, matrix, closed };

template <int N, int M, class Derived>
class OdePlant : public Plant {
 public:
  using State = Eigen::Matrix<double, N, 1>;
  using Input = Eigen::Matrix<double, M, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  std::size_t state_dimension() const final { return N; }
  std::size_t input_dimension() const final { return M; }
  bool deterministic() const final { return Derived::growth == Growth::none; }
  void configure(const PlantSettings& settings, const Options& options) override {
    settings_ = settings;
    if constexpr (requires(Derived & d, const Options& o) { d.set_options(o); }) {
      static_cast<Derived&>(*this).set_options(options);
    }
  }
  std::unique_ptr<PlantEvaluator> make_evaluator() const final {
    return std::make_unique<Evaluator>(static_cast<const Derived&>(*this), settings_);
  }
  const PlantSettings& settings() const noexcept { return settings_; }

  // SCOTS's RK4 over one period for any right-hand side g(State) -> State.
  template <class G>
  static State integrate(const G& g, State x, double tau, int nint) {
    const double h = tau / static_cast<double>(nint);
    for (int t = 0; t < nint; ++t) {
      const State k0 = g(x);
      State tmp;
      for (int i = 0; i < N; ++i) tmp[i] = x[i] + h / 2 * k0[i];
      const State k1 = g(tmp);
      for (int i = 0; i < N; ++i) tmp[i] = x[i] + h / 2 * k1[i];
      const State k2 = g(tmp);
      for (int i = 0; i < N; ++i) tmp[i] = x[i] + h * k2[i];
      const State k3 = g(tmp);
      for (int i = 0; i < N; ++i) x[i] = x[i] + (h / 6) * (k0[i] + 2 * k1[i] + 2 * k2[i] + k3[i]);
    }
    return x;
  }

 private:
  class Evaluator final : public PlantEvaluator {
   public:
    Evaluator(const Derived& plant, const PlantSettings& s) : plant_(plant), s_(s) {}
    void post(const double* x, const double* u, double* x_next) override {
      const State x0 = Eigen::Map<const State>(x);
      const Input in = Eigen::Map<const Input>(u);
      State out;
      if constexpr (requires { Derived::one_step_map; }) {
        out = plant_.step(x0, in);
      } else {
        out = integrate([&](const State& s) { return State(plant_.f(s, in)); }, x0, s_.tau, s_.nint);
      }
      for (int i = 0; i < N; ++i) x_next[i] = out[i];
    }
    void radius_post(const double* r, const double* u, double* r_next) override {
      const State r0 = Eigen::Map<const State>(r);
      const Input in = Eigen::Map<const Input>(u);
      State out = State::Zero();
      if constexpr (Derived::growth == Growth::matrix) {
        const Matrix l = plant_.L(in);
        out = integrate(
            [&](const State& s) {
              State d;
              for (int i = 0; i < N; ++i) {
                d[i] = l(i, 0) * s[0];
                for (int k = 1; k < N; ++k) d[i] += l(i, k) * s[k];
              }
              return d;
            },
            r0, s_.tau, s_.nint);
      } else if constexpr (Derived::growth == Growth::closed) {
        out = plant_.radius(r0, in);
      }
      for (int i = 0; i < N; ++i) r_next[i] = out[i];
    }

   private:
    const Derived& plant_;
    PlantSettings s_;
  };

  PlantSettings settings_;
};

}  // namespace sense
