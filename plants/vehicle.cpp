// Kinematic bicycle (CASES.md 8, 9, 11): SCOTS's HSCC'16 vehicle with its
// closed-form growth bound r0' = r0 + c r2 tau, r1' = r1 + c r2 tau.
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

#include <cmath>

namespace {

class Vehicle final : public sense::OdePlant<3, 2, Vehicle> {
 public:
  static constexpr sense::Growth growth = sense::Growth::closed;
  // The closed form is the flow of dr = L r with L = [[0, 0, c], [0, 0, c], [0, 0, 0]]; with a
  // disturbance bound w̄ that flow adds w̄ tau, and c w̄2 tau^2 / 2 to the first two axes.
  static constexpr bool bounds_disturbance = true;
  // The position enters no derivative: the RK4 stages depend on the heading and the input only.
  static constexpr unsigned passive_axes = 0b011;
  State f(const State& x, const Input& u) const {
    const double alpha = std::atan(std::tan(u[1]) / 2.0);
    return State(u[0] * std::cos(alpha + x[2]) / std::cos(alpha), u[0] * std::sin(alpha + x[2]) / std::cos(alpha),
                 u[0] * std::tan(u[1]));
  }
  State radius(const State& r, const Input& u) const {
    const double c = std::fabs(u[0] * std::sqrt(std::tan(u[1]) * std::tan(u[1]) / 4.0 + 1));
    const double tau = settings().tau;
    const State& w = disturbance_bound();
    if (w.isZero()) return State(r[0] + c * r[2] * tau, r[1] + c * r[2] * tau, r[2]);
    const double spread = c * w[2] * tau * tau / 2;
    return State(r[0] + c * r[2] * tau + w[0] * tau + spread, r[1] + c * r[2] * tau + w[1] * tau + spread,
                 r[2] + w[2] * tau);
  }
  std::string describe() const override {
    return "kinematic bicycle: dx = u0 cos(a + x2)/cos a, dy = u0 sin(a + x2)/cos a, dtheta = u0 tan u1, "
           "a = atan(tan(u1)/2); growth r' = r + c r2 tau";
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Vehicle, plant, "vehicle", "1.0", "kinematic bicycle (SCOTS HSCC'16 vehicle)")
