// A third-party construction rule: one state slot, one input slot, the plant
// step only (an ideal network). Built against the installed SDK alone.
#include <sense/error.hpp>
#include <sense/ncs_builder.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/rule.hpp>

namespace {

class Passthrough final : public sense::Rule {
 public:
  std::string describe() const override { return "no network: the plant model as an NCS model"; }
  sense::NcsModel expand(const sense::ExpansionRequest& r, const sense::Options&,
                         sense::Context& context) const override {
    if (r.delays.sc_max != 1 || r.delays.ca_max != 1) throw sense::Error("rule 'passthrough' takes delays 1,1 only");
    sense::NcsLayoutSpec spec;
    sense::NcsModel m = sense::ncs_skeleton(r.plant, spec, context);
    m.valid_parts = {sense::in_state_set(m, r.plant)};
    m.step = sense::plant_step(m, r.plant, m.action_slots().back());
    return m;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Passthrough, rule, "passthrough", "0.1", "third-party test rule: no network")
