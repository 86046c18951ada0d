// Two planar robots, one state vector (CASES.md 4): x' = u in 4-D; deterministic.
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

namespace {

class TwoRobots final : public sense::OdePlant<4, 4, TwoRobots> {
 public:
  static constexpr sense::Growth growth = sense::Growth::none;
  State f(const State&, const Input& u) const { return u; }
  std::string describe() const override { return "two planar robots: dx = u (4-D); no growth bound"; }
};

}  // namespace

SENSE_REGISTER_PLUGIN(TwoRobots, plant, "tworobots", "1.0", "two planar robots, dx = u in 4-D")
