#include <sense/error.hpp>
#include <sense/observability.hpp>
#include <sense/remote_controller.hpp>

#include "detail/netlist_builder.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <unordered_map>

namespace sense {
namespace {

// Flat action indices (axis 0 fastest) in the order the policy prefers them.
std::vector<std::uint64_t> action_order(const Grid& grid, DeterminizationPolicy policy, std::uint64_t seed) {
  std::vector<std::uint64_t> order(grid.points());
  std::iota(order.begin(), order.end(), 0);
  Element idx(grid.dimension());
  // Index order is lexicographic, axis 0 first (as `explore` lists actions).
  auto lex = [&](std::uint64_t a) {
    grid.unflat(a, idx);
    return idx;
  };
  std::stable_sort(order.begin(), order.end(), [&](std::uint64_t a, std::uint64_t b) { return lex(a) < lex(b); });
  auto norm = [&](std::uint64_t a) {
    double sq = 0;
    for (double v : grid.values_of(lex(a))) sq += v * v;
    return sq;
  };
  switch (policy) {
    case DeterminizationPolicy::first: break;
    case DeterminizationPolicy::last: std::reverse(order.begin(), order.end()); break;
    case DeterminizationPolicy::min:
      std::stable_sort(order.begin(), order.end(), [&](std::uint64_t a, std::uint64_t b) { return norm(a) < norm(b); });
      break;
    case DeterminizationPolicy::max:
      std::stable_sort(order.begin(), order.end(), [&](std::uint64_t a, std::uint64_t b) { return norm(a) > norm(b); });
      break;
    case DeterminizationPolicy::random: {
      std::mt19937_64 rng(seed);
      std::shuffle(order.begin(), order.end(), rng);
      break;
    }
  }
  return order;
}

// Why the belief of `model` can hold more than one state, or nothing.
std::optional<std::string> why_not_one_state(const NcsModel& model) {
  const Layout& l = *model.layout;
  for (const SlotDeclaration& d : model.slots) {
    if (d.initial.kind == InitialValue::Kind::any) {
      return fmt::format("slot {} starts at any value (give the problem an initial input?)", l.slot(d.slot).name);
    }
  }
  const std::vector<std::size_t> hidden = hidden_branching_slots(model);
  if (!hidden.empty()) {
    return fmt::format("under rule '{}' a step branches along slot {}, which the controller does not observe",
                       model.rule, l.slot(hidden.front()).name);
  }
  for (const Observation& o : model.execution->observations) {
    if (o.kind == Observation::Kind::measurement_age || o.kind == Observation::Kind::applied_action ||
        model.execution->measurement == ExecutionSemantics::MeasurementUse::freshest) {
      return fmt::format(
          "rule '{}' observes the age of the newest measurement, the freshest measurement or acknowledgements",
          model.rule);
    }
  }
  return std::nullopt;
}

// The one-state tracking functions (RemoteController::tracking).
void build_tracking(RemoteController& r, const NcsModel& model,
                    const std::unordered_map<int, std::uint32_t>& input_of) {
  const Layout& l = *model.layout;
  r.tracking = BooleanNetlist(r.input_bits());
  detail::NetlistBuilder builder(r.tracking, input_of);
  Space fresh_next, hidden_next;
  std::vector<int> fresh_vars;
  std::vector<bool> measured_var;
  for (std::size_t k = 0; k < model.fresh.size(); ++k) {
    const std::size_t f = model.fresh[k];
    fresh_next.push_back({f, Copy::next});
    if (!r.fresh[k].measured) hidden_next.push_back({f, Copy::next});
    for (const Domain& d : l.slot(f).domains) {
      fresh_vars.insert(fresh_vars.end(), d.next.begin(), d.next.end());
      measured_var.insert(measured_var.end(), d.next.size(), r.fresh[k].measured);
    }
  }
  const bdd every = l.cube(fresh_next), hidden = l.cube(hidden_next);
  for (std::size_t i = 0; i < fresh_vars.size(); ++i) {
    const bdd& cube = measured_var[i] ? every : hidden;
    const bdd one = bdd_exist(model.step & bdd_ithvar(fresh_vars[i]), cube);
    const bdd zero = bdd_exist(model.step & bdd_nithvar(fresh_vars[i]), cube);
    r.can_be_one.push_back(builder.convert(one));
    r.can_be_zero.push_back(builder.convert(zero));
    r.tracking.add_output(fmt::format("can_be_one{}", i), r.can_be_one.back());
    r.tracking.add_output(fmt::format("can_be_zero{}", i), r.can_be_zero.back());
  }
  r.tracking_step = builder.convert(model.step);
  r.tracking_valid = builder.convert(model.valid());
  r.tracking.add_output("step", r.tracking_step);
  r.tracking.add_output("valid", r.tracking_valid);
}

}  // namespace

RemoteController make_remote_controller(const Controller& c, const NcsModel& model, DeterminizationPolicy policy,
                                        std::uint64_t seed, RemoteTracking tracking) {
  if (!model.execution) {
    throw Error(fmt::format("rule '{}' declares no execution semantics: there is no remote controller to generate",
                            model.rule));
  }
  if (c.layout != model.layout)
    throw Error("internal: the controller is not on its model's layout", ErrorCategory::internal);
  const Layout& l = *model.layout;
  RemoteController r;
  r.modes = c.modes.size();
  r.delays = model.delays;
  r.closed = model.closed;

  // The encoded state: the controller's slots in state order, axis by axis, LSB first (CodegenModel's encoding).
  std::unordered_map<int, std::uint32_t> input_of;
  std::vector<std::optional<std::size_t>> index_of(l.slots().size());
  std::size_t bit = 0;
  for (const SlotRef& ref : c.state) {
    const Slot& slot = l.slot(ref.slot);
    index_of[ref.slot] = r.slots.size();
    RemoteSlot rs{slot.name, {}};
    for (std::size_t a = 0; a < slot.domains.size(); ++a) {
      const Axis& g = slot.grid.axis(a);
      rs.axes.push_back({g.first, g.eta, g.points, g.bits, bit});
      for (int v : slot.domains[a].current) input_of.emplace(v, static_cast<std::uint32_t>(bit++));
    }
    r.slots.push_back(std::move(rs));
  }
  r.state_bits = bit;
  const Slot& input = l.slot(c.input);
  std::size_t abit = 0;
  for (std::size_t a = 0; a < input.domains.size(); ++a) {
    const Axis& g = input.grid.axis(a);
    r.action_axes.push_back({g.first, g.eta, g.points, g.bits, abit});
    for (int v : input.domains[a].current) input_of.emplace(v, static_cast<std::uint32_t>(r.state_bits + abit++));
    r.action_points *= g.points;
  }
  r.action_bits = abit;
  std::size_t fbit = 0;
  for (std::size_t f : model.fresh) {
    r.fresh.push_back({*index_of.at(f), fbit});
    for (const Domain& d : l.slot(f).domains) {
      for (int v : d.next) input_of.emplace(v, static_cast<std::uint32_t>(r.state_bits + r.action_bits + fbit++));
    }
  }
  r.fresh_bits = fbit;

  auto slot_index = [&](std::size_t slot) {
    if (!index_of.at(slot))
      throw Error("internal: a slot of the model is outside the controller's state", ErrorCategory::internal);
    return *index_of[slot];
  };
  r.plant_slot = slot_index(model.plant_state);
  r.semantics = *model.execution;
  for (RemoteController::Fresh& f : r.fresh) {
    for (const Observation& o : model.execution->observations) {
      if (o.kind == Observation::Kind::measurement && slot_index(o.slot) == f.slot) f.measured = true;
    }
  }
  for (const Observation& o : model.execution->observations) {
    RemoteObservation ro{o.kind, slot_index(o.slot), o.age, std::nullopt};
    if (o.kind == Observation::Kind::measurement) {
      if (const auto f = model.flag_of(o.slot)) ro.flag = slot_index(*f);
    }
    if (o.kind == Observation::Kind::sent_action || o.kind == Observation::Kind::applied_action) {
      r.oldest_action = std::max(r.oldest_action, o.age);
    }
    r.observations.push_back(ro);
  }
  r.initial.resize(r.slots.size());
  for (const SlotDeclaration& d : model.slots) r.initial[slot_index(d.slot)] = {d.initial.kind, d.initial.code};
  for (const auto& [from, to] : model.shift) {
    r.shift.push_back(
        {from == model.input ? std::nullopt : std::optional<std::size_t>(slot_index(from)), slot_index(to)});
  }

  // The functions, one netlist.
  r.netlist = BooleanNetlist(r.input_bits());
  detail::NetlistBuilder builder(r.netlist, input_of);
  for (const ControllerMode& m : c.modes) {
    r.pairs.push_back(builder.convert(m.pairs));
    r.advance.push_back(builder.convert(m.advance));
  }
  r.domain = builder.convert(c.domain);
  r.step = builder.convert(model.step);
  // C: for the initial states always, for successors when the model is not closed.
  r.valid = builder.convert(model.valid());
  for (std::size_t k = 0; k < r.modes; ++k) {
    r.netlist.add_output(fmt::format("pairs{}", k), r.pairs[k]);
    r.netlist.add_output(fmt::format("advance{}", k), r.advance[k]);
  }
  r.netlist.add_output("domain", r.domain);
  r.netlist.add_output("step", r.step);
  r.netlist.add_output("valid", r.valid);
  r.action_order = action_order(input.grid, policy, seed);
  if (tracking == RemoteTracking::one_state) {
    r.not_one_state = why_not_one_state(model);
    if (!r.not_one_state) build_tracking(r, model, input_of);
  }
  return r;
}

}  // namespace sense
