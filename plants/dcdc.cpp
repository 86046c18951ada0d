// Boost DC-DC converter (CASES.md 6, 12): switched affine dx = A_u x + b with
// modes u = 1 and u = 2; growth bound dr = M_u r integrated like the ODE, M_u
// being A_u with absolute off-diagonal entries.
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

#include <cmath>

namespace {

class DcDc final : public sense::OdePlant<2, 1, DcDc> {
 public:
  static constexpr sense::Growth growth = sense::Growth::closed;
  static constexpr bool bounds_disturbance = true;  // dr = M_u r + w̄

  std::vector<sense::OptionSpec> options() const override {
    return {{"r0", sense::OptionType::number, 1.0, "load resistance", false},
            {"vs", sense::OptionType::number, 1.0, "source voltage", false},
            {"rl", sense::OptionType::number, 0.05, "inductor resistance", false},
            {"rc", sense::OptionType::number, 0.005, "capacitor resistance (rl/10 in the case study)", false},
            {"xl", sense::OptionType::number, 3.0, "inductance", false},
            {"xc", sense::OptionType::number, 70.0, "capacitance", false}};
  }
  void set_options(const sense::Options& o) {
    const double r0 = o.number("r0"), vs = o.number("vs"), rl = o.number("rl"), rc = o.number("rc");
    const double xl = o.number("xl"), xc = o.number("xc");
    b_ = vs / xl;
    a1_ << -rl / xl, 0, 0, -1 / xc * 1 / (r0 + rc);
    a2_ << -1 / xl * (rl + r0 * rc / (r0 + rc)), -1 / xl * r0 / (r0 + rc) / 5, 5 * r0 / (r0 + rc) * 1 / xc,
        -1 / xc * 1 / (r0 + rc);
    m1_ = a1_;
    m2_ = a2_;
    m2_(0, 1) = std::fabs(a2_(0, 1));
    m2_(1, 0) = std::fabs(a2_(1, 0));
  }

  State f(const State& x, const Input& u) const {
    const Matrix& a = u[0] == 1 ? a1_ : a2_;
    return State(a(0, 0) * x[0] + a(0, 1) * x[1] + b_, a(1, 0) * x[0] + a(1, 1) * x[1]);
  }
  State radius(const State& r, const Input& u) const { return linear_radius(u[0] == 1 ? m1_ : m2_, r); }
  std::string describe() const override {
    return "boost DC-DC converter: dx = A_u x + b, u in {1, 2}; growth bound dr = M_u r (+ w̄ with a disturbance)";
  }

 private:
  double b_ = 0;
  Matrix a1_ = Matrix::Zero(), a2_ = Matrix::Zero(), m1_ = Matrix::Zero(), m2_ = Matrix::Zero();
};

}  // namespace

SENSE_REGISTER_PLUGIN(DcDc, plant, "dcdc", "1.0", "boost DC-DC converter, switched affine, Metzler growth bound")
