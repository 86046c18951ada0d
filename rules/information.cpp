// Rule `information` (DESIGN.md 4.4, docs/rules.md): the game state is what the
// remote controller knows, so every controller synthesized on it is a function
// of what the controller received and sent; no state it cannot observe is read.
//
// Constant delays (N, M as in `prolonged`): state (y, p, w1..wD), D = N-1+M.
//   y   the cell of the newest measurement the controller is guaranteed to hold,
//       x(k-N+1) (N-1 samples old);
//   p   the warm-up phase min(k, N-1) (only for N > 1): before step N-1 no
//       measurement has arrived and y holds the known x0;
//   wi  the action sent i steps ago (u0 before the first), w1 the newest; wD was
//       applied to y's plant state.
// Under action a: w' = (a, w1..w(D-1)); p' = min(p+1, N-1); y' = y while p < N-1,
// else y' ∈ F(y, wD). Option ca_losses = L: at most L consecutive actions are lost
// (the actuator holds its input); the state keeps L more sent actions and y' ∈ F(y, wi)
// for any i in D..D+L (a named cover, docs/rules.md). While p < N-1 the action is u0 (no measurement yet: as
// `prolonged`'s channel initialisation). Specifications hold on y, the plant's
// trajectory delayed by N-1 steps: every plant state is checked, x0 during the
// warm-up. For a deterministic F the initial states that win equal `prolonged`'s;
// for a nondeterministic F they are a subset, and the controller needs no
// prediction of the current state.
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/ncs_builder.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/transfer.hpp>

#include <fmt/format.h>

#include <cstdint>
#include <string>
#include <vector>

namespace {

using namespace sense;

class Information final : public Rule {
 public:
  std::string describe() const override {
    return "the controller's information: its newest guaranteed measurement and the actions it sent";
  }

  std::vector<OptionSpec> options() const override {
    return {{"ca_losses", OptionType::integer, std::int64_t{0},
             "the most consecutive lost actions L (the actuator holds its input); covered: the input applied is any "
             "of the L+1 actions due",
             false},
            order_option(),
            axis_order_option()};
  }

  NcsModel expand(const ExpansionRequest& r, const Options& o, Context& context) const override {
    const DelayBounds& d = r.delays;
    if (d.sc_min != d.sc_max || d.ca_min != d.ca_max) {
      throw Error(fmt::format(
          "rule 'information' models constant delays so far (--sc N --ca M), not {}; use rule 'time_varying' for "
          "ranges",
          to_string(d)));
    }
    const std::int64_t ca_losses = o.integer("ca_losses");
    if (ca_losses < 0 || ca_losses > 8)
      throw Error(fmt::format("rule 'information': option ca_losses must be between 0 and 8, not {}", ca_losses));
    const auto n = static_cast<std::size_t>(d.sc_max), m_delay = static_cast<std::size_t>(d.ca_max);
    const auto losses = static_cast<std::size_t>(ca_losses);
    const std::size_t due = n - 1 + m_delay;  // D: wD is the action due at y's step
    const std::size_t depth = due + losses;  // with losses, one of wD..w(D+L) is applied
    if (depth > 64) throw Error(fmt::format("rule 'information': N-1+M+L = {} sent actions are too many", depth));
    const Layout& pl = *r.plant.layout;
    const std::size_t px = pl.slot_index("x"), pu = pl.slot_index("u");

    // The layout: y, then the phase, then the action and the sent actions below the
    // states (DESIGN.md 4.0); next copies interleaved with the current ones.
    LayoutBuilder b;
    b.grid("X", pl.slot(px).grid).grid("U", pl.slot(pu).grid);
    if (n > 1) b.grid("P", Grid::discrete(n));
    b.slot("y", "X", {"x", true});
    if (n > 1) b.slot("p", "P", {"p", true});
    if (interleaved_order(o, "information")) b.interleave("x", "u");
    if (const auto order = state_axis_order(o, "information", pl.slot(px).grid.dimension()); !order.empty())
      b.axis_order("x", order);
    b.slot("a", "U", {"u", false});
    for (std::size_t i = 1; i <= depth; ++i) b.slot("w" + std::to_string(i), "U", {"u", true});
    NcsModel m;
    m.layout = b.build(context);
    const Layout& l = *m.layout;
    const std::size_t y = l.slot_index("y"), a = l.slot_index("a");
    const std::optional<std::size_t> p = n > 1 ? std::optional<std::size_t>(l.slot_index("p")) : std::nullopt;
    std::vector<std::size_t> w;
    for (std::size_t i = 1; i <= depth; ++i) w.push_back(l.slot_index("w" + std::to_string(i)));

    m.state = {y};
    if (p) m.state.push_back(*p);
    m.state.insert(m.state.end(), w.begin(), w.end());
    m.input = a;
    m.fresh = {y};
    if (p) m.fresh.push_back(*p);
    m.shift = {{a, w[0]}};
    for (std::size_t i = 0; i + 1 < depth; ++i) m.shift.push_back({w[i], w[i + 1]});
    m.plant_state = y;
    m.closed = true;  // F keeps y in the state set; the phase stays within 0..N-1

    // The roles and the initial state (x0, phase 0, u0 sent before the first step).
    const InitialValue sent_before = r.initial_input ? InitialValue{InitialValue::Kind::initial_input, {}}
                                                     : InitialValue{InitialValue::Kind::any, {}};
    m.slots = {{y,
                SlotRole::plant_state,
                static_cast<int>(n - 1),
                std::nullopt,
                Channel::none,
                {InitialValue::Kind::plant_state, {}}}};
    if (p) m.slots.push_back({*p, SlotRole::memory, 0, std::nullopt, Channel::none, {InitialValue::Kind::code, {0}}});
    for (std::size_t i = 0; i < depth; ++i) {
      m.slots.push_back(
          {w[i], SlotRole::sent_action, static_cast<int>(i + 1), std::nullopt, Channel::none, sent_before});
    }
    // The closed loop: the controller sees the measurement N-1 samples old and what it sent;
    // the phase follows from the step count (tracked, never ambiguous).
    ExecutionSemantics e;
    e.measurement = ExecutionSemantics::MeasurementUse::fixed_age;
    e.actuator_losses = static_cast<int>(losses);
    e.observations = {{Observation::Kind::measurement, y, static_cast<int>(n - 1)}};
    for (std::size_t i = 0; i < depth; ++i)
      e.observations.push_back({Observation::Kind::sent_action, w[i], int(i + 1)});
    m.execution = e;

    // C: y is a plant state, every slot a valid code.
    const bdd y_state = transfer(r.plant.states.function(), pl, l, {{{px, Copy::current}, {y, Copy::current}}});
    m.valid_parts = {Set(m.layout, m.state_space(), y_state).function()};

    // G: the plant step from y under the action applied at its step once the warm-up is
    // over, y kept before. Without losses that is wD; with up to L lost in a row the actuator
    // holds the newest delivered one, any of wD..w(D+L) (a cover: it forgets that holds come
    // in runs of at most L and that a held input stays held).
    // Every input that may be applied must have a successor: a branch the plant leaves the
    // state space by is lost, not unavailable to the environment.
    bdd plant_step = bddfalse, every_branch_moves = bddtrue;
    const bdd y_next_cube = l.cube({{y, Copy::next}});
    for (std::size_t i = due; i <= depth; ++i) {
      const bdd branch = transfer(r.plant.transitions.function(), pl, l,
                                  {{{px, Copy::current}, {y, Copy::current}},
                                   {{pu, Copy::current}, {w[i - 1], Copy::current}},
                                   {{px, Copy::next}, {y, Copy::next}}});
      plant_step |= branch;
      if (losses > 0) every_branch_moves &= bdd_exist(branch, y_next_cube);
    }
    plant_step &= every_branch_moves;
    bdd g = plant_step;
    if (p) {
      const auto last = static_cast<std::uint64_t>(n - 1);
      auto phase = [&](Copy c, std::uint64_t k) { return l.point({*p, c}, std::vector<std::uint64_t>{k}); };
      const bdd measuring = phase(Copy::current, last);
      bdd advance = measuring & phase(Copy::next, last);
      for (std::uint64_t k = 0; k < last; ++k) advance |= phase(Copy::current, k) & phase(Copy::next, k + 1);
      const bdd hold = slots_equal(l, {y, Copy::next}, {y, Copy::current});
      g = advance & ((measuring & plant_step) | ((!measuring) & hold));
      if (r.initial_input) g &= measuring | l.point({a, Copy::current}, *r.initial_input);
    }
    m.step = step_relation(m, g);
    return m;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Information, rule, "information", "0.1",
                      "the controller's information state: controllers that read only what was received and sent")
