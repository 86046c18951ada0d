// Inverted pendulum on a cart (CASES.md 7), state (theta, dtheta, x, dx),
// input force; constant growth bound r' = (0.1, 0.4, 0.6, 0.6) as shipped.
#include <sense/error.hpp>
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

#include <cmath>

namespace {

class InvertedPendulum final : public sense::OdePlant<4, 1, InvertedPendulum> {
 public:
  static constexpr sense::Growth growth = sense::Growth::closed;

  std::vector<sense::OptionSpec> options() const override {
    return {{"radius", sense::OptionType::numbers, std::vector<double>{0.1, 0.4, 0.6, 0.6},
             "the constant reached radius r' per dimension", false}};
  }
  void set_options(const sense::Options& o) {
    const auto& r = o.numbers("radius");
    if (r.size() != 4) throw sense::Error("inver: option 'radius' needs 4 numbers");
    radius_ = State(r[0], r[1], r[2], r[3]);
  }

  State f(const State& s, const Input& u) const {
    constexpr double mc = 0.25, mp = 0.5, l = 0.2, g = 9.807;
    const double st = std::sin(s[0]), ct = std::cos(s[0]);
    const double theta_dd = (u[0] * ct - mp * l * s[1] * s[1] * st * ct + (mc + mp) * g * st) /
        (-mp * l * ct * ct + (mc + mp) * l);
    return State(s[1], theta_dd, s[3], (l * theta_dd - g * st) / ct);
  }
  State radius(const State&, const Input&) const { return radius_; }
  std::string describe() const override { return "inverted pendulum on a cart; constant growth bound"; }

 private:
  State radius_{0.1, 0.4, 0.6, 0.6};
};

}  // namespace

SENSE_REGISTER_PLUGIN(InvertedPendulum, plant, "inver", "1.0", "inverted pendulum on a cart (constant growth bound)")
