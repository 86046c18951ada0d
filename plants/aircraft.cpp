// Aircraft landing (SCOTS v0.2's `aircraft` example; Reissig, Weber, Rungger, TAC 2017):
// the longitudinal dynamics of a DC-9 in the landing phase, x = (velocity m/s, flight-path
// angle rad, altitude m), u = (thrust N, angle of attack rad). The growth bound is SCOTS's:
// dr/dt = L(u) r + w̄ with its Lipschitz matrix (the problem's [disturbance] gives w̄;
// SCOTS's example uses (0.108, 0.002, 0) for input disturbances).
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

#include <cmath>

namespace {

class Aircraft final : public sense::OdePlant<3, 2, Aircraft> {
 public:
  static constexpr sense::Growth growth = sense::Growth::matrix;
  // The altitude enters no derivative: its RK4 stages are those of (v, gamma) (ode_plant.hpp).
  static constexpr unsigned passive_axes = 0b100;

  std::vector<sense::OptionSpec> options() const override {
    return {{"mass", sense::OptionType::number, 60000.0, "aircraft mass in kg", false},
            {"g", sense::OptionType::number, 9.81, "gravitational acceleration in m/s^2", false}};
  }
  void set_options(const sense::Options& o) {
    mass_ = o.number("mass");
    mg_ = mass_ * o.number("g");
    inverse_mass_ = 1.0 / mass_;
  }

  // Drag (2.7 + 3.08 c^2) x0^2 and lift 68.6 c x0^2 with c = 1.25 + 4.2 u1, as in the source:
  // the same operations in the same order, so that the abstraction matches SCOTS's. What
  // depends on the input only is computed once per input (RK4 calls f 4 nint times with one
  // input, and the abstraction goes through the inputs of a state in turn): the same doubles.
  State f(const State& x, const Input& u) const {
    if (u[0] != input_.thrust || u[1] != input_.angle) input_ = InputTerms(u);
    const double sin_gamma = std::sin(x[1]), cos_gamma = std::cos(x[1]);
    return State(inverse_mass_ * (input_.thrust_cos - input_.drag * x[0] * x[0] - mg_ * sin_gamma),
                 (1.0 / (mass_ * x[0])) * (input_.thrust_sin + input_.lift * x[0] * x[0] - mg_ * cos_gamma),
                 x[0] * sin_gamma);
  }
  // SCOTS's Lipschitz matrix over the state grid of the example (computed there with
  // Mathematica for velocities 58..83 m/s and angles -3..0 degrees); third column zero.
  Matrix L(const Input& u) const {
    Matrix l = Matrix::Zero();
    l(0, 0) = -0.001919 * (2.7 + 3.08 * (1.25 + 4.2 * u[1]) * (1.25 + 4.2 * u[1]));
    l(0, 1) = 9.8100000000000041;
    l(1, 0) = 0.00294 + 0.00481 * u[1];
    l(1, 1) = 0.003526;
    l(2, 0) = 0.074252;
    l(2, 1) = 83.2;
    return l;
  }
  std::string describe() const override {
    return "aircraft landing (DC-9): dv = (T cos a - D(a) v^2 - m g sin g)/m, dg = (T sin a + L(a) v^2 - m g cos g)/(m v), "
           "dh = v sin g; growth dr = L(u) r + w";
  }

 private:
  struct InputTerms {
    InputTerms() = default;
    explicit InputTerms(const Input& u)
        : thrust(u[0]),
          angle(u[1]),
          thrust_cos(u[0] * std::cos(u[1])),
          thrust_sin(u[0] * std::sin(u[1])),
          drag(2.7 + 3.08 * (1.25 + 4.2 * u[1]) * (1.25 + 4.2 * u[1])),
          lift(68.6 * (1.25 + 4.2 * u[1])) {}
    double thrust = std::nan(""), angle = std::nan("");  // NaN: nothing cached yet
    double thrust_cos = 0, thrust_sin = 0, drag = 0, lift = 0;
  };
  double mass_ = 60000.0, mg_ = 60000.0 * 9.81, inverse_mass_ = 1.0 / 60000.0;
  mutable InputTerms input_;  // each evaluator has its own copy of the plant (one per thread)
};

}  // namespace

SENSE_REGISTER_PLUGIN(Aircraft, plant, "aircraft", "1.0", "aircraft landing (SCOTS v0.2's aircraft example)")
