#include <sense/error.hpp>
#include <sense/layout.hpp>
#include <sense/ncs_structure.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <array>

namespace sense {
namespace {

using nlohmann::json;

// Names as files write them; the one place that maps them (no stage compares names).
template <class E, std::size_t N>
struct Names {
  std::array<std::pair<E, std::string_view>, N> entries;
  std::string_view name(E e) const {
    for (const auto& [v, n] : entries) {
      if (v == e) return n;
    }
    return "unknown";
  }
  E value(std::string_view n, std::string_view what) const {
    for (const auto& [v, name] : entries) {
      if (name == n) return v;
    }
    std::string known;
    for (const auto& [v, name] : entries) known += (known.empty() ? "" : ", ") + std::string(name);
    throw Error(fmt::format("unknown {} '{}' (known: {})", what, n, known));
  }
};

constexpr Names<SlotRole, 8> role_names{{{{SlotRole::plant_state, "plant_state"},
                                          {SlotRole::packet_flag, "packet_flag"},
                                          {SlotRole::sent_action, "sent_action"},
                                          {SlotRole::delay_code, "delay_code"},
                                          {SlotRole::loss_counter, "loss_counter"},
                                          {SlotRole::held_input, "held_input"},
                                          {SlotRole::memory, "memory"},
                                          {SlotRole::other, "other"}}}};
constexpr Names<Channel, 3> channel_names{
    {{{Channel::none, "none"}, {Channel::sensor, "sensor"}, {Channel::actuator, "actuator"}}}};
constexpr Names<InitialValue::Kind, 4> initial_names{{{{InitialValue::Kind::plant_state, "x0"},
                                                       {InitialValue::Kind::initial_input, "u0"},
                                                       {InitialValue::Kind::code, "code"},
                                                       {InitialValue::Kind::any, "any"}}}};
constexpr Names<Observation::Kind, 4> observation_names{{{{Observation::Kind::measurement, "measurement"},
                                                          {Observation::Kind::measurement_age, "measurement_age"},
                                                          {Observation::Kind::sent_action, "sent_action"},
                                                          {Observation::Kind::applied_action, "applied_action"}}}};
constexpr Names<ExecutionSemantics::MeasurementUse, 2> use_names{
    {{{ExecutionSemantics::MeasurementUse::fixed_age, "fixed_age"},
      {ExecutionSemantics::MeasurementUse::freshest, "freshest"}}}};

bool contains(const std::vector<std::size_t>& v, std::size_t x) { return std::find(v.begin(), v.end(), x) != v.end(); }

std::size_t slot_named(const Layout& layout, const json& name) {
  if (!name.is_string()) throw Error("a slot name is not a string");
  const auto slot = layout.find_slot(name.get<std::string>());
  if (!slot) throw Error(fmt::format("it names slot '{}', which the layout does not have", name.get<std::string>()));
  return *slot;
}

std::vector<std::size_t> slots_named(const Layout& layout, const json& names) {
  std::vector<std::size_t> out;
  for (const json& n : names) out.push_back(slot_named(layout, n));
  return out;
}

// The slot lists of files written before the typed structure (all from rules of the prolonged
// family): x1..xN, their flags, u1..uM, the delay codes; their closed loop is the prolonged one.
void read_slot_lists(NcsStructure& s, const json& j, const Layout& layout) {
  const std::vector<std::size_t> x = slots_named(layout, j.at("x_slots"));
  const std::vector<std::size_t> q = slots_named(layout, j.at("q_slots"));
  const std::vector<std::size_t> u = slots_named(layout, j.at("u_slots"));
  const std::vector<std::size_t> d = slots_named(layout, j.value("delay_slots", json::array()));
  const std::size_t q_offset = j.at("q_offset").get<std::size_t>();
  if (x.empty() || u.empty() || q.size() + q_offset > x.size()) throw Error("its slot lists do not fit together");
  for (std::size_t i = 0; i < x.size(); ++i) {
    SlotDeclaration dx{x[i], SlotRole::plant_state, static_cast<int>(i), std::nullopt, Channel::none, {}};
    const bool waits = i >= q_offset && i - q_offset < q.size();
    dx.initial = i == 0
        ? InitialValue{InitialValue::Kind::plant_state, {}}
        : InitialValue{InitialValue::Kind::code, std::vector<std::uint64_t>(layout.slot(x[i]).grid.dimension(), 0)};
    s.slots.push_back(dx);
    if (waits) {
      s.slots.push_back({q[i - q_offset],
                         SlotRole::packet_flag,
                         0,
                         x[i],
                         Channel::none,
                         {InitialValue::Kind::code, {i == 0 ? 0u : 1u}}});
    }
  }
  for (std::size_t i = 0; i < u.size(); ++i) {
    s.slots.push_back({u[i],
                       SlotRole::sent_action,
                       static_cast<int>(i + 1),
                       std::nullopt,
                       Channel::none,
                       {InitialValue::Kind::initial_input, {}}});
  }
  for (std::size_t slot : d) {
    const std::string& name = layout.slot(slot).name;
    const Channel channel = name.rfind("dsc", 0) == 0 ? Channel::sensor : Channel::actuator;
    s.slots.push_back({slot,
                       SlotRole::delay_code,
                       0,
                       std::nullopt,
                       channel,
                       {InitialValue::Kind::code, {layout.slot(slot).grid.axis(0).points - 1}}});
  }
  ExecutionSemantics e;
  e.observations.push_back({Observation::Kind::measurement, x.back(), static_cast<int>(x.size()) - 1});
  for (std::size_t i = 0; i < u.size(); ++i)
    e.observations.push_back({Observation::Kind::sent_action, u[i], static_cast<int>(i + 1)});
  s.execution = e;
}

}  // namespace

std::string_view to_string(SlotRole role) { return role_names.name(role); }
std::string_view to_string(Channel channel) { return channel_names.name(channel); }

const SlotDeclaration& NcsStructure::declaration(std::size_t slot) const {
  for (const SlotDeclaration& d : slots) {
    if (d.slot == slot) return d;
  }
  throw Error(fmt::format("internal: slot {} has no declaration in the NCS structure", slot), ErrorCategory::internal);
}

std::vector<std::size_t> NcsStructure::slots_with(SlotRole role) const {
  std::vector<const SlotDeclaration*> found;
  for (const SlotDeclaration& d : slots) {
    if (d.role == role) found.push_back(&d);
  }
  std::stable_sort(found.begin(), found.end(), [](const SlotDeclaration* a, const SlotDeclaration* b) {
    return a->age != b->age ? a->age < b->age : a->slot < b->slot;
  });
  std::vector<std::size_t> out;
  for (const SlotDeclaration* d : found) out.push_back(d->slot);
  return out;
}

std::optional<std::size_t> NcsStructure::flag_of(std::size_t slot) const {
  for (const SlotDeclaration& d : slots) {
    if (d.role == SlotRole::packet_flag && d.flagged == slot) return d.slot;
  }
  return std::nullopt;
}

bool NcsStructure::hidden(std::size_t slot) const {
  if (!execution) return true;
  for (const Observation& o : execution->observations) {
    if (o.slot == slot) return false;
    // A measurement's packet flag is observed with it.
    if (o.kind == Observation::Kind::measurement && flag_of(o.slot) == slot) return false;
  }
  return true;
}

void NcsStructure::validate(const Layout& layout) const {
  const std::size_t n = layout.slots().size();
  auto name = [&](std::size_t s) { return s < n ? layout.slot(s).name : fmt::format("#{}", s); };
  auto check_slot = [&](std::size_t s, const char* what) {
    if (s >= n) throw Error(fmt::format("{} is slot #{}, beyond the layout's {} slots", what, s, n));
  };
  for (std::size_t s : state) check_slot(s, "a state slot");
  check_slot(input, "the action");
  check_slot(plant_state, "the plant state");
  if (contains(state, input)) throw Error(fmt::format("the action {} is also a state slot", name(input)));
  for (std::size_t i = 0; i < state.size(); ++i) {
    for (std::size_t j = i + 1; j < state.size(); ++j) {
      if (state[i] == state[j]) throw Error(fmt::format("state slot {} is listed twice", name(state[i])));
    }
  }
  for (std::size_t f : fresh) {
    if (!contains(state, f) || !layout.slot(f).primed)
      throw Error(fmt::format("fresh slot {} is no primed state slot", name(f)));
  }
  for (const auto& [from, to] : shift) {
    if (!(contains(state, from) || from == input) || !contains(state, to) || !layout.slot(to).primed) {
      throw Error(fmt::format("the shift {} -> {} does not go from a state slot or the action to a primed state slot",
                              name(from), name(to)));
    }
    if (!(layout.slot(from).grid == layout.slot(to).grid)) {
      throw Error(fmt::format("the shift {} -> {} joins slots of different grids", name(from), name(to)));
    }
  }
  for (const auto* list : {&state, &fresh}) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      if (std::find(list->begin(), list->begin() + static_cast<std::ptrdiff_t>(i), (*list)[i]) !=
          list->begin() + static_cast<std::ptrdiff_t>(i)) {
        throw Error(fmt::format("slot {} is listed twice among the {} slots", name((*list)[i]),
                                list == &state ? "state" : "fresh"));
      }
    }
  }
  // Every state slot gets its next value one way: fresh (G constrains it) or copied (σ).
  for (std::size_t s : state) {
    std::size_t ways = contains(fresh, s) ? 1 : 0;
    for (const auto& [from, to] : shift) ways += to == s ? 1 : 0;
    if (ways != 1) {
      throw Error(fmt::format("state slot {} is {} (each is fresh or the target of one shift)", name(s),
                              ways == 0 ? "neither fresh nor shifted" : "fresh or shifted more than once"));
    }
  }
  const Grid& input_grid = layout.slot(input).grid;
  const SlotDeclaration* set_slot = nullptr;
  for (std::size_t s : state) {
    std::size_t declared = 0;
    for (const SlotDeclaration& d : slots) declared += d.slot == s ? 1 : 0;
    if (declared != 1)
      throw Error(fmt::format("state slot {} has {} role declarations (one expected)", name(s), declared));
  }
  const Grid* plant_grid = nullptr;
  for (const SlotDeclaration& d : slots) {
    if (!contains(state, d.slot))
      throw Error(fmt::format("a role is declared for {}, which is no state slot", name(d.slot)));
    const Grid& g = layout.slot(d.slot).grid;
    if (d.age < 0) throw Error(fmt::format("slot {} has a negative age", name(d.slot)));
    switch (d.role) {
      case SlotRole::plant_state:
        if (plant_grid && !(*plant_grid == g))
          throw Error(fmt::format("plant-state slot {} is on another grid", name(d.slot)));
        plant_grid = &g;
        if (d.slot == plant_state) set_slot = &d;
        break;
      case SlotRole::packet_flag:
        if (g.dimension() != 1 || g.axis(0).points != 2)
          throw Error(fmt::format("flag slot {} is not a bit", name(d.slot)));
        if (!d.flagged || !contains(state, *d.flagged))
          throw Error(fmt::format("flag slot {} flags no state slot", name(d.slot)));
        break;
      case SlotRole::sent_action:
      case SlotRole::held_input:
        if (!(g == input_grid))
          throw Error(fmt::format("slot {} ({}) is not on the input grid", name(d.slot), to_string(d.role)));
        break;
      default: break;
    }
    const InitialValue& init = d.initial;
    if (init.kind == InitialValue::Kind::plant_state && d.role != SlotRole::plant_state) {
      throw Error(fmt::format("slot {} starts at x0 but holds no plant state", name(d.slot)));
    }
    if (init.kind == InitialValue::Kind::initial_input && !(g == input_grid)) {
      throw Error(fmt::format("slot {} starts at u0 but is not on the input grid", name(d.slot)));
    }
    if (init.kind == InitialValue::Kind::code) {
      if (init.code.size() != g.dimension())
        throw Error(fmt::format("the initial code of slot {} has the wrong dimension", name(d.slot)));
      for (std::size_t a = 0; a < init.code.size(); ++a) {
        if (init.code[a] >= g.axis(a).points)
          throw Error(fmt::format("the initial code of slot {} lies off its grid", name(d.slot)));
      }
    }
  }
  if (!set_slot) throw Error(fmt::format("the plant state {} is no plant-state slot", name(plant_state)));
  if (execution) {
    std::vector<std::size_t> seen;
    for (const Observation& o : execution->observations) {
      if (!contains(state, o.slot))
        throw Error(fmt::format("an observation names {}, which is no state slot", name(o.slot)));
      if (contains(seen, o.slot)) throw Error(fmt::format("slot {} is observed twice", name(o.slot)));
      seen.push_back(o.slot);
      const SlotRole role = declaration(o.slot).role;
      const bool fits = (o.kind == Observation::Kind::measurement && role == SlotRole::plant_state) ||
          o.kind == Observation::Kind::measurement_age ||
          ((o.kind == Observation::Kind::sent_action || o.kind == Observation::Kind::applied_action) &&
           layout.slot(o.slot).grid == input_grid);
      if (!fits) {
        throw Error(fmt::format("slot {} ({}) cannot hold the observation '{}'", name(o.slot), to_string(role),
                                observation_names.name(o.kind)));
      }
      if (o.age < 0) throw Error(fmt::format("the observation of slot {} has a negative age", name(o.slot)));
    }
    if (execution->sensor_losses < 0 || execution->actuator_losses < 0) throw Error("a loss bound is negative");
  }
}

json NcsStructure::to_json(const Layout& layout) const {
  auto names = [&](const std::vector<std::size_t>& v) {
    json a = json::array();
    for (std::size_t s : v) a.push_back(layout.slot(s).name);
    return a;
  };
  json sh = json::array();
  for (const auto& [from, to] : shift) sh.push_back({layout.slot(from).name, layout.slot(to).name});
  json decl = json::array();
  for (const SlotDeclaration& d : slots) {
    json e = {{"slot", layout.slot(d.slot).name}, {"role", to_string(d.role)}, {"age", d.age}};
    if (d.flagged) e["flags"] = layout.slot(*d.flagged).name;
    if (d.channel != Channel::none) e["channel"] = to_string(d.channel);
    e["initial"] = initial_names.name(d.initial.kind);
    if (d.initial.kind == InitialValue::Kind::code) e["code"] = d.initial.code;
    decl.push_back(e);
  }
  json out = {{"state", names(state)},
              {"input", layout.slot(input).name},
              {"fresh", names(fresh)},
              {"shift", sh},
              {"plant_state", layout.slot(plant_state).name},
              {"raw_codes", raw_codes},
              {"closed", closed},
              {"slots", decl},
              {"rule_version", rule_version}};
  if (execution) {
    json obs = json::array();
    for (const Observation& o : execution->observations) {
      obs.push_back({{"slot", layout.slot(o.slot).name}, {"kind", observation_names.name(o.kind)}, {"age", o.age}});
    }
    out["execution"] = {{"measurement", use_names.name(execution->measurement)},
                        {"sensor_losses", execution->sensor_losses},
                        {"actuator_losses", execution->actuator_losses},
                        {"acknowledgements", execution->acknowledgements},
                        {"observations", obs}};
  } else {
    out["execution"] = nullptr;
  }
  return out;
}

NcsStructure NcsStructure::from_json(const json& j, const Layout& layout, const std::optional<DelayBounds>& recorded,
                                     std::string rule) {
  NcsStructure s;
  try {
    s.state = slots_named(layout, j.at("state"));
    s.input = slot_named(layout, j.at("input"));
    s.fresh = slots_named(layout, j.at("fresh"));
    for (const json& p : j.at("shift")) s.shift.emplace_back(slot_named(layout, p.at(0)), slot_named(layout, p.at(1)));
    s.plant_state = slot_named(layout, j.at("plant_state"));
    s.raw_codes = j.at("raw_codes").get<bool>();
    s.closed = j.value("closed", false);
    s.rule = std::move(rule);
    s.rule_version = j.value("rule_version", std::string());
    if (j.contains("slots")) {
      for (const json& d : j.at("slots")) {
        SlotDeclaration decl;
        decl.slot = slot_named(layout, d.at("slot"));
        decl.role = role_names.value(d.at("role").get<std::string>(), "slot role");
        decl.age = d.value("age", 0);
        if (d.contains("flags")) decl.flagged = slot_named(layout, d.at("flags"));
        if (d.contains("channel")) decl.channel = channel_names.value(d.at("channel").get<std::string>(), "channel");
        decl.initial.kind = initial_names.value(d.value("initial", std::string("any")), "initial value");
        if (decl.initial.kind == InitialValue::Kind::code)
          decl.initial.code = d.at("code").get<std::vector<std::uint64_t>>();
        s.slots.push_back(std::move(decl));
      }
      if (const json& e = j.at("execution"); !e.is_null()) {
        ExecutionSemantics x;
        x.measurement = use_names.value(e.at("measurement").get<std::string>(), "measurement use");
        x.sensor_losses = e.value("sensor_losses", 0);
        x.actuator_losses = e.value("actuator_losses", 0);
        x.acknowledgements = e.value("acknowledgements", false);
        for (const json& o : e.at("observations")) {
          x.observations.push_back({observation_names.value(o.at("kind").get<std::string>(), "observation"),
                                    slot_named(layout, o.at("slot")), o.value("age", 0)});
        }
        s.execution = std::move(x);
      }
    } else {
      read_slot_lists(s, j, layout);
    }
    if (j.contains("delay_bounds")) {  // files before the one shape of delays
      const json& d = j.at("delay_bounds");
      s.delays = checked_delay_bounds({d.at(0).get<int>(), d.at(1).get<int>()},
                                      {d.at(2).get<int>(), d.at(3).get<int>()}, "delay_bounds");
    } else if (recorded) {
      s.delays = *recorded;
    } else {
      throw Error("the file records no delays");
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("malformed NCS description ({})", e.what()));
  }
  s.validate(layout);
  return s;
}

}  // namespace sense
