// Fully actuated planar robot (CASES.md 2, 3): x' = u; deterministic.
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

namespace {

class Robot final : public sense::OdePlant<2, 2, Robot> {
 public:
  static constexpr sense::Growth growth = sense::Growth::none;
  State f(const State&, const Input& u) const { return u; }
  std::string describe() const override { return "planar robot: dx = u (2-D); no growth bound"; }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Robot, plant, "robot", "1.0", "fully actuated planar robot, dx = u (robot16, robot64)")
