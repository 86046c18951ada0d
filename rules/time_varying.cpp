// Rule `time_varying` (DESIGN.md 4.2): the paper's operator L with delays in
// [sc_min, sc_max] and [ca_min, ca_max]. The state also holds the delay each
// buffered packet suffered; every successor is taken for every new delay, and
// the plant moves from x1 with the newest action that has arrived. With
// equal bounds there are no delay slots and the model is `prolonged`'s.
#include <sense/error.hpp>
#include <sense/ncs_builder.hpp>
#include <sense/plant_graph.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/rule.hpp>

namespace {

using namespace sense;

class TimeVarying final : public Rule {
 public:
  std::string describe() const override {
    return "time-varying delays: bounded sensor and actuator delays, newest arrived action applied";
  }

  std::vector<OptionSpec> options() const override { return {order_option(), axis_order_option()}; }

  NcsModel expand(const ExpansionRequest& r, const Options& o, Context& context) const override {
    const DelayBounds& d = r.delays;
    require_actuator_delay(d, "time_varying");
    NcsLayoutSpec spec;
    spec.state_slots = static_cast<std::size_t>(d.sc_max);
    spec.input_slots = static_cast<std::size_t>(d.ca_max);
    spec.sc_delay_values = static_cast<std::uint64_t>(d.sc_max - d.sc_min + 1);
    spec.ca_delay_values = static_cast<std::uint64_t>(d.ca_max - d.ca_min + 1);
    spec.interleave_inputs = interleaved_order(o, "time_varying");
    spec.state_axis_order =
        state_axis_order(o, "time_varying", r.plant.layout->slot(r.plant.layout->slot_index("x")).grid.dimension());
    prefetch_plant_graph(r.plant);  // the count's explicit work, beside the BDD work below
    NcsModel m = ncs_skeleton(r.plant, spec, context);

    // C: as prolonged (x1 a plant state, flags a suffix, flagged slots in cell 0, coherent chains).
    m.valid_parts = chain_valid_parts(m, r.plant);
    m.closed = true;  // successors shift a coherent chain and add a plant step: valid again
    // The controller sees what it sees under prolonged: x_N and its actions; the delays are hidden.
    prolonged_execution(m);
    const std::vector<std::size_t> flag_list = flag_slots(m), us = m.action_slots(),
                                   delays = m.slots_with(SlotRole::delay_code);
    const std::size_t flags = flag_list.size();

    // G: the plant moves with u_{i*}, i* = min{ i in [ca_min, ca_max] : N̂_i <= i }.
    std::vector<std::size_t> dca;
    for (std::size_t s : delays) {
      if (m.declaration(s).channel == Channel::actuator) dca.push_back(s);
    }
    auto arrived = [&](int i) -> bdd {  // N̂_i <= i, with N̂_i = ca_min + code
      if (dca.empty() || i >= d.ca_max) return bddtrue;
      const std::uint64_t limit = static_cast<std::uint64_t>(i - d.ca_min);
      return m.layout->interval({dca[static_cast<std::size_t>(i - 1)], Copy::current}, 0, 0, limit);
    };
    bdd moves = bddfalse, none_newer = bddtrue;
    for (int i = d.ca_min; i <= d.ca_max; ++i) {
      const bdd newest = none_newer & arrived(i);
      moves |= newest & plant_step(m, r.plant, us[static_cast<std::size_t>(i - 1)]);
      none_newer &= !arrived(i);
    }
    bdd g = moves;
    if (flags > 0) g &= !bdd_ithvar(m.layout->slot(flag_list[0]).domains[0].next[0]);
    if (r.initial_input && flags > 0) {
      g &= flag(m, flags - 1) >> m.layout->point({m.input, Copy::current}, *r.initial_input);
    }
    m.step = step_relation(m, g);
    // C leaves the delay slots free and G the new delays: every code of them
    // multiplies the counts of the chains (the applied input is one of the
    // free input slots whichever it is, so Σ over it gives deg).
    Count state_factor = 1, fresh_factor = 1;
    for (std::size_t s : delays) state_factor *= m.layout->slot(s).grid.points();
    for (std::size_t f : m.fresh) {
      if (f != m.plant_state && (flags == 0 || f != flag_list[0])) fresh_factor *= m.layout->slot(f).grid.points();
    }
    count_by_chains(m, r.plant, r.initial_input.has_value(), state_factor, fresh_factor);
    return m;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(TimeVarying, rule, "time_varying", "1.0", "time-varying delays (the paper's operator L)")
