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
//
// Time-varying delays (--sc a:N --ca c:M): the controller buffers each measurement
// until it is N-1 samples old, when it has surely arrived, so the sensor side is the
// constant one of N; the actuator applies the newest action that arrived, one sent
// c..M steps before (+ L with losses): y' ∈ F(y, wi) for i in N-1+c .. N-1+M+L.
// Option applied = any (default) lets it be any of them each step, a named cover that
// forgets that the newest-wins actuator never goes back to an older action; applied =
// tracked keeps that in a slot h (the oldest age the applied action may have), which
// makes the model exact for the delays (tested against the explicit knowledge game).
// Option acks = true: each measurement packet carries the input the actuator applied
// before it was taken (a smart actuator beside the sensor), so the controller knows
// which action moved y's predecessor to y. A slot v holds it (observed); the step picks
// the applied action v' among those h allows, y' ∈ F(y, v'), and h' follows from v'
// rather than from y': exact for the delays however nondeterministic the plant.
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
            {"applied",
             OptionType::text,
             std::string("any"),
             "which sent action the actuator may apply, with time-varying actuator delays or losses: any (any in the "
             "window: a cover) or tracked (a slot h keeps the oldest age it may have, since the newest-wins actuator "
             "never goes back to an older action: exact for the delays, about twice the synthesis time)",
             false,
             {"tracked", "any"}},
            {"acks", OptionType::boolean, false,
             "measurement packets carry the input the actuator applied before they were taken: the controller "
             "knows which action was applied, with time-varying actuator delays or losses (a slot v; `applied` is "
             "then tracked from it)",
             false},
            order_option(),
            axis_order_option()};
  }

  NcsModel expand(const ExpansionRequest& r, const Options& o, Context& context) const override {
    const DelayBounds& d = r.delays;
    const std::int64_t ca_losses = o.integer("ca_losses");
    if (ca_losses < 0 || ca_losses > 8)
      throw Error(fmt::format("rule 'information': option ca_losses must be between 0 and 8, not {}", ca_losses));
    // Sensor delays up to sc_max: the controller buffers every measurement until it is
    // sc_max - 1 samples old (then it has surely arrived), which makes the sensor side
    // constant (N = sc_max). Actuator delays ca_min..ca_max: the input applied at y's step
    // is any action sent ca_min..ca_max (+ L with losses) steps before it.
    const auto n = static_cast<std::size_t>(d.sc_max), m_delay = static_cast<std::size_t>(d.ca_max);
    const auto losses = static_cast<std::size_t>(ca_losses);
    const std::size_t first_due = n - 1 + static_cast<std::size_t>(d.ca_min);  // the newest action that may apply
    const std::size_t due = n - 1 + m_delay;  // D: wD, the oldest one that surely arrived
    const std::size_t depth = due + losses;  // with losses, one of w(first_due)..w(D+L) is applied
    const std::size_t window = depth - first_due + 1;  // how many sent actions may be the applied one
    // With acknowledgements the applied action is observed, so its age is tracked from it.
    const bool acks = window > 1 && o.boolean("acks");
    const bool tracked = window > 1 && (acks || o.text("applied") == "tracked");
    if (depth > 64) throw Error(fmt::format("rule 'information': N-1+M+L = {} sent actions are too many", depth));
    const Layout& pl = *r.plant.layout;
    const std::size_t px = pl.slot_index("x"), pu = pl.slot_index("u");

    // The layout: y, then the phase, then the action and the sent actions below the
    // states (DESIGN.md 4.0); next copies interleaved with the current ones.
    LayoutBuilder b;
    b.grid("X", pl.slot(px).grid).grid("U", pl.slot(pu).grid);
    if (n > 1) b.grid("P", Grid::discrete(n));
    if (tracked) b.grid("H", Grid::discrete(window));
    b.slot("y", "X", {"x", true});
    if (n > 1) b.slot("p", "P", {"p", true});
    if (tracked) b.slot("h", "H", {"h", true});
    if (acks) b.slot("v", "U", {"u", true});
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
    const std::size_t h_slot = tracked ? l.slot_index("h") : 0;  // meaningful when tracked
    const std::size_t v_slot = acks ? l.slot_index("v") : 0;  // meaningful with acks
    std::vector<std::size_t> w;
    for (std::size_t i = 1; i <= depth; ++i) w.push_back(l.slot_index("w" + std::to_string(i)));

    m.state = {y};
    if (p) m.state.push_back(*p);
    if (tracked) m.state.push_back(h_slot);
    if (acks) m.state.push_back(v_slot);
    m.state.insert(m.state.end(), w.begin(), w.end());
    m.input = a;
    m.fresh = {y};
    if (p) m.fresh.push_back(*p);
    if (tracked) m.fresh.push_back(h_slot);
    if (acks) m.fresh.push_back(v_slot);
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
    if (tracked) {
      m.slots.push_back({h_slot,
                         SlotRole::memory,
                         0,
                         std::nullopt,
                         Channel::none,
                         {InitialValue::Kind::code, {static_cast<std::uint64_t>(window - 1)}}});
    }
    // v: the input applied before y was measured (u0 before the first step), from the packet.
    if (acks)
      m.slots.push_back({v_slot, SlotRole::held_input, static_cast<int>(n), std::nullopt, Channel::none, sent_before});
    for (std::size_t i = 0; i < depth; ++i) {
      m.slots.push_back(
          {w[i], SlotRole::sent_action, static_cast<int>(i + 1), std::nullopt, Channel::none, sent_before});
    }
    // The closed loop: the controller sees the measurement N-1 samples old and what it sent;
    // the phase follows from the step count (tracked, never ambiguous).
    ExecutionSemantics e;
    e.measurement = ExecutionSemantics::MeasurementUse::fixed_age;
    e.actuator_losses = static_cast<int>(losses);
    e.acknowledgements = acks;
    // Packets of both channels carry no more than what the fixed age needs: the simulator's
    // network draws sensor delays up to sc_max - 1 and actuator delays within ca_min..ca_max.
    e.observations = {{Observation::Kind::measurement, y, static_cast<int>(n - 1)}};
    for (std::size_t i = 0; i < depth; ++i)
      e.observations.push_back({Observation::Kind::sent_action, w[i], int(i + 1)});
    // The packet of y (taken N-1 steps ago) acknowledges the input applied from N steps ago on.
    if (acks) e.observations.push_back({Observation::Kind::applied_action, v_slot, static_cast<int>(n)});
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
    const bdd y_next_cube = l.cube({{y, Copy::next}});
    std::vector<bdd> branches, moves;  // per offset j: the action w(first_due + j) applied
    for (std::size_t i = first_due; i <= depth; ++i) {
      branches.push_back(transfer(r.plant.transitions.function(), pl, l,
                                  {{{px, Copy::current}, {y, Copy::current}},
                                   {{pu, Copy::current}, {w[i - 1], Copy::current}},
                                   {{px, Copy::next}, {y, Copy::next}}}));
      moves.push_back(bdd_exist(branches.back(), y_next_cube));
    }
    bdd plant_step = bddfalse;
    if (!tracked) {
      bdd every_branch_moves = bddtrue;
      for (std::size_t j = 0; j < window; ++j) {
        plant_step |= branches[j];
        if (window > 1) every_branch_moves &= moves[j];
      }
      plant_step &= every_branch_moves;
    } else {
      // h = k: the applied action is one of offsets 0..k. The observed y' tells which
      // offsets explain it; the newest-wins rule lets the next one be at most one older
      // than the oldest of them: h' = min(m + 1, W - 1), m the largest offset <= k with
      // y' ∈ F(y, w(first_due + m)). Exact for the delays; a cover with losses.
      auto code = [&](Copy c, std::size_t k) {
        return l.point({h_slot, c}, std::vector<std::uint64_t>{static_cast<std::uint64_t>(k)});
      };
      // With acks the applied value v' is observed instead: the offsets that explain it are
      // those holding v', the plant moves under v', and m is the largest offset <= k holding it.
      std::vector<bdd> applied_is;  // per offset j: v' = w(first_due + j)
      if (acks) {
        for (std::size_t j = 0; j < window; ++j)
          applied_is.push_back(slots_equal(l, {v_slot, Copy::next}, {w[first_due + j - 1], Copy::current}));
      }
      for (std::size_t k = 0; k < window; ++k) {
        bdd all_move = bddtrue, explained = bddfalse, newer_not = bddtrue;
        for (std::size_t j = 0; j <= k; ++j) all_move &= moves[j];
        for (std::size_t m = k + 1; m-- > 0;) {  // m = k, k-1, ..., 0: the largest explaining offset
          const bdd explains = acks ? applied_is[m] & branches[m] : branches[m];
          explained |= explains & newer_not & code(Copy::next, std::min(m + 1, window - 1));
          newer_not &= acks ? !applied_is[m] : !branches[m];
        }
        plant_step |= code(Copy::current, k) & all_move & explained;
      }
    }
    bdd g = plant_step;
    if (p) {
      const auto last = static_cast<std::uint64_t>(n - 1);
      auto phase = [&](Copy c, std::uint64_t k) { return l.point({*p, c}, std::vector<std::uint64_t>{k}); };
      const bdd measuring = phase(Copy::current, last);
      bdd advance = measuring & phase(Copy::next, last);
      for (std::uint64_t k = 0; k < last; ++k) advance |= phase(Copy::current, k) & phase(Copy::next, k + 1);
      bdd hold = slots_equal(l, {y, Copy::next}, {y, Copy::current});
      if (tracked) hold &= slots_equal(l, {h_slot, Copy::next}, {h_slot, Copy::current});
      if (acks) hold &= slots_equal(l, {v_slot, Copy::next}, {v_slot, Copy::current});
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
