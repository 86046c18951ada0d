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
// (then deterministic() asks it); `static constexpr unsigned passive_axes`, a bit mask of
// the state axes f never reads (positions of a vehicle, the altitude of an aircraft).
//
// Passive axes: the RK4 stages then do not depend on those coordinates, so a passive
// coordinate only accumulates the same increments from step to step. post() computes the
// stages once per value of the other coordinates and the input (remembered in the order the
// abstraction asks for them) and adds the increments to each passive coordinate in the
// same order RK4 does: the same doubles, bit for bit, at a fraction of the cost.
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

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <memory>
#include <unordered_map>
#include <vector>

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
    return integrate_steps(g, x, tau, nint, [](int, int, double& xi, double increment) { xi = xi + increment; });
  }
  // The same, with each step's increment of each coordinate given to
  // advance(step, axis, coordinate, increment) (integrate() adds it).
  template <class G, class Advance>
  static State integrate_steps(const G& g, State x, double tau, int nint, const Advance& advance) {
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
      for (int i = 0; i < N; ++i) advance(t, i, x[i], (h / 6) * (k0[i] + 2 * k1[i] + 2 * k2[i] + k3[i]));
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
      } else if constexpr (passive_mask() != 0) {
        out = passive_post(x0, in);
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
    static constexpr unsigned passive_mask() {
      if constexpr (requires { Derived::passive_axes; }) {
        return Derived::passive_axes & ((1u << N) - 1);
      } else {
        return 0;
      }
    }
    static constexpr int passive_count = std::popcount(passive_mask());
    static bool passive(int i) { return (passive_mask() >> i) & 1u; }
    // What the RK4 stages depend on: the other coordinates and the input, as bit patterns.
    using Key = std::array<std::uint64_t, N - passive_count + M>;
    struct KeyHash {
      std::size_t operator()(const Key& k) const noexcept {
        std::uint64_t h = 0x9E3779B97F4A7C15ull;
        for (std::uint64_t v : k) h = (h ^ v) * 0x100000001B3ull + (h >> 29);
        return static_cast<std::size_t>(h);
      }
    };
    struct Stages {
      Key key;
      State end;  // the other coordinates after the period
      std::vector<double> increments;  // per step, per passive axis: (h/6)(k0 + 2k1 + 2k2 + k3)
    };
    static std::uint64_t bits(double v) {
      std::uint64_t b;
      std::memcpy(&b, &v, sizeof b);
      return b;
    }

    State passive_post(const State& x0, const Input& in) {
      Key key;
      std::size_t at = 0;
      for (int i = 0; i < N; ++i) {
        if (!passive(i)) key[at++] = bits(x0[i]);
      }
      for (int j = 0; j < M; ++j) key[at++] = bits(in[j]);
      // The abstraction asks for the same keys in the same order plane after plane: the entry
      // after the last one used is the likely one; else the index finds it.
      const Stages* stages = nullptr;
      if (cursor_ < memo_.size() && memo_[cursor_].key == key) {
        stages = &memo_[cursor_++];
      } else if (const auto found = index_.find(key); found != index_.end()) {
        stages = &memo_[found->second];
        cursor_ = found->second + 1;
      } else {
        if (memo_.size() >= memo_limit) {  // a bound for long simulations over many states
          memo_.clear();
          index_.clear();
        }
        memo_.push_back(stages_of(key, x0, in));
        index_.emplace(key, memo_.size() - 1);
        cursor_ = memo_.size();
        stages = &memo_.back();
      }
      State out = stages->end;
      for (int i = 0, p = 0; i < N; ++i) {
        if (!passive(i)) continue;
        double v = x0[i];
        for (int t = 0; t < s_.nint; ++t) v = v + stages->increments[static_cast<std::size_t>(t * passive_count + p)];
        out[i] = v;
        ++p;
      }
      return out;
    }

    // integrate() with the passive coordinates at 0 (f does not read them), keeping their increments.
    Stages stages_of(const Key& key, State x, const Input& in) const {
      Stages st{key, {}, std::vector<double>(static_cast<std::size_t>(s_.nint * passive_count))};
      for (int i = 0; i < N; ++i) {
        if (passive(i)) x[i] = 0;
      }
      st.end = integrate_steps([&](const State& s) { return State(plant_.f(s, in)); }, x, s_.tau, s_.nint,
                               [&](int t, int i, double& xi, double increment) {
                                 if (!passive(i)) {
                                   xi = xi + increment;
                                   return;
                                 }
                                 int p = 0;  // the passive axes before i
                                 for (int k = 0; k < i; ++k) p += passive(k);
                                 st.increments[static_cast<std::size_t>(t * passive_count + p)] = increment;
                               });
      return st;
    }

    // A copy, not a reference: an evaluator outlives the plant object it came from (it keeps
    // the plugin's library, not the plant; clang's UBSan saw the dangling reference).
    const Derived plant_;
    PlantSettings s_;
    static constexpr std::size_t memo_limit = std::size_t{1} << 22;
    std::vector<Stages> memo_;
    std::unordered_map<Key, std::size_t, KeyHash> index_;
    std::size_t cursor_ = 0;
  };

  PlantSettings settings_;
  State w_ = State::Zero();
};

}  // namespace sense
