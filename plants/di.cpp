// Double integrator (CASES.md 1): x0' = x1, x1' = u; deterministic abstraction.
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

namespace {

class DoubleIntegrator final : public sense::OdePlant<2, 1, DoubleIntegrator> {
 public:
  static constexpr sense::Growth growth = sense::Growth::none;
  State f(const State& x, const Input& u) const { return State(x[1], u[0]); }
  std::string describe() const override { return "double integrator: dx0 = x1, dx1 = u0; no growth bound"; }
};

}  // namespace

SENSE_REGISTER_PLUGIN(DoubleIntegrator, plant, "di", "1.0", "double integrator (deterministic)")
