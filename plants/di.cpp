// Double integrator (CASES.md 1): x0' = x1, x1' = u. Its growth bound is sound by
// default: the comparison system dr = L r + w̄ with L = [[0, 1], [0, 0]], the
// Jacobian's absolute values, so r0' = r0 + tau r1 (+ the disturbance's share).
// Option growth = "none" is SENSE's deterministic abstraction (r' = 0), which is
// not an over-approximation of the ODE (a cell's states spread over more than one
// cell), kept for Table 1 (examples/di.toml).
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

namespace {

class DoubleIntegrator final : public sense::OdePlant<2, 1, DoubleIntegrator> {
 public:
  static constexpr sense::Growth growth = sense::Growth::closed;
  static constexpr bool bounds_disturbance = true;

  std::vector<sense::OptionSpec> options() const override {
    return {{"growth",
             sense::OptionType::text,
             std::string("sound"),
             "sound: the growth bound dr = [[0, 1], [0, 0]] r (+ the disturbance); none: SENSE's r' = 0 "
             "(deterministic, not sound)",
             false,
             {"sound", "none"}}};
  }
  void set_options(const sense::Options& o) {
    sound_ = o.text("growth") == "sound";
    if (!sound_ && settings().disturbed()) {
      throw sense::Error("growth = \"none\" has no growth bound to carry the disturbance; use growth = \"sound\"");
    }
  }
  bool growth_free() const { return !sound_; }

  State f(const State& x, const Input& u) const { return State(x[1], u[0]); }
  State radius(const State& r, const Input&) const {
    if (!sound_) return State::Zero();
    Matrix l;
    l << 0, 1, 0, 0;
    return linear_radius(l, r);
  }
  std::string describe() const override {
    return sound_ ? "double integrator: dx0 = x1, dx1 = u0; growth bound dr0 = r1 (+ w)"
                  : "double integrator: dx0 = x1, dx1 = u0; no growth bound (SENSE's r' = 0)";
  }

 private:
  bool sound_ = true;
};

}  // namespace

SENSE_REGISTER_PLUGIN(DoubleIntegrator, plant, "di", "1.1",
                      "double integrator (sound growth bound; growth = \"none\": SENSE's deterministic model)")
