#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/ncs_builder.hpp>
#include <sense/plant_graph.hpp>
#include <sense/transfer.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>

namespace sense {

OptionSpec order_option() {
  return {"order",
          OptionType::text,
          std::string("inputs-below"),
          "BDD variable order: inputs-below (all inputs below all states, the oldest sent action first) or "
          "interleaved (each input axis after "
          "the state axis of the same index: much faster synthesis when input i drives state axis i, as for the "
          "robots; slower construction otherwise)",
          false,
          {"inputs-below", "interleaved"}};
}

bool interleaved_order(const Options& options, const char* rule) {
  const std::string& order = options.text("order");
  if (order != "interleaved" && order != "inputs-below") {
    throw Error(fmt::format("rule '{}': option order must be \"interleaved\" or \"inputs-below\"", rule));
  }
  return order == "interleaved";
}

OptionSpec axis_order_option() {
  return {"axis_order", OptionType::text, std::string(""),
          "BDD variable order of the state axes, a permutation such as 0,2,1,3 (default: 0, 1, ...); with "
          "order = interleaved each input axis follows its state axis. Axes that sets compare (two robots' x axes "
          "in a collision set) are best adjacent",
          false};
}

std::vector<std::size_t> state_axis_order(const Options& options, const char* rule, std::size_t dimension) {
  const std::string& text = options.text("axis_order");
  if (text.empty()) return {};
  std::vector<std::size_t> out;
  std::size_t at = 0;
  while (at <= text.size()) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const std::string part = text.substr(at, comma - at);
    char* end = nullptr;
    const unsigned long v = std::strtoul(part.c_str(), &end, 10);
    if (part.empty() || *end != '\0') {
      throw Error(fmt::format("rule '{}': option axis_order '{}' is not a list of axis numbers", rule, text));
    }
    out.push_back(v);
    at = comma + 1;
  }
  std::vector<std::size_t> sorted = out;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (sorted[i] != i || sorted.size() != dimension) {
      throw Error(fmt::format("rule '{}': option axis_order '{}' is not a permutation of the {} state axes 0..{}", rule,
                              text, dimension, dimension - 1));
    }
  }
  return out;
}

void require_actuator_delay(const DelayBounds& delays, const char* rule) {
  if (delays.ca_min < 1) {
    throw Error(
        fmt::format("rule '{}' needs actuator delays of at least 1 (its model holds the applied action in a "
                    "slot); rule 'information' models --ca 0, an action applied in the period it is sent",
                    rule));
  }
}

NcsModel ncs_skeleton(const PlantModel& plant, const NcsLayoutSpec& spec, Context& context) {
  const std::size_t n = spec.state_slots, m = spec.input_slots;
  if (n < 1 || m < 1) throw Error("an NCS model needs at least one state slot and one input slot");
  const Grid& xg = plant.layout->slot(plant.layout->slot_index("x")).grid;
  const Grid& ug = plant.layout->slot(plant.layout->slot_index("u")).grid;
  // Refuse a layout beyond BuDDy's variable limit before building anything.
  auto bits_of = [](std::uint64_t values) { return values > 1 ? Grid::discrete(values).total_bits() : 0; };
  const double variables = 2.0 * static_cast<double>(n) * xg.total_bits() + 2.0 * static_cast<double>(n) +
      (2.0 * static_cast<double>(m) + 1) * ug.total_bits() +
      2.0 * static_cast<double>(n) * bits_of(spec.sc_delay_values) +
      2.0 * static_cast<double>(m) * bits_of(spec.ca_delay_values);
  if (variables > 0x1FFFFF - static_cast<double>(context.variable_count())) {
    throw Error(fmt::format("{} state slots and {} input slots need about {:.0f} BDD variables; BuDDy supports {}", n,
                            m, variables, 0x1FFFFF),
                ErrorCategory::resource);
  }
  LayoutBuilder b;
  b.grid("X", xg).grid("U", ug).grid("Q", Grid::discrete(2));
  if (spec.sc_delay_values > 1) b.grid("DSC", Grid::discrete(spec.sc_delay_values));
  if (spec.ca_delay_values > 1) b.grid("DCA", Grid::discrete(spec.ca_delay_values));
  for (std::size_t i = 1; i <= n; ++i) b.slot("x" + std::to_string(i), "X", {"x", true});
  for (std::size_t i = spec.flag_current_state ? 1 : 2; i <= n; ++i) b.slot("q" + std::to_string(i), "Q", {"q", true});
  if (spec.sc_delay_values > 1) {
    for (std::size_t i = 1; i <= n; ++i) b.slot("dsc" + std::to_string(i), "DSC", {"dsc", true});
  }
  if (spec.ca_delay_values > 1) {
    for (std::size_t i = 1; i <= m; ++i) b.slot("dca" + std::to_string(i), "DCA", {"dca", true});
  }
  if (spec.interleave_inputs) b.interleave("x", "u");
  if (!spec.state_axis_order.empty()) b.axis_order("x", spec.state_axis_order);
  // Inputs below the states: uM, the applied one, which G reads with x1, first (prolonged's
  // Vehi reach at (2,2) 4.1 s → 0.9 s against the inputs' bits interleaved).
  b.actions("U", "u", m, spec.interleave_inputs);

  NcsModel model;
  model.layout = b.build(context);
  const Layout& l = *model.layout;
  auto idx = [&](const std::string& name) { return l.slot_index(name); };
  std::vector<std::size_t> x, q, u, dsc, dca;
  for (std::size_t i = 1; i <= n; ++i) x.push_back(idx("x" + std::to_string(i)));
  for (std::size_t i = spec.flag_current_state ? 1 : 2; i <= n; ++i) q.push_back(idx("q" + std::to_string(i)));
  for (std::size_t i = 1; i <= m; ++i) u.push_back(idx("u" + std::to_string(i)));
  if (spec.sc_delay_values > 1) {
    for (std::size_t i = 1; i <= n; ++i) dsc.push_back(idx("dsc" + std::to_string(i)));
  }
  if (spec.ca_delay_values > 1) {
    for (std::size_t i = 1; i <= m; ++i) dca.push_back(idx("dca" + std::to_string(i)));
  }
  model.input = idx("a");
  model.plant_state = x[0];
  // The state's order (files, exports, generated interfaces): every slot as declared, the sent
  // actions u1..uM last, whatever their place among the BDD variables.
  for (std::size_t s = 0; s < l.slots().size(); ++s) {
    if (s != model.input && std::find(u.begin(), u.end(), s) == u.end()) model.state.push_back(s);
  }
  model.state.insert(model.state.end(), u.begin(), u.end());
  // The roles: x_i the plant state i-1 samples ago (x1 starts at x0, the older ones wait for
  // a packet in cell 0), q_i its flag (set at the start), u_i the action sent i steps ago
  // (u0 at the start), the delay codes at their maximum at the start.
  const std::size_t first_flagged = spec.flag_current_state ? 0 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const InitialValue init = i == 0
        ? InitialValue{InitialValue::Kind::plant_state, {}}
        : InitialValue{InitialValue::Kind::code, std::vector<std::uint64_t>(xg.dimension(), 0)};
    model.slots.push_back({x[i], SlotRole::plant_state, static_cast<int>(i), std::nullopt, Channel::none, init});
    if (i >= first_flagged) {
      model.slots.push_back({q[i - first_flagged],
                             SlotRole::packet_flag,
                             0,
                             x[i],
                             Channel::none,
                             {InitialValue::Kind::code, {i == 0 ? 0u : 1u}}});
    }
  }
  for (std::size_t i = 0; i < m; ++i) {
    model.slots.push_back({u[i],
                           SlotRole::sent_action,
                           static_cast<int>(i + 1),
                           std::nullopt,
                           Channel::none,
                           {InitialValue::Kind::initial_input, {}}});
  }
  for (std::size_t s : dsc) {
    model.slots.push_back({s,
                           SlotRole::delay_code,
                           0,
                           std::nullopt,
                           Channel::sensor,
                           {InitialValue::Kind::code, {spec.sc_delay_values - 1}}});
  }
  for (std::size_t s : dca) {
    model.slots.push_back({s,
                           SlotRole::delay_code,
                           0,
                           std::nullopt,
                           Channel::actuator,
                           {InitialValue::Kind::code, {spec.ca_delay_values - 1}}});
  }
  // Fresh: the new plant state, the first flag (a new state is never q), the new delays.
  model.fresh.push_back(x[0]);
  if (!q.empty()) model.fresh.push_back(q[0]);
  if (!dsc.empty()) model.fresh.push_back(dsc[0]);
  if (!dca.empty()) model.fresh.push_back(dca[0]);
  // Shifted: x(i+1)' := xi, the flags and delays likewise, u1' := a, u(i+1)' := ui.
  for (std::size_t i = 0; i + 1 < n; ++i) model.shift.emplace_back(x[i], x[i + 1]);
  for (std::size_t k = 0; k + 1 < q.size(); ++k) model.shift.emplace_back(q[k], q[k + 1]);
  for (std::size_t i = 0; i + 1 < dsc.size(); ++i) model.shift.emplace_back(dsc[i], dsc[i + 1]);
  for (std::size_t i = 0; i + 1 < dca.size(); ++i) model.shift.emplace_back(dca[i], dca[i + 1]);
  model.shift.emplace_back(model.input, u[0]);
  for (std::size_t i = 0; i + 1 < m; ++i) model.shift.emplace_back(u[i], u[i + 1]);
  model.step = bddtrue;
  return model;
}

void prolonged_execution(NcsModel& m) {
  ExecutionSemantics e;
  e.measurement = ExecutionSemantics::MeasurementUse::fixed_age;
  const std::vector<std::size_t> x = m.plant_slots(), u = m.action_slots();
  e.observations.push_back({Observation::Kind::measurement, x.back(), static_cast<int>(x.size()) - 1});
  for (std::size_t i = 0; i < u.size(); ++i)
    e.observations.push_back({Observation::Kind::sent_action, u[i], static_cast<int>(i + 1)});
  m.execution = e;
}

std::vector<std::size_t> flag_slots(const NcsModel& m) {
  std::vector<std::size_t> out;
  for (std::size_t x : m.plant_slots()) {
    if (const auto f = m.flag_of(x)) out.push_back(*f);
  }
  return out;
}

bdd plant_step(const NcsModel& m, const PlantModel& plant, std::size_t u) {
  const std::size_t x1 = m.plant_slots().at(0);
  const Layout& pl = *plant.layout;
  const std::size_t x = pl.slot_index("x"), pu = pl.slot_index("u");
  // The renamed copy and the step relation built on it need about as many
  // nodes each as F: have them free before starting (Context::reserve_nodes).
  Context::get().reserve_nodes(2 * plant.transitions.nodes() + (std::size_t{1} << 16));
  return transfer(plant.transitions.function(), pl, *m.layout,
                  {{{x, Copy::current}, {x1, Copy::current}},
                   {{pu, Copy::current}, {u, Copy::current}},
                   {{x, Copy::next}, {x1, Copy::next}}});
}

bdd step_relation(const NcsModel& m, const bdd& g) {
  Space fresh_part{{m.input, Copy::current}};
  for (std::size_t f : m.fresh) fresh_part.push_back({f, Copy::next});
  return g & m.layout->valid(fresh_part);
}

void count_by_chains(NcsModel& m, const PlantModel& plant, bool frozen_action, const Count& state_factor,
                     const Count& fresh_factor) {
  const auto start = std::chrono::steady_clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const auto graph = plant_graph(plant);
  if (!graph) return;
  log::detail(fmt::format("count: plant graph ({}) in {:.3f} s", graph->terms ? "boxes" : "edges", seconds()));
  const std::size_t n = m.plant_slots().size(), inputs_m = m.action_slots().size();
  const Count nu = Count(m.layout->slot(m.input).grid.points());
  const auto sums = graph->chain_sums(n - 1);  // [k]: Σ A^k deg, Σ A^k s
  if (!sums) return;
  Count power = 1;
  for (std::size_t i = 1; i < inputs_m; ++i) power *= nu;
  Count transitions = 0, states = 0;
  for (std::size_t k = 1; k <= n; ++k) {
    const Count actions = (k == n || !frozen_action) ? nu : Count(1);
    transitions += actions * (*sums)[k - 1].first;
    states += (*sums)[k - 1].second;
  }
  m.transition_count = power * transitions * state_factor * fresh_factor;
  m.state_count = power * nu * states * state_factor;
  log::detail(fmt::format("count: chain sums done at {:.3f} s", seconds()));
}

bdd chain_link(const NcsModel& m, const PlantModel& plant, std::size_t i) {
  const Layout& pl = *plant.layout;
  const std::size_t x = pl.slot_index("x"), pu = pl.slot_index("u");
  if (!plant.projection) {
    plant.projection =
        std::make_shared<const bdd>(bdd_exist(plant.transitions.function(), pl.cube({{pu, Copy::current}})));
  }
  const bdd& projected = *plant.projection;
  const std::vector<std::size_t> xs = m.plant_slots();
  // x (older) -> x_{i+1}, x' (newer) -> x_i: the relative order (x' above x, x_i above x_{i+1}) is kept.
  return transfer(projected, pl, *m.layout,
                  {{{x, Copy::current}, {xs.at(i + 1), Copy::current}}, {{x, Copy::next}, {xs.at(i), Copy::current}}});
}

bdd in_state_set(const NcsModel& m, const PlantModel& plant) {
  const std::size_t x = plant.layout->slot_index("x");
  return transfer(plant.states.function(), *plant.layout, *m.layout,
                  {{{x, Copy::current}, {m.plant_slots().at(0), Copy::current}}});
}

std::vector<bdd> chain_valid_parts(const NcsModel& m, const PlantModel& plant) {
  // Flags of x2..xN: a flagged slot holds cell 0, and the flags form a suffix (a slot waits
  // only if every older one does).
  const std::vector<std::size_t> xs = m.plant_slots();
  bdd flags_part = in_state_set(m, plant);
  for (std::size_t i = xs.size(); i-- > 1;) {
    const auto q = m.flag_of(xs[i]);
    if (!q) continue;
    const bdd waits = bdd_ithvar(m.layout->slot(*q).domains[0].current[0]);
    flags_part &= waits >> cell_zero(m, {xs[i], Copy::current});
    if (i + 1 < xs.size()) {
      if (const auto older = m.flag_of(xs[i + 1]))
        flags_part &= waits >> bdd_ithvar(m.layout->slot(*older).domains[0].current[0]);
    }
  }
  std::vector<bdd> parts{Set(m.layout, m.state_space(), flags_part).function()};
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    const auto q = m.flag_of(xs[i + 1]);
    const bdd waits = q ? bdd_ithvar(m.layout->slot(*q).domains[0].current[0]) : bddfalse;
    parts.push_back((!waits) >> chain_link(m, plant, i));
  }
  return parts;
}

bdd flag(const NcsModel& m, std::size_t k) {
  return bdd_ithvar(m.layout->slot(flag_slots(m).at(k)).domains[0].current[0]);
}

bdd cell_zero(const NcsModel& m, SlotRef x) {
  const std::vector<std::uint64_t> zero(m.layout->slot(x.slot).domains.size(), 0);
  return m.layout->point(x, zero);
}

}  // namespace sense
