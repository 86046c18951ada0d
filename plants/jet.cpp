// Moore-Greitzer jet engine (CASES.md 5). The growth bound is SCOTS's closed
// form, a constant matrix L computed from the incoming radius r0, including
// its quirk: both exponentials carry the minus sign, so L is diagonal.
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

#include <cmath>

namespace {

class Jet final : public sense::OdePlant<2, 1, Jet> {
 public:
  static constexpr sense::Growth growth = sense::Growth::closed;

  std::vector<sense::OptionSpec> options() const override {
    return {{"omega_squared", sense::OptionType::number, 1.0, "the constant omega^2 of the model", false}};
  }
  void set_options(const sense::Options& o) { omega2_ = o.number("omega_squared"); }

  State f(const State& x, const Input& u) const {
    return State(-x[1] - 1.5 * x[0] * x[0] - 0.5 * x[0] * x[0] * x[0], (x[0] - u[0]) / omega2_);
  }
  State radius(const State& r, const Input&) const {
    const double tau = settings().tau;
    const double rho = r[0];
    const double a = -3 * rho - 1.5 * rho * rho;
    const double b = 1 / omega2_;
    const double d = a * a + 4 * b;
    const double s = std::sqrt(d);
    const double e1 = std::exp(a / 2 - s / 2);
    const double e2 = std::exp(a / 2 - s / 2);  // sic: SCOTS's jet.cc has the minus sign twice
    const double l00 = tau * (e1 * s + e2 * s - a * e1 + a * e2) / (2 * s);
    const double l01 = tau * (a * a * e1 - a * a * e2 - e1 * d + e2 * d) / (4 * s);
    const double l10 = tau * (e1 - e2) / s;
    const double l11 = tau * (e1 * s + e2 * s + a * (e1 + e2)) / (2 * s);
    State out;
    out[0] = r[0] * l00 + r[1] * l01;
    out[1] = out[0] * l10 + r[1] * l11;  // sic: uses the updated r0' (no effect, l10 = 0)
    return out;
  }
  std::string describe() const override {
    return "Moore-Greitzer jet engine: dx0 = -x1 - 1.5 x0^2 - 0.5 x0^3, dx1 = (x0 - u)/omega^2; closed-form growth bound";
  }

 private:
  double omega2_ = 1;
};

}  // namespace

SENSE_REGISTER_PLUGIN(Jet, plant, "jet", "1.0", "Moore-Greitzer jet engine with SCOTS's closed-form growth bound")
