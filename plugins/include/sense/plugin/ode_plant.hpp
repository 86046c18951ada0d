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
// Optional: void set_options(const Options&) and std::vector<OptionSpec> parameters();
// bool growth_free() const, for a plant whose options switch its growth bound off
// (then deterministic() asks it).
//
// Disturbances (PlantSettings::disturbance, dx = f(x, u) + w, |w| <= w̄): Growth::matrix
// integrates dr/dt = L(u) r + w̄; a Growth::closed plant that folds w̄ into radius()
// (disturbance_bound(), linear_radius()) says so with `static constexpr bool
// bounds_disturbance = true`; any other plant refuses a disturbance in configure().
//
// Integration is SCOTS v0.2's RK4, operation for operation (nint steps of
// h = tau/nint, input held), so that abstractions agree with SCOTS bit for bit.
#include <sense/plugin/plant.hpp>

#include <sense/error.hpp>

#include <Eigen/Core>
#include <fmt/format.h>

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
  bool deterministic() const final {
    if constexpr (requires(const Derived& d) { d.growth_free(); }) {
      return static_cast<const Derived&>(*this).growth_free();
    } else {
      return Derived::growth == Growth::none;
    }
  }
  void configure(const PlantSettings& settings, const Options& options) override {
    settings_ = settings;
    w_ = State::Zero();
    if (settings.disturbed()) {
      if (settings.disturbance.size() != N) {
        throw Error(fmt::format("the disturbance bound has {} values, the plant {} state dimensions",
                                settings.disturbance.size(), N));
      }
      constexpr bool folds = Derived::growth == Growth::matrix || requires { Derived::bounds_disturbance; };
      if (!folds) {
        throw Error("this plant cannot take a disturbance: its growth bound does not account for one");
      }
      for (int i = 0; i < N; ++i) w_[i] = settings.disturbance[static_cast<std::size_t>(i)];
    }
    if constexpr (requires(Derived & d, const Options& o) { d.set_options(o); }) {
      static_cast<Derived&>(*this).set_options(options);
    }
  }
  std::unique_ptr<PlantEvaluator> make_evaluator() const final {
    return std::make_unique<Evaluator>(static_cast<const Derived&>(*this), settings_);
  }
  const PlantSettings& settings() const noexcept { return settings_; }
  // The disturbance bound w̄ (zero without one).
  const State& disturbance_bound() const noexcept { return w_; }
  // The growth bound of the comparison system dr/dt = L r + w̄ over one period from r.
  State linear_radius(const Matrix& l, const State& r) const {
    // Sums in index order, as the undisturbed closed forms do (the same doubles without w̄).
    return integrate(
        [&](const State& s) {
          State d;
          for (int i = 0; i < N; ++i) {
            d[i] = l(i, 0) * s[0];
            for (int k = 1; k < N; ++k) d[i] += l(i, k) * s[k];
            d[i] += w_[i];
          }
          return d;
        },
        r, settings_.tau, settings_.nint);
  }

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
    void post_disturbed(const double* x, const double* u, const double* w, double* x_next) override {
      const State x0 = Eigen::Map<const State>(x);
      const Input in = Eigen::Map<const Input>(u);
      const State d = Eigen::Map<const State>(w);
      State out;
      if constexpr (requires { Derived::one_step_map; }) {
        out = plant_.step(x0, in) + d;
      } else {
        out = integrate([&](const State& s) { return State(plant_.f(s, in) + d); }, x0, s_.tau, s_.nint);
      }
      for (int i = 0; i < N; ++i) x_next[i] = out[i];
    }
    void radius_post(const double* r, const double* u, double* r_next) override {
      const State r0 = Eigen::Map<const State>(r);
      const Input in = Eigen::Map<const Input>(u);
      State out = State::Zero();
      if constexpr (Derived::growth == Growth::matrix) {
        out = plant_.linear_radius(plant_.L(in), r0);  // dr/dt = L(u) r + w̄
      } else if constexpr (Derived::growth == Growth::closed) {
        out = plant_.radius(r0, in);
      }
      for (int i = 0; i < N; ++i) r_next[i] = out[i];
    }

   private:
    // A copy, not a reference: an evaluator outlives the plant object it came from (it keeps
    // the plugin's library, not the plant; clang's UBSan saw the dangling reference).
    const Derived plant_;
    PlantSettings s_;
  };

  PlantSettings settings_;
  State w_ = State::Zero();
};

}  // namespace sense
