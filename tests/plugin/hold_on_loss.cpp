// A third-party construction rule whose state is not of the prolonged family:
// an actuator channel that loses at most L packets in a row, the actuator
// holding its last input meanwhile (option `losses`, default 1). The sensor is
// ideal (delays 1,1: the controller measures x(k) at step k, its action is
// applied from step k+1 on when it arrives).
//
// State (x1, lost, in_flight, held): the plant state; how many actions were
// lost in a row; the action sent last step, on its way; the input the
// actuator applies now. Under action a:
//   delivered:      lost' = 0,        held' = in_flight;
//   lost (lost<L):  lost' = lost + 1, held' = held;
//   then x1' ∈ F(x1, held'), in_flight' = a.
// The controller observes x1 (measured) and in_flight (it sent it); whether a
// packet was lost, and so `lost` and `held`, it does not see: simulate and the
// generated remote controller track the states consistent with what it saw.
// Built against the installed SDK alone (docs/writing-a-rule.md walks through it).
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/ncs_builder.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/transfer.hpp>

#include <cstdint>
#include <string>

namespace {

class HoldOnLoss final : public sense::Rule {
 public:
  std::string describe() const override {
    return "an actuator channel that loses at most L actions in a row, the actuator holding its input";
  }
  std::vector<sense::OptionSpec> options() const override {
    return {{"losses", sense::OptionType::integer, std::int64_t{1}, "the most consecutive lost actions L", false}};
  }

  sense::NcsModel expand(const sense::ExpansionRequest& r, const sense::Options& o,
                         sense::Context& context) const override {
    using sense::Copy;
    if (r.delays.sc_max != 1 || r.delays.ca_min != 1 || r.delays.ca_max != 1) {
      throw sense::Error("rule 'hold_on_loss' models delays 1,1 only (give --sc 1 --ca 1)");
    }
    const std::int64_t losses = o.integer("losses");
    if (losses < 1 || losses > 64) throw sense::Error("rule 'hold_on_loss': option losses must be between 1 and 64");
    const sense::Layout& pl = *r.plant.layout;
    const std::size_t px = pl.slot_index("x"), pu = pl.slot_index("u");

    // The layout: next copies interleaved with the current ones inside each group, inputs below
    // the states (DESIGN.md 4.0); the action `a` and the slots it is copied into share a group.
    sense::LayoutBuilder b;
    b.grid("X", pl.slot(px).grid)
        .grid("U", pl.slot(pu).grid)
        .grid("L", sense::Grid::discrete(static_cast<std::uint64_t>(losses) + 1));
    b.slot("x1", "X", {"x", true}).slot("lost", "L", {"lost", true});
    b.slot("a", "U", {"u", false}).slot("in_flight", "U", {"u", true}).slot("held", "U", {"u", true});
    sense::NcsModel m;
    m.layout = b.build(context);
    const sense::Layout& l = *m.layout;
    const std::size_t x1 = l.slot_index("x1"), lost = l.slot_index("lost"), a = l.slot_index("a"),
                      flight = l.slot_index("in_flight"), held = l.slot_index("held");
    m.state = {x1, lost, flight, held};
    m.input = a;
    m.fresh = {x1, lost, held};
    m.shift = {{a, flight}};
    m.plant_state = x1;
    m.closed = true;  // F keeps x1 in the state set, lost stays within 0..L

    // The roles, and where the initial states start: x0, nothing lost, u0 sent and held.
    using sense::InitialValue;
    using sense::SlotRole;
    m.slots = {
        {x1, SlotRole::plant_state, 0, std::nullopt, sense::Channel::none, {InitialValue::Kind::plant_state, {}}},
        {lost, SlotRole::loss_counter, 0, std::nullopt, sense::Channel::actuator, {InitialValue::Kind::code, {0}}},
        {flight, SlotRole::sent_action, 1, std::nullopt, sense::Channel::none, {InitialValue::Kind::initial_input, {}}},
        {held, SlotRole::held_input, 0, std::nullopt, sense::Channel::none, {InitialValue::Kind::initial_input, {}}}};
    // The closed loop: the controller sees x1 and what it sent; up to L actions lost in a row.
    sense::ExecutionSemantics e;
    e.actuator_losses = static_cast<int>(losses);
    e.observations = {{sense::Observation::Kind::measurement, x1, 0},
                      {sense::Observation::Kind::sent_action, flight, 1}};
    m.execution = e;

    // C: x1 is a plant state (the other slots take every valid code).
    m.valid_parts = {sense::transfer(r.plant.states.function(), pl, l, {{{px, Copy::current}, {x1, Copy::current}}})};
    // G: deliver or lose, then the plant step with the new held input.
    auto plant_with = [&](std::size_t u) {
      return sense::transfer(r.plant.transitions.function(), pl, l,
                             {{{px, Copy::current}, {x1, Copy::current}},
                              {{pu, Copy::current}, {u, Copy::current}},
                              {{px, Copy::next}, {x1, Copy::next}}});
    };
    const bdd zero_lost = l.point({lost, Copy::next}, std::vector<std::uint64_t>{0});
    const bdd delivered = zero_lost & sense::slots_equal(l, {held, Copy::next}, {flight, Copy::current});
    bdd one_more = bddfalse;
    for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(losses); ++k) {
      one_more |= l.point({lost, Copy::current}, std::vector<std::uint64_t>{k}) &
          l.point({lost, Copy::next}, std::vector<std::uint64_t>{k + 1});
    }
    const bdd lost_packet = one_more & sense::slots_equal(l, {held, Copy::next}, {held, Copy::current});
    // x1' follows held': write F over held's next copy through held' = in_flight or held.
    const bdd moves = (delivered & plant_with(flight)) | (lost_packet & plant_with(held));
    m.step = sense::step_relation(m, moves);
    return m;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(HoldOnLoss, rule, "hold_on_loss", "0.1",
                      "third-party test rule: up to L lost actions in a row, the actuator holds its input")
