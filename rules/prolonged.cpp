// Rule `prolonged` (DESIGN.md 4.1): constant delays, every packet padded to
// the maximum delay, N state slots and M input slots. The plant moves from
// x1 with the oldest buffered action uM. Option compat = "sense" reproduces
// SENSE's relation and counts exactly (docs/rules.md).
#include <sense/error.hpp>
#include <sense/ncs_builder.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/transfer.hpp>

namespace {

using namespace sense;

// Channel initialisation and coherent chains, our semantics: flags form a
// suffix (x2..xN fill in order), a flagged slot holds cell 0, and every
// unflagged older state has a plant transition to the next newer one.
bdd valid_states(const NcsModel& m, const PlantModel& plant) {
  bdd c = bddtrue;
  const std::size_t flags = m.q_slots.size();
  for (std::size_t k = flags; k-- > 0;) {
    c &= flag(m, k) >> cell_zero(m, {m.x_slots[k + 1], Copy::current});
    if (k + 1 < flags) c &= flag(m, k) >> flag(m, k + 1);
  }
  for (std::size_t i = m.x_slots.size() - 1; i-- > 0;) c &= (!flag(m, i)) >> chain_link(m, plant, i);
  return c;
}

// While the controller has no measurement (xN is q) its action is u0.
bdd frozen_action(const NcsModel& m, const ExpansionRequest& r) {
  if (!r.initial_input || m.q_slots.empty()) return bddtrue;
  return flag(m, m.q_slots.size() - 1) >> m.layout->point({m.input, Copy::current}, *r.initial_input);
}

bdd first_flag_clear(const NcsModel& m) {
  if (m.q_slots.empty()) return bddtrue;
  return !bdd_ithvar(m.layout->slot(m.q_slots[0]).domains[0].next[0]);
}

class Prolonged final : public Rule {
 public:
  std::vector<OptionSpec> options() const override {
    return {{"compat", OptionType::text, std::string("none"),
             "\"sense\": reproduce SENSE's relation and its transition counts (quirks included)", false}};
  }
  std::string describe() const override { return "prolonged delays: constant sensor and actuator delays (FIFO channels)"; }

  NcsModel expand(const ExpansionRequest& r, const Options& o, Context& context) const override {
    const DelayBounds& d = r.delays;
    if (d.sc_min != d.sc_max || d.ca_min != d.ca_max) {
      throw Error("rule 'prolonged' needs constant delays (min = max in both channels); use rule 'time_varying'");
    }
    const std::string compat = o.text("compat");
    if (compat != "none" && compat != "sense") throw Error("rule 'prolonged': option compat must be \"none\" or \"sense\"");
    NcsLayoutSpec spec;
    spec.state_slots = static_cast<std::size_t>(d.sc_max);
    spec.input_slots = static_cast<std::size_t>(d.ca_max);
    spec.flag_current_state = compat == "sense";
    NcsModel m = ncs_skeleton(r.plant, spec, context);
    m.rule = compat == "sense" ? "prolonged (compat sense)" : "prolonged";
    m.delays = d;
    const std::size_t oldest_input = m.u_slots.back();
    if (compat == "sense") return sense_compat(std::move(m), r.plant);

    m.valid = Set(m.layout, m.state_space(), valid_states(m, r.plant) & in_state_set(m, r.plant)).function();
    m.step = Set(m.layout, m.step_space(),
                 plant_step(m, r.plant, oldest_input) & first_flag_clear(m) & frozen_action(m, r))
                 .function();
    return m;
  }

 private:
  // SENSE's relation (sense-reference.md 2.3): chains on every slot, q slots
  // in cell 0, the N + 1 flag patterns, and while any flag is set every
  // input equal; counted over all codes of its variables.
  static NcsModel sense_compat(NcsModel m, const PlantModel& plant) {
    const std::size_t n = m.x_slots.size();
    bdd links = bddtrue;
    for (std::size_t i = n - 1; i-- > 0;) links &= chain_link(m, plant, i);
    bdd inputs_equal = bddtrue;
    for (std::size_t i = 0; i + 1 < m.u_slots.size(); ++i) {
      inputs_equal &= slots_equal(*m.layout, {m.u_slots[i], Copy::current}, {m.u_slots[i + 1], Copy::current});
    }
    bdd patterns = bddfalse, any_flag = bddfalse;
    for (std::size_t c = 0; c <= n; ++c) {  // flags set exactly on slots c+1..N (1-based); c = N: none
      bdd p = bddtrue;
      for (std::size_t k = 0; k < n; ++k) p &= k >= c ? flag(m, k) : !flag(m, k);
      if (c < n) {
        for (std::size_t k = c; k < n; ++k) p &= cell_zero(m, {m.x_slots[k], Copy::current});
        p &= inputs_equal;
      }
      patterns |= p;
    }
    for (std::size_t k = 0; k < n; ++k) any_flag |= flag(m, k);
    m.valid = links & patterns;
    const bdd action_equal = slots_equal(*m.layout, {m.input, Copy::current}, {m.u_slots[0], Copy::current});
    m.step = plant_step(m, plant, m.u_slots.back()) & first_flag_clear(m) & (any_flag >> action_equal);
    m.raw_codes = true;
    return m;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Prolonged, rule, "prolonged", "1.0", "constant (prolonged) delays; compat = \"sense\" for SENSE's relation")
