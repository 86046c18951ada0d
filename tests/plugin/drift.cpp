// A third-party plant: a point drifting with speed c plus the input, with a
// growth bound that widens the cell by a fixed factor. Nothing here but the
// installed SDK.
#include <sense/plugin/ode_plant.hpp>
#include <sense/plugin/register.hpp>

namespace {

class Drift final : public sense::OdePlant<1, 1, Drift> {
 public:
  static constexpr sense::Growth growth = sense::Growth::closed;
  std::vector<sense::OptionSpec> options() const override {
    return {{"speed", sense::OptionType::number, 0.5, "drift speed c", false},
            {"widening", sense::OptionType::number, 1.0, "growth factor of the radius per period", false}};
  }
  void set_options(const sense::Options& o) {
    speed_ = o.number("speed");
    widening_ = o.number("widening");
  }
  State f(const State&, const Input& u) const { return State(speed_ + u[0]); }
  State radius(const State& r, const Input&) const { return State(r[0] * widening_); }
  std::string describe() const override { return "drift: dx = c + u"; }

 private:
  double speed_ = 0.5, widening_ = 1.0;
};

}  // namespace

SENSE_REGISTER_PLUGIN(Drift, plant, "drift", "0.1", "third-party test plant: dx = c + u")
