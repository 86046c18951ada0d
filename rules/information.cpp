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
// else y' ∈ F(y, wD). An actuator delay of 0 (--ca 0) applies an action in the period
// it is sent: with N = 1 the state is y alone and y' ∈ F(y, a), the delay-free loop
// SCOTS synthesizes for (w0 below stands for a). Option ca_losses = L: at most L consecutive actions are lost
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
// makes the model exact for the delays (tested against the explicit knowledge game). With an
// actuator delay window and losses, tracked makes h the set of offsets the applied action may
// have (OffsetTracking: behind a constant delay the set of hold lengths, the exact loss counter).
// Option sc_losses = K: at most K measurements in a row are lost. y is then the newest
// measurement at least N-1 old, c = 0..K samples older (observed: its time stamp), and the
// specification holds on a hidden slot x, the state N-1 old, which no step reads: every
// value the controller cannot rule out must meet it (lossy_sensor_step below; with applied =
// tracked or acks, tracked_lossy_sensor_step follows the actuator along the lost steps).
// Option measurement = freshest: the controller acts on the newest measurement it holds
// (any age; expand_freshest below), the specification on the current state, hidden; with
// applied = tracked a slot h follows the actuator along the steps, and with acks a slot v the
// input acknowledged by the packet of y (tracked_freshest_step).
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

#include "plant_chain.hpp"

#include <fmt/format.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace {

using namespace sense;

// The states whose slot holds the code k (a single-axis slot: a counter, a phase, a set of offsets).
bdd code_of(const Layout& l, SlotRef slot, std::uint64_t k) { return l.point(slot, std::vector<std::uint64_t>{k}); }

// The slots and bounds of the lossy-sensor step.
struct LossySensor {
  std::size_t y, x, c;  // the newest measurement at least N-1 old, the state N-1 old, how much older y is
  std::size_t losses;  // K
  std::size_t n;  // N
  DelayBounds delays;
  std::size_t actuator_losses;  // L
};

// The actions by age: [0] the action being chosen (with an actuator delay of 0 it acts in the
// period it is sent), [i] w_i, the one sent i steps ago.
std::vector<std::size_t> actions_by_age(std::size_t a, const std::vector<std::size_t>& w) {
  std::vector<std::size_t> out{a};
  out.insert(out.end(), w.begin(), w.end());
  return out;
}

// The shift of the sent actions: a into w1, w_i into w_(i+1); none when nothing is kept
// (delays 1,0: the loop of SCOTS, where the controller keeps nothing it sent).
std::vector<std::pair<std::size_t, std::size_t>> sent_shift(std::size_t a, const std::vector<std::size_t>& w) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  if (w.empty()) return out;
  out.push_back({a, w[0]});
  for (std::size_t i = 0; i + 1 < w.size(); ++i) out.push_back({w[i], w[i + 1]});
  return out;
}

// With up to K lost measurements in a row (option sc_losses): y is the newest measurement
// at least N-1 samples old, c samples older than that (c = 0..K, observed: its packet's
// time stamp), x the plant state N-1 samples old. One step: the plant state N-2 samples old
// is in F^(c+1)(y) under the actions applied since y's step (each any of its window: the
// cover of `applied = any`), and it is x'; its measurement arrives (y' = x', c' = 0) or is
// lost (c < K: y' = y, c' = c + 1). x is hidden and read by nothing: the specification holds
// on it, so every state the controller cannot rule out must satisfy it; the successors
// depend on what the controller knows only. A path of the c + 1 steps along which the plant
// has no successor under an input that may be applied makes the action unavailable.
bdd lossy_sensor_step(const ExpansionRequest& r, const Layout& l, const LossySensor& s,
                      const std::vector<std::size_t>& by_age) {
  const auto ca_min = static_cast<std::size_t>(s.delays.ca_min);
  const std::size_t window = static_cast<std::size_t>(s.delays.ca_max) + s.actuator_losses - ca_min + 1;
  auto code = [&](Copy copy, std::size_t k) { return code_of(l, {s.c, copy}, k); };
  bdd step = bddfalse;
  for (std::size_t c = 0; c <= s.losses; ++c) {
    // Step i (0..c) moves the plant from the state at y's time + i; the action applied then
    // was sent N-1+c-i+delay steps before now. Intermediate states alternate between x's
    // current copy and y's next copy (both free here), the last one is x'.
    const rules::PlantChain chain = rules::plant_chain(r, l, {s.y, Copy::current}, {s.x, Copy::next}, c + 1,
                                                       [&](std::size_t i) { return s.n - 1 + c - i + ca_min; }, window,
                                                       by_age, {s.x, Copy::current}, {s.y, Copy::next});
    const bdd arrived = slots_equal(l, {s.y, Copy::next}, {s.x, Copy::next}) & code(Copy::next, 0);
    bdd next = arrived;
    if (c < s.losses) next |= slots_equal(l, {s.y, Copy::next}, {s.y, Copy::current}) & code(Copy::next, c + 1);
    step |= code(Copy::current, c) & !chain.dead & chain.reached & next;
  }
  return step;
}

// How the controller tracks which sent action the actuator applies (applied = tracked, or acks),
// as an offset j: the action due first (w(N-1+ca_min)) is offset 0, j the one j steps older;
// offsets 0..W-1, W = ca_max - ca_min + L + 1, and D = ca_max - ca_min of them within the delays.
// After offset j the next step applies one of 0..min(j+1, D) (a newer action arrives, or none
// does and j+1 is within the delays: the newest-wins actuator never goes back to an older one)
// or j+1 <= W-1 (every action newer than it and at least ca_max old was lost: j+1-D of them in a
// row, at most L). Without losses (W-1 = D) that is 0..j+1 and the code k of slot h says "any of
// 0..k" (intervals). With losses the offsets the controller cannot rule out need not be an
// interval ({0..D} and D+2 after D+1), so the code is the set of offsets 1..W-1 possible (bit
// j-1), 0 always: behind a constant delay (D = 0) the set of hold lengths, the exact loss
// counter. Either way the codes are the subsets the knowledge game can hold.
struct OffsetTracking {
  bool sets = false;  // codes are sets of offsets (with losses), else intervals 0..k
  std::size_t offsets = 1;  // W
  std::size_t spread = 0;  // D

  std::size_t codes() const { return sets ? std::size_t{1} << (offsets - 1) : offsets; }
  std::vector<std::size_t> possible(std::size_t k) const {
    std::vector<std::size_t> out{0};
    for (std::size_t j = 1; j < offsets; ++j)
      if (sets ? ((k >> (j - 1)) & 1) != 0 : j <= k) out.push_back(j);
    return out;
  }
  std::vector<std::size_t> following(std::size_t j) const {
    std::vector<std::size_t> out;
    for (std::size_t next = 0; next <= std::min(j + 1, spread); ++next) out.push_back(next);
    if (j + 1 > spread && j + 1 < offsets) out.push_back(j + 1);
    return out;
  }
};

// Some offset explains what was observed (explains[j], over whatever it reads), and h' is the
// code of the offsets that may follow an explaining one: the knowledge game's subset step.
bdd next_code(const Layout& l, std::size_t h, const OffsetTracking& t, const std::vector<bdd>& explains) {
  auto code = [&](std::size_t k) { return code_of(l, {h, Copy::next}, k); };
  if (!t.sets) {  // the oldest explaining offset m decides: h' = min(m + 1, W - 1)
    bdd out = bddfalse, older_not = bddtrue;
    for (std::size_t m = t.offsets; m-- > 0;) {
      out |= explains[m] & older_not & code(std::min(m + 1, t.offsets - 1));
      older_not &= !explains[m];
    }
    return out;
  }
  // next_has[i]: h' holds offset i+1; a union of codes, so it reads h' whatever its encoding.
  // Offset o >= 1 may follow j when o <= min(j+1, D) or o = j+1: within the delays, some
  // explaining j >= o-1; beyond them, o-1 explaining.
  const std::size_t bits = t.offsets - 1;
  std::vector<bdd> next_has(bits, bddfalse);
  bdd next_valid = bddfalse, some = bddfalse;
  for (std::size_t k = 0; k < t.codes(); ++k) {
    next_valid |= code(k);
    for (std::size_t i = 0; i < bits; ++i)
      if ((k >> i) & 1) next_has[i] |= code(k);
  }
  for (const bdd& e : explains) some |= e;
  bdd out = some & next_valid, older = explains[bits];  // older: some explaining offset >= i
  for (std::size_t i = bits; i-- > 0;) {
    older |= explains[i];
    out &= bdd_biimp(next_has[i], i + 1 <= t.spread ? older : explains[i]);
  }
  return out;
}

// Lost measurements with the applied action tracked: as lossy_sensor_step, the c+1 plant steps
// from y now follow the offsets h allows at y's step and what may follow each along the path
// (h and v stay those of y's step while measurements are lost). When the measurement arrives
// (y' = x'), the offsets of the last step that explain it (with acks: whose action is the
// acknowledged v') give h'. The knowledge game of lost measurements and a tracked actuator.
bdd tracked_lossy_sensor_step(const ExpansionRequest& r, const Layout& l, const LossySensor& s,
                              const std::vector<std::size_t>& by_age, const OffsetTracking& t, std::size_t h,
                              std::optional<std::size_t> v) {
  const auto ca_min = static_cast<std::size_t>(s.delays.ca_min);
  const std::size_t first_due = s.n - 1 + ca_min;
  bdd kept = slots_equal(l, {s.y, Copy::next}, {s.y, Copy::current}) &
      slots_equal(l, {h, Copy::next}, {h, Copy::current});
  if (v) kept &= slots_equal(l, {*v, Copy::next}, {*v, Copy::current});
  const bdd arrives = slots_equal(l, {s.y, Copy::next}, {s.x, Copy::next});
  bdd step = bddfalse;
  for (std::size_t k = 0; k < t.codes(); ++k) {
    for (std::size_t c = 0; c <= s.losses; ++c) {
      const rules::TrackedChain chain = rules::tracked_chain(
          r, l, {s.y, Copy::current}, {s.x, Copy::next}, c + 1, [&](std::size_t i) { return s.n - 1 + c - i + ca_min; },
          t.possible(k), [&](std::size_t j) { return t.following(j); }, t.offsets, by_age, {s.x, Copy::current},
          {s.y, Copy::next});
      std::vector<bdd> explains;
      bdd reached = bddfalse;
      for (std::size_t j = 0; j < t.offsets; ++j) {
        reached |= chain.ends[j];
        explains.push_back(v ? chain.ends[j] & slots_equal(l, {*v, Copy::next}, {by_age[first_due + j], Copy::current})
                             : chain.ends[j]);
      }
      bdd next = arrives & code_of(l, {s.c, Copy::next}, 0) & next_code(l, h, t, explains);
      if (c < s.losses) next |= kept & code_of(l, {s.c, Copy::next}, c + 1) & reached;
      step |= code_of(l, {h, Copy::current}, k) & code_of(l, {s.c, Copy::current}, c) & !chain.dead & next;
    }
  }
  return step;
}

// The layout's tail, shared by both measurement uses: the order options, then the action
// and the sent actions w1..w(sent_count) (DESIGN.md 4.0; LayoutBuilder::actions). Below the
// states (the default) the plant step reads y with the oldest actions (y' ∈ F(y, wD)), so
// those sit next to y, and the predecessor's ∃a ∀y' (G → Z(y', a, w1..)) quantifies a last.
void add_order_and_actions(LayoutBuilder& b, const Options& o, std::size_t state_dimension, std::size_t sent_count) {
  const bool interleaved = interleaved_order(o, "information");
  if (interleaved) b.interleave("x", "u");
  if (const auto order = state_axis_order(o, "information", state_dimension); !order.empty()) b.axis_order("x", order);
  b.actions("U", "w", sent_count, interleaved);
}

// The slots and bounds of the freshest measurement's step with the actuator tracked.
struct FreshestSlots {
  std::size_t y, x, e, h;  // the measurement, the current state, its age, the tracked offsets
  std::size_t oldest, youngest, n;  // E, the least age a measurement arrives at, N
  std::size_t ca_min;
  std::optional<std::size_t> v;  // with acks: the input applied over the period before y was taken
};

// measurement = freshest with applied = tracked: the e+1 steps from y follow the actuator from
// the offsets h allows at y's step (as tracked_lossy_sensor_step). A measurement arriving j
// steps after y gives h' from the offsets of its last step that explain it, and the steps from
// it to x' start from those h' allows; none arriving keeps y and h. With acks the arriving packet
// also carries v', the input its last step applied: only the offsets applying it explain it.
bdd tracked_freshest_step(const ExpansionRequest& r, const Layout& l, const FreshestSlots& s,
                          const std::vector<std::size_t>& by_age, const OffsetTracking& t) {
  // Step i of the e+1 moves the state at y's time + i, under w(e - i + delay).
  auto sent_at = [&](std::size_t now, std::size_t offset) {
    return [now, offset, ca_min = s.ca_min](std::size_t i) { return now - i - offset + ca_min; };
  };
  auto chain = [&](SlotRef from, SlotRef to, std::size_t steps,
                   const std::function<std::size_t(std::size_t)>& first_sent, std::size_t k, SlotRef temp_a,
                   SlotRef temp_b) {
    return rules::tracked_chain(
        r, l, from, to, steps, first_sent, t.possible(k), [&](std::size_t j) { return t.following(j); }, t.offsets,
        by_age, temp_a, temp_b);
  };
  auto reached = [](const rules::TrackedChain& c) {
    bdd out = bddfalse;
    for (const bdd& end : c.ends) out |= end;
    return out;
  };
  bdd kept = slots_equal(l, {s.y, Copy::next}, {s.y, Copy::current}) &
      slots_equal(l, {s.h, Copy::next}, {s.h, Copy::current});
  if (s.v) kept &= slots_equal(l, {*s.v, Copy::next}, {*s.v, Copy::current});
  bdd step = bddfalse;
  for (std::size_t k = 0; k < t.codes(); ++k) {
    for (std::size_t now = 0; now <= s.oldest; ++now) {
      const rules::TrackedChain all = chain({s.y, Copy::current}, {s.x, Copy::next}, now + 1, sent_at(now, 0), k,
                                            {s.x, Copy::current}, {s.y, Copy::next});
      bdd next = bddfalse;
      if (now + 1 <= s.oldest) next |= kept & reached(all) & code_of(l, {s.e, Copy::next}, now + 1);
      for (std::size_t fresh_age = s.youngest; fresh_age <= std::min(now, s.n - 1); ++fresh_age) {
        const std::size_t j = now + 1 - fresh_age;  // the steps from y to the arriving measurement
        const rules::TrackedChain to_y = chain({s.y, Copy::current}, {s.y, Copy::next}, j, sent_at(now, 0), k,
                                               {s.x, Copy::current}, {s.x, Copy::next});
        std::vector<bdd> explains = to_y.ends;
        if (s.v) {
          const std::size_t last = sent_at(now, 0)(j - 1);  // the last step's offset 0
          for (std::size_t o = 0; o < t.offsets; ++o)
            explains[o] &= slots_equal(l, {*s.v, Copy::next}, {by_age[last + o], Copy::current});
        }
        const bdd h_next = next_code(l, s.h, t, explains);
        for (std::size_t k2 = 0; k2 < t.codes(); ++k2) {
          const bdd here = h_next & code_of(l, {s.h, Copy::next}, k2);
          if (here == bddfalse) continue;
          // From y' on, step i is step j + i of the whole run; the current copies of x and y are free.
          const bdd to_x = fresh_age == 0
              ? slots_equal(l, {s.y, Copy::next}, {s.x, Copy::next})
              : reached(chain({s.y, Copy::next}, {s.x, Copy::next}, fresh_age, sent_at(now, j), k2,
                              {s.x, Copy::current}, {s.y, Copy::current}));
          next |= here & to_x & code_of(l, {s.e, Copy::next}, fresh_age);
        }
      }
      step |= code_of(l, {s.h, Copy::current}, k) & code_of(l, {s.e, Copy::current}, now) & !all.dead & next;
    }
  }
  return step;
}

// Option measurement = freshest: the controller acts on the newest measurement it holds,
// whatever its age (docs/rules.md). State (y, e, x, w1..wS): y that measurement (x0 at the
// start, which it knows), e its age (0..E, E = N-1+K: with at most K lost in a row the newest
// is never older; observed from its time stamp), x the current plant state (hidden, read by
// no step: the specification holds on it), w the actions sent, S = E + M + L. One step:
// the plant goes e+1 steps from y, step i (at y's time + i) driven by any of the actions sent
// e-i+ca_min .. e-i+ca_max+L steps before now; a measurement of age e' in sc_min-1 ..
// min(e, N-1) arrives (y' the state after e+1-e' of those steps, e' its age) or none does
// (e+1 <= E: y' = y, e' = e+1); x' the state after all e+1. A path along which an input that
// may be applied has no successor makes the action unavailable.
NcsModel expand_freshest(const ExpansionRequest& r, std::size_t sensor_losses, std::size_t actuator_losses,
                         const std::optional<OffsetTracking>& tracking, bool acks, const Options& o, Context& context) {
  const DelayBounds& d = r.delays;
  const auto n = static_cast<std::size_t>(d.sc_max);
  const auto youngest = static_cast<std::size_t>(d.sc_min) - 1;  // the least age a measurement arrives at
  const std::size_t oldest = n - 1 + sensor_losses;  // E
  const auto ca_min = static_cast<std::size_t>(d.ca_min);
  const std::size_t window = static_cast<std::size_t>(d.ca_max) + actuator_losses - ca_min + 1;
  const std::size_t sent_count = oldest + static_cast<std::size_t>(d.ca_max) + actuator_losses;
  if (sent_count > 64) throw Error(fmt::format("rule 'information': {} sent actions are too many", sent_count));
  const Layout& pl = *r.plant.layout;
  const std::size_t px = pl.slot_index("x"), pu = pl.slot_index("u");
  LayoutBuilder b;
  b.grid("X", pl.slot(px).grid).grid("U", pl.slot(pu).grid).grid("E", Grid::discrete(oldest + 1));
  if (tracking) b.grid("H", Grid::discrete(tracking->codes()));
  b.slot("y", "X", {"x", true});
  b.slot("x", "X", {"x", true});
  b.slot("e", "E", {"e", true});
  if (tracking) b.slot("h", "H", {"h", true});
  if (acks) b.slot("v", "U", {"u", true});
  add_order_and_actions(b, o, pl.slot(px).grid.dimension(), sent_count);
  NcsModel m;
  m.layout = b.build(context);
  const Layout& l = *m.layout;
  const std::size_t y = l.slot_index("y"), x = l.slot_index("x"), e = l.slot_index("e"), a = l.slot_index("a");
  std::vector<std::size_t> w;
  for (std::size_t i = 1; i <= sent_count; ++i) w.push_back(l.slot_index("w" + std::to_string(i)));
  // h: the offsets the applied action may have at y's step (applied = tracked), all to start.
  const std::optional<std::size_t> h = tracking ? std::optional<std::size_t>(l.slot_index("h")) : std::nullopt;
  const std::optional<std::size_t> v = acks ? std::optional<std::size_t>(l.slot_index("v")) : std::nullopt;
  m.state = {y, x, e};
  for (const auto& slot : {h, v}) {
    if (slot) m.state.push_back(*slot);
  }
  m.state.insert(m.state.end(), w.begin(), w.end());
  m.input = a;
  m.fresh = {y, x, e};
  for (const auto& slot : {h, v}) {
    if (slot) m.fresh.push_back(*slot);
  }
  m.shift = sent_shift(a, w);
  m.plant_state = x;
  m.closed = true;
  const InitialValue sent_before = r.initial_input ? InitialValue{InitialValue::Kind::initial_input, {}}
                                                   : InitialValue{InitialValue::Kind::any, {}};
  m.slots = {{y,
              SlotRole::plant_state,
              static_cast<int>(youngest),
              std::nullopt,
              Channel::none,
              {InitialValue::Kind::plant_state, {}}},
             {x, SlotRole::plant_state, 0, std::nullopt, Channel::none, {InitialValue::Kind::plant_state, {}}},
             {e, SlotRole::memory, 0, std::nullopt, Channel::sensor, {InitialValue::Kind::code, {0}}}};
  if (h) {
    m.slots.push_back({*h,
                       SlotRole::memory,
                       0,
                       std::nullopt,
                       Channel::none,
                       {InitialValue::Kind::code, {static_cast<std::uint64_t>(tracking->codes() - 1)}}});
  }
  // v: the input applied before y was taken (u0 for x0), from y's packet.
  if (v) m.slots.push_back({*v, SlotRole::held_input, 1, std::nullopt, Channel::none, sent_before});
  for (std::size_t i = 0; i < sent_count; ++i)
    m.slots.push_back({w[i], SlotRole::sent_action, static_cast<int>(i + 1), std::nullopt, Channel::none, sent_before});
  ExecutionSemantics ex;
  ex.measurement = ExecutionSemantics::MeasurementUse::freshest;
  ex.sensor_losses = static_cast<int>(sensor_losses);
  ex.actuator_losses = static_cast<int>(actuator_losses);
  ex.observations = {{Observation::Kind::measurement, y, 0}, {Observation::Kind::measurement_age, e, 0}};
  for (std::size_t i = 0; i < sent_count; ++i)
    ex.observations.push_back({Observation::Kind::sent_action, w[i], int(i + 1)});
  // With the freshest measurement the acknowledgement is the one its packet carries (any age up
  // to E; the age here bounds how far back the remote controller keeps them).
  ex.acknowledgements = acks;
  if (v) ex.observations.push_back({Observation::Kind::applied_action, *v, static_cast<int>(oldest + 1)});
  m.execution = ex;
  const bdd states = r.plant.states.function();
  m.valid_parts = {Set(m.layout, m.state_space(),
                       transfer(states, pl, l, {{{px, Copy::current}, {y, Copy::current}}}) &
                           transfer(states, pl, l, {{{px, Copy::current}, {x, Copy::current}}}))
                       .function()};
  auto age = [&](Copy copy, std::size_t k) { return code_of(l, {e, copy}, k); };
  const std::vector<std::size_t> by_age = actions_by_age(a, w);
  if (tracking) {
    m.step =
        step_relation(m, tracked_freshest_step(r, l, {y, x, e, *h, oldest, youngest, n, ca_min, v}, by_age, *tracking));
    return m;
  }
  bdd g = bddfalse;
  for (std::size_t now = 0; now <= oldest; ++now) {  // the current age e
    // Step i of the e+1 moves the state at y's time + i, under w(now - i + delay).
    auto sent_at = [&, now](std::size_t offset) {
      return [now, offset, ca_min](std::size_t i) { return now - i - offset + ca_min; };
    };
    const rules::PlantChain all = rules::plant_chain(r, l, {y, Copy::current}, {x, Copy::next}, now + 1, sent_at(0),
                                                     window, by_age, {x, Copy::current}, {y, Copy::next});
    bdd next = bddfalse;
    if (now + 1 <= oldest)
      next |= slots_equal(l, {y, Copy::next}, {y, Copy::current}) & all.reached & age(Copy::next, now + 1);
    for (std::size_t fresh_age = youngest; fresh_age <= std::min(now, n - 1); ++fresh_age) {
      const std::size_t j = now + 1 - fresh_age;  // the steps from y to the arriving measurement
      const rules::PlantChain to_y = rules::plant_chain(r, l, {y, Copy::current}, {y, Copy::next}, j, sent_at(0),
                                                        window, by_age, {x, Copy::current}, {x, Copy::next});
      // From y' on, step i is step j + i of the whole run; the current copies of x and y are free.
      const rules::PlantChain to_x = rules::plant_chain(r, l, {y, Copy::next}, {x, Copy::next}, fresh_age, sent_at(j),
                                                        window, by_age, {x, Copy::current}, {y, Copy::current});
      next |= to_y.reached & to_x.reached & age(Copy::next, fresh_age);
    }
    g |= age(Copy::current, now) & !all.dead & next;
  }
  m.step = step_relation(m, g);
  return m;
}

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
             "never goes back to an older action: exact for the delays, about twice the synthesis time; with "
             "losses h is the set of ages it may have, behind a constant delay the hold lengths: exact for the "
             "losses too)",
             false,
             {"tracked", "any"}},
            {"sc_losses", OptionType::integer, std::int64_t{0},
             "the most consecutive lost measurements K: the controller acts on the newest measurement at least "
             "N-1 old it holds, up to K older, and every plant state it cannot rule out must meet the specification",
             false},
            {"measurement",
             OptionType::text,
             std::string("fixed_age"),
             "which measurement the controller acts on: fixed_age (the newest at least N-1 old: it has surely "
             "arrived, the specification holds on the state N-1 old) or freshest (the newest it holds, of any age: "
             "the specification holds on every current state it cannot rule out)",
             false,
             {"fixed_age", "freshest"}},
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
    // Without losses h is the oldest offset the applied action may have; with losses the set of
    // offsets 1..W-1 it may have (one bit each; 0, the newest due action, is always possible),
    // behind a constant delay the hold lengths (OffsetTracking).
    const OffsetTracking tracking{tracked && losses > 0, window, static_cast<std::size_t>(d.ca_max - d.ca_min)};
    const std::size_t h_codes = tracking.codes();
    const std::int64_t sc_losses = o.integer("sc_losses");
    if (sc_losses < 0 || sc_losses > 8)
      throw Error(fmt::format("rule 'information': option sc_losses must be between 0 and 8, not {}", sc_losses));
    // Lost measurements: the newest measurement y at least N-1 old may be K older, so the
    // controller keeps K more sent actions (those that drove the plant since y).
    const auto sensor_losses = static_cast<std::size_t>(sc_losses);
    if (o.text("measurement") == "freshest") {
      return expand_freshest(r, sensor_losses, losses, tracked ? std::optional<OffsetTracking>(tracking) : std::nullopt,
                             acks, o, context);
    }
    const std::size_t sent_count = depth + sensor_losses;
    if (sent_count > 64) {
      throw Error(fmt::format("rule 'information': N-1+M+L+K = {} sent actions are too many", sent_count));
    }
    const Layout& pl = *r.plant.layout;
    const std::size_t px = pl.slot_index("x"), pu = pl.slot_index("u");

    // The layout: y, then the phase, then the action and the sent actions below the
    // states (DESIGN.md 4.0); next copies interleaved with the current ones.
    LayoutBuilder b;
    b.grid("X", pl.slot(px).grid).grid("U", pl.slot(pu).grid);
    if (n > 1) b.grid("P", Grid::discrete(n));
    if (sensor_losses > 0) b.grid("C", Grid::discrete(sensor_losses + 1));
    if (tracked) b.grid("H", Grid::discrete(h_codes));
    b.slot("y", "X", {"x", true});
    if (sensor_losses > 0) b.slot("x", "X", {"x", true});
    if (n > 1) b.slot("p", "P", {"p", true});
    if (sensor_losses > 0) b.slot("c", "C", {"c", true});
    if (tracked) b.slot("h", "H", {"h", true});
    if (acks) b.slot("v", "U", {"u", true});
    add_order_and_actions(b, o, pl.slot(px).grid.dimension(), sent_count);
    NcsModel m;
    m.layout = b.build(context);
    const Layout& l = *m.layout;
    const std::size_t y = l.slot_index("y"), a = l.slot_index("a");
    const std::optional<std::size_t> p = n > 1 ? std::optional<std::size_t>(l.slot_index("p")) : std::nullopt;
    const std::size_t h_slot = tracked ? l.slot_index("h") : 0;  // meaningful when tracked
    const std::size_t v_slot = acks ? l.slot_index("v") : 0;  // meaningful with acks
    // With lost measurements: x, the plant state N-1 samples old (hidden: the measurement may be
    // lost), and c, how many samples older than that y is (the age of the packet it came in).
    const std::size_t x_slot = sensor_losses > 0 ? l.slot_index("x") : y;
    const std::size_t c_slot = sensor_losses > 0 ? l.slot_index("c") : 0;
    std::vector<std::size_t> w;
    for (std::size_t i = 1; i <= sent_count; ++i) w.push_back(l.slot_index("w" + std::to_string(i)));

    m.state = {y};
    if (sensor_losses > 0) m.state.push_back(x_slot);
    if (p) m.state.push_back(*p);
    if (sensor_losses > 0) m.state.push_back(c_slot);
    if (tracked) m.state.push_back(h_slot);
    if (acks) m.state.push_back(v_slot);
    m.state.insert(m.state.end(), w.begin(), w.end());
    m.input = a;
    m.fresh = {y};
    if (sensor_losses > 0) m.fresh.push_back(x_slot);
    if (p) m.fresh.push_back(*p);
    if (sensor_losses > 0) m.fresh.push_back(c_slot);
    if (tracked) m.fresh.push_back(h_slot);
    if (acks) m.fresh.push_back(v_slot);
    m.shift = sent_shift(a, w);
    const std::vector<std::size_t> by_age = actions_by_age(a, w);
    m.plant_state = x_slot;  // the specification holds on the plant's trajectory, N-1 samples late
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
    if (sensor_losses > 0) {
      m.slots.push_back({x_slot,
                         SlotRole::plant_state,
                         static_cast<int>(n - 1),
                         std::nullopt,
                         Channel::none,
                         {InitialValue::Kind::plant_state, {}}});
      m.slots.push_back(
          {c_slot, SlotRole::loss_counter, 0, std::nullopt, Channel::sensor, {InitialValue::Kind::code, {0}}});
    }
    if (p) m.slots.push_back({*p, SlotRole::memory, 0, std::nullopt, Channel::none, {InitialValue::Kind::code, {0}}});
    if (tracked) {
      m.slots.push_back({h_slot,
                         SlotRole::memory,
                         0,
                         std::nullopt,
                         Channel::none,
                         {InitialValue::Kind::code, {static_cast<std::uint64_t>(h_codes - 1)}}});
    }
    // v: the input applied before y was measured (u0 before the first step), from the packet.
    if (acks)
      m.slots.push_back({v_slot, SlotRole::held_input, static_cast<int>(n), std::nullopt, Channel::none, sent_before});
    for (std::size_t i = 0; i < sent_count; ++i) {
      m.slots.push_back(
          {w[i], SlotRole::sent_action, static_cast<int>(i + 1), std::nullopt, Channel::none, sent_before});
    }
    // The closed loop: the controller sees the measurement N-1 samples old and what it sent;
    // the phase follows from the step count (tracked, never ambiguous).
    ExecutionSemantics e;
    e.measurement = ExecutionSemantics::MeasurementUse::fixed_age;
    e.actuator_losses = static_cast<int>(losses);
    e.sensor_losses = static_cast<int>(sensor_losses);
    e.acknowledgements = acks;
    // Packets of both channels carry no more than what the fixed age needs: the simulator's
    // network draws sensor delays up to sc_max - 1 and actuator delays within ca_min..ca_max.
    e.observations = {{Observation::Kind::measurement, y, static_cast<int>(n - 1)}};
    // With losses, the age of the newest measurement at least N-1 old, as the code age - (N-1).
    if (sensor_losses > 0)
      e.observations.push_back({Observation::Kind::measurement_age, c_slot, static_cast<int>(n - 1)});
    for (std::size_t i = 0; i < sent_count; ++i)
      e.observations.push_back({Observation::Kind::sent_action, w[i], int(i + 1)});
    // The packet of y (taken N-1 steps ago) acknowledges the input applied from N steps ago on.
    if (acks) e.observations.push_back({Observation::Kind::applied_action, v_slot, static_cast<int>(n)});
    m.execution = e;

    // C: y is a plant state, every slot a valid code.
    const bdd y_state = transfer(r.plant.states.function(), pl, l, {{{px, Copy::current}, {y, Copy::current}}});
    bdd valid = y_state;
    if (sensor_losses > 0)
      valid &= transfer(r.plant.states.function(), pl, l, {{{px, Copy::current}, {x_slot, Copy::current}}});
    m.valid_parts = {Set(m.layout, m.state_space(), valid).function()};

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
                                   {{pu, Copy::current}, {by_age[i], Copy::current}},
                                   {{px, Copy::next}, {y, Copy::next}}}));
      moves.push_back(bdd_exist(branches.back(), y_next_cube));
    }
    std::vector<bdd> applied_is;  // with acks, per offset j: the acknowledged v' = w(first_due + j)
    if (acks) {
      for (std::size_t j = 0; j < window; ++j)
        applied_is.push_back(slots_equal(l, {v_slot, Copy::next}, {by_age[first_due + j], Copy::current}));
    }
    bdd plant_step = bddfalse;
    const LossySensor sensor{y, x_slot, c_slot, sensor_losses, n, d, losses};
    if (sensor_losses > 0 && tracked) {
      plant_step = tracked_lossy_sensor_step(r, l, sensor, by_age, tracking, h_slot,
                                             acks ? std::optional<std::size_t>(v_slot) : std::nullopt);
    } else if (sensor_losses > 0) {
      plant_step = lossy_sensor_step(r, l, sensor, by_age);
    } else if (!tracked) {
      bdd every_branch_moves = bddtrue;
      for (std::size_t j = 0; j < window; ++j) {
        plant_step |= branches[j];
        if (window > 1) every_branch_moves &= moves[j];
      }
      plant_step &= every_branch_moves;
    } else {
      // h = k: the applied action is one of the offsets k allows. Every one of them must move
      // the plant; the observed y' (with acks: the acknowledged v' that moved it) tells which
      // explain it, and h' follows from those (next_code). Exact for the delays and the losses.
      for (std::size_t k = 0; k < h_codes; ++k) {
        bdd all_move = bddtrue;
        std::vector<bdd> explains(window, bddfalse);
        for (std::size_t j : tracking.possible(k)) {
          all_move &= moves[j];
          explains[j] = acks ? applied_is[j] & branches[j] : branches[j];
        }
        plant_step |= code_of(l, {h_slot, Copy::current}, k) & all_move & next_code(l, h_slot, tracking, explains);
      }
    }
    bdd g = plant_step;
    if (p) {
      const auto last = static_cast<std::uint64_t>(n - 1);
      auto phase = [&](Copy c, std::uint64_t k) { return code_of(l, {*p, c}, k); };
      const bdd measuring = phase(Copy::current, last);
      bdd advance = measuring & phase(Copy::next, last);
      for (std::uint64_t k = 0; k < last; ++k) advance |= phase(Copy::current, k) & phase(Copy::next, k + 1);
      bdd hold = slots_equal(l, {y, Copy::next}, {y, Copy::current});
      if (tracked) hold &= slots_equal(l, {h_slot, Copy::next}, {h_slot, Copy::current});
      if (acks) hold &= slots_equal(l, {v_slot, Copy::next}, {v_slot, Copy::current});
      if (sensor_losses > 0) {
        // x is y during the warm-up (both x0): x' = y keeps x read by no step.
        hold &= slots_equal(l, {x_slot, Copy::next}, {y, Copy::current}) &
            slots_equal(l, {c_slot, Copy::next}, {c_slot, Copy::current});
      }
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
