#include <sense/error.hpp>
#include <sense/graph_source.hpp>
#include <sense/grid.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <optional>
#include <span>

namespace sense {

// Everything is computed once; successors() only conjoins the state's point.
struct GraphSource::Impl {
  Kind kind = Kind::plant;
  std::shared_ptr<const Layout> layout;
  Space space;  // the state (current copies)
  std::vector<std::size_t> offsets;  // of each slot of `space` in an Element
  std::size_t input = 0;
  std::vector<bdd> valid_parts;  // a state is an element of their conjunction
  bdd domain = bddtrue;  // closed loop: the controller's domain
  bdd step;  // over the state, the input and `successor_space`'s next copies
  bdd state_cube;
  Space successor_space;  // the input, then the next copies the step constrains
  // Where each component of a successor comes from: the successor element of
  // `successor_space` (the input and fresh slots) or the current state (shifted slots).
  struct Source {
    bool from_current = false;
    std::size_t offset = 0;
  };
  std::vector<Source> assemble;
  std::optional<Count> state_count, transition_count;
  // Modes::product: the step and the advance set of each mode (on the domain);
  // the mode is the component after the NCS state.
  std::vector<bdd> mode_steps, mode_advance;
  std::size_t ncs_width = 0;  // components of the NCS state (without the mode)
  // The step's cofactor at a state depends on the state components in the step's
  // support only (for prolonged: x1 and uM), so it is computed once per value of
  // those: robot16 (2,2) has 156,169 reachable states but 2,160 such values.
  // Not when the support covers the whole state (closed loops: the pairs).
  std::vector<std::size_t> step_key;  // offsets in the NCS state of the components the step reads
  bool cache_steps = false;
  bool closed = false;  // NcsModel::closed
  // Mutable: a cache behind a const interface (BuDDy, and hence all of this, is single-threaded).
  mutable std::map<std::pair<std::uint64_t, Element>, std::vector<Element>> step_cache;

  // Reading a state: each component's offset, its flag's offset (q when 1) and point count.
  struct Read {
    std::size_t offset = 0;
    std::optional<std::size_t> flag;
    std::uint64_t points = 0;
  };
  std::vector<Read> reads;
  std::vector<std::size_t> read_slot_end;  // reads of one written slot end here (for the '/' text)
  std::vector<GraphComponent> state_components, input_components;
  std::vector<GraphSet> sets;
  std::vector<std::size_t> set_offsets;  // offset in an Element of the slot each set ranges over
  // Each set as a bitmap over its slot's grid (flat index), when the grid is small
  // enough: a lookup instead of a BDD point per state (empty: use the BDD).
  std::vector<Grid> set_grids;
  std::vector<std::vector<bool>> set_bitmaps;

  std::size_t offset_of(std::size_t slot) const {
    for (std::size_t i = 0; i < space.size(); ++i) {
      if (space[i].slot == slot) return offsets[i];
    }
    throw Error(fmt::format("internal: slot {} is not part of the state", layout->slot(slot).name),
                ErrorCategory::internal);
  }
};

namespace {

using Impl = GraphSource::Impl;
using Kind = GraphSource::Kind;

// Which state components the steps read (their BDD support), for the step cache.
void set_step_key(Impl& impl) {
  std::vector<bool> read(impl.ncs_width, false);
  std::vector<bdd> steps = impl.mode_steps;
  steps.push_back(impl.step);
  for (const bdd& step : steps) {
    for (bdd cube = bdd_support(step); cube != bddtrue && cube != bddfalse; cube = bdd_high(cube)) {
      const Variable& v =
          impl.layout->variables().at(static_cast<std::size_t>(bdd_var(cube) - impl.layout->first_variable()));
      if (v.copy != Copy::current) continue;
      for (std::size_t i = 0; i < impl.space.size(); ++i) {
        if (impl.space[i].slot == v.slot) read.at(impl.offsets[i] + v.axis) = true;
      }
    }
  }
  impl.step_key.clear();
  for (std::size_t i = 0; i < read.size(); ++i) {
    if (read[i]) impl.step_key.push_back(i);
  }
  impl.cache_steps = impl.step_key.size() < impl.ncs_width;
}

// The NCS part of a state (without its mode).
Element ncs_part(const Impl& m, const Element& state) {
  return Element(state.begin(), state.begin() + static_cast<std::ptrdiff_t>(std::min(state.size(), m.ncs_width)));
}

// FSM identifiers allow [A-Za-z0-9_] (and start with a letter or '_').
std::string identifier(std::string_view text) {
  std::string out;
  for (char c : text) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    out += ok ? c : '_';
  }
  if (out.empty() || (out[0] >= '0' && out[0] <= '9')) out.insert(out.begin(), '_');
  return out;
}

std::vector<GraphComponent> components_of(const Slot& slot, bool with_q) {
  std::vector<GraphComponent> out;
  const std::size_t dims = slot.grid.dimension();
  for (std::size_t a = 0; a < dims; ++a) {
    const std::string suffix = dims > 1 ? "_" + std::to_string(a) : "";
    GraphComponent c{identifier(slot.name + suffix), identifier(slot.grid_name + suffix) + (with_q ? "q" : ""), {}};
    const Axis& axis = slot.grid.axis(a);
    for (std::uint64_t k = 0; k < axis.points; ++k) c.values.push_back(format_value(axis.value(k)));
    if (with_q) c.values.emplace_back("q");
    out.push_back(std::move(c));
  }
  return out;
}

void set_space(Impl& impl, Space space) {
  impl.space = std::move(space);
  std::size_t offset = 0;
  for (const SlotRef& r : impl.space) {
    impl.offsets.push_back(offset);
    offset += impl.layout->slot(r.slot).grid.dimension();
  }
  impl.ncs_width = offset;
  impl.state_cube = impl.layout->cube(impl.space);
}

void set_input(Impl& impl, std::size_t input) {
  impl.input = input;
  impl.input_components = components_of(impl.layout->slot(input), false);
}

void set_sets(Impl& impl, std::vector<GraphSet> sets, std::size_t slot) {
  constexpr double bitmap_points = 1 << 26;
  for (GraphSet& s : sets) {
    if (s.set.space().size() != 1)
      throw Error(fmt::format("internal: set '{}' is not a state set", s.name), ErrorCategory::internal);
    impl.set_offsets.push_back(impl.offset_of(slot));
    const Grid& grid = s.set.layout()->slot(s.set.space()[0].slot).grid;
    std::vector<bool> bitmap;
    if (grid.points_approx() <= bitmap_points) {
      bitmap.assign(grid.points(), false);
      s.set.for_each([&](const Element& e) {
        bitmap[grid.flat(e)] = true;
        return true;
      });
    }
    impl.set_grids.push_back(grid);
    impl.set_bitmaps.push_back(std::move(bitmap));
    impl.sets.push_back(std::move(s));
  }
}

// The NCS part shared by the open and the closed loop.
std::shared_ptr<Impl> ncs_impl(const NcsModel& m, Kind kind) {
  if (m.raw_codes) {
    throw Error(
        "this model counts codes that are no grid points (SENSE compatibility): its states cannot be "
        "exported as values; expand it without compat=sense");
  }
  auto impl = std::make_shared<Impl>();
  impl->kind = kind;
  impl->layout = m.layout;
  set_space(*impl, m.state_space());
  set_input(*impl, m.input);
  impl->valid_parts = m.valid_parts;
  impl->closed = m.closed;
  impl->step = m.step;
  impl->successor_space.push_back({m.input, Copy::current});
  for (std::size_t f : m.fresh) impl->successor_space.push_back({f, Copy::next});

  // Offsets in the successor element: the input first, then the fresh slots' next copies.
  auto successor_offset = [&](std::size_t slot) -> std::optional<std::size_t> {
    std::size_t offset = 0;
    for (const SlotRef& r : impl->successor_space) {
      if (r.slot == slot) return offset;
      offset += m.layout->slot(r.slot).grid.dimension();
    }
    return std::nullopt;
  };
  for (const SlotRef& r : impl->space) {
    const std::size_t dims = m.layout->slot(r.slot).grid.dimension();
    Impl::Source source;
    if (std::find(m.fresh.begin(), m.fresh.end(), r.slot) != m.fresh.end()) {
      source = {false, *successor_offset(r.slot)};
    } else {
      const auto it = std::find_if(m.shift.begin(), m.shift.end(), [&](const auto& p) { return p.second == r.slot; });
      if (it == m.shift.end()) {
        throw Error(fmt::format("the model's slot {} is neither fresh nor shifted: its successor is undefined",
                                m.layout->slot(r.slot).name));
      }
      source = it->first == m.input ? Impl::Source{false, 0} : Impl::Source{true, impl->offset_of(it->first)};
    }
    for (std::size_t a = 0; a < dims; ++a) impl->assemble.push_back({source.from_current, source.offset + a});
  }

  // Components: flag slots are folded into the slot they flag (value q).
  std::vector<std::optional<std::size_t>> flag_of(m.layout->slots().size());
  std::vector<bool> is_flag(m.layout->slots().size(), false);
  for (const SlotDeclaration& d : m.slots) {
    if (d.role != SlotRole::packet_flag) continue;
    flag_of.at(*d.flagged) = impl->offset_of(d.slot);
    is_flag.at(d.slot) = true;
  }
  for (std::size_t i = 0; i < impl->space.size(); ++i) {
    const std::size_t slot = impl->space[i].slot;
    if (is_flag[slot]) continue;
    const Slot& s = m.layout->slot(slot);
    const auto flag = flag_of[slot];
    for (GraphComponent& c : components_of(s, flag.has_value())) impl->state_components.push_back(std::move(c));
    for (std::size_t a = 0; a < s.grid.dimension(); ++a) {
      impl->reads.push_back({impl->offsets[i] + a, flag, s.grid.axis(a).points});
    }
    impl->read_slot_end.push_back(impl->reads.size());
  }
  return impl;
}

}  // namespace

GraphSource GraphSource::plant(const PlantModel& plant, std::vector<GraphSet> sets) {
  auto impl = std::make_shared<Impl>();
  const Relation& f = plant.transitions;
  if (f.from().size() != 1 || f.labels().size() != 1 || f.to() != f.from()) {
    throw Error("internal: a plant relation over one state slot and one input slot was expected",
                ErrorCategory::internal);
  }
  impl->kind = Kind::plant;
  impl->layout = plant.layout;
  const std::size_t x = f.from()[0];
  set_space(*impl, {{x, Copy::current}});
  set_input(*impl, f.labels()[0]);
  impl->valid_parts = {plant.states.function()};
  impl->step = f.function();
  impl->successor_space = {{impl->input, Copy::current}, {x, Copy::next}};
  const std::size_t du = plant.layout->slot(impl->input).grid.dimension();
  const Slot& xs = plant.layout->slot(x);
  for (std::size_t a = 0; a < xs.grid.dimension(); ++a) {
    impl->assemble.push_back({false, du + a});
    impl->reads.push_back({a, std::nullopt, xs.grid.axis(a).points});
  }
  impl->read_slot_end.push_back(impl->reads.size());
  impl->state_components = components_of(xs, false);
  impl->state_count = plant.states.count();
  // Only transitions from states count (the abstraction has no others, but a file may).
  impl->transition_count = Set(plant.layout, f.full_space(), f.function() & plant.states.function()).count();
  set_sets(*impl, std::move(sets), x);
  set_step_key(*impl);
  return GraphSource(impl);
}

GraphSource GraphSource::ncs(const NcsModel& model, std::vector<GraphSet> sets) {
  auto impl = ncs_impl(model, Kind::ncs);
  impl->state_count = model.states();
  impl->transition_count = model.transitions();
  set_sets(*impl, std::move(sets), model.plant_state);
  set_step_key(*impl);
  return GraphSource(impl);
}

GraphSource GraphSource::closed_loop(const NcsModel& model, const Controller& controller, std::vector<GraphSet> sets,
                                     Modes modes) {
  if (controller.layout != model.layout) {
    throw Error("internal: the controller is not on the model's layout (rebase it first)", ErrorCategory::internal);
  }
  auto impl = ncs_impl(model, Kind::closed_loop);
  impl->domain = controller.domain;
  const bdd valid = model.valid();
  const Count domain_states = Set(model.layout, model.state_space(), valid & controller.domain).count();
  const std::size_t k_modes = controller.modes.size();
  if (modes == Modes::merged) {
    // Pairs mean something on the domain only (controller.hpp); any mode's action is allowed.
    bdd allowed = bddfalse;
    for (std::size_t k = 0; k < k_modes; ++k) allowed |= controller.pairs_on_domain(k);
    impl->step = model.step & allowed;
    impl->state_count = domain_states;
    impl->transition_count = Set(model.layout, model.step_space(), valid & impl->step).count();
  } else {
    Count transitions = 0;
    for (std::size_t k = 0; k < k_modes; ++k) {
      impl->mode_steps.push_back(model.step & controller.pairs_on_domain(k));
      impl->mode_advance.push_back(controller.modes[k].advance & controller.domain);
    }
    // In mode k a state acts by mode k + 1 where it advances, by mode k elsewhere.
    for (std::size_t k = 0; k < k_modes; ++k) {
      const bdd& adv = impl->mode_advance[k];
      const bdd acting = (adv & impl->mode_steps[(k + 1) % k_modes]) | ((!adv) & impl->mode_steps[k]);
      transitions += Set(model.layout, model.step_space(), valid & acting).count();
    }
    impl->step = bddfalse;  // per mode, above
    impl->state_count = domain_states * k_modes;
    impl->transition_count = transitions;
    GraphComponent mode{"mode", "mode", {}};
    for (std::size_t k = 0; k < k_modes; ++k) mode.values.push_back(std::to_string(k));
    impl->state_components.push_back(std::move(mode));
    impl->reads.push_back({impl->ncs_width, std::nullopt, k_modes});
  }
  set_sets(*impl, std::move(sets), model.plant_state);
  set_step_key(*impl);
  return GraphSource(impl);
}

GraphSource::Kind GraphSource::kind() const noexcept { return impl_->kind; }
const Space& GraphSource::state_space() const noexcept { return impl_->space; }
const std::shared_ptr<const Layout>& GraphSource::layout() const noexcept { return impl_->layout; }
Count GraphSource::state_count() const { return *impl_->state_count; }
Count GraphSource::transition_count() const { return *impl_->transition_count; }
const std::vector<GraphComponent>& GraphSource::state_components() const noexcept { return impl_->state_components; }
const std::vector<GraphComponent>& GraphSource::input_components() const noexcept { return impl_->input_components; }
const std::vector<GraphSet>& GraphSource::sets() const noexcept { return impl_->sets; }

std::size_t GraphSource::modes() const noexcept { return impl_->mode_steps.size(); }

void GraphSource::for_each_state(const std::function<void(const Element&)>& visit) const {
  bdd all = impl_->domain;
  for (const bdd& part : impl_->valid_parts) all &= part;
  const std::size_t k_modes = modes();
  Set(impl_->layout, impl_->space, all).for_each([&](const Element& e) {
    if (k_modes == 0) {
      visit(e);
      return true;
    }
    Element with_mode = e;
    with_mode.push_back(0);
    for (std::size_t k = 0; k < k_modes; ++k) {
      with_mode.back() = k;
      visit(with_mode);
    }
    return true;
  });
}

bool GraphSource::contains(const Element& state) const {
  const std::size_t k_modes = modes();
  if (state.size() != impl_->ncs_width + (k_modes > 0 ? 1 : 0)) return false;
  if (k_modes > 0 && state.back() >= k_modes) return false;
  const bdd point = Set::point(impl_->layout, impl_->space, ncs_part(*impl_, state)).function();
  // Part by part: a point conjoined with each part stays tiny.
  for (const bdd& part : impl_->valid_parts) {
    if ((point & part) == bddfalse) return false;
  }
  return true;
}

bool GraphSource::closed() const noexcept { return impl_->closed; }

std::vector<Successor> GraphSource::successors(const Element& state, bool known_state) const {
  std::vector<Successor> out;
  if (!known_state && !contains(state)) return out;
  const Impl& m = *impl_;
  const Element ncs = ncs_part(m, state);
  // Built only when needed: with the step cache most states need no BDD at all.
  std::optional<bdd> point_bdd;
  auto point = [&]() -> const bdd& {
    if (!point_bdd) point_bdd = Set::point(m.layout, m.space, ncs).function();
    return *point_bdd;
  };
  std::optional<std::uint64_t> acting;  // the mode that acts (Modes::product)
  if (modes() > 0) {
    const std::uint64_t k = state.back();
    acting = (point() & m.mode_advance[k]) != bddfalse ? (k + 1) % modes() : k;
  }
  // The (input, fresh next slots) elements of the step at the state.
  auto cofactor = [&] {
    const bdd& step = acting ? m.mode_steps[*acting] : m.step;
    return Set(m.layout, m.successor_space, bdd_exist(point() & step, m.state_cube)).elements();
  };
  std::vector<Element> computed;
  const std::vector<Element>* fresh = &computed;
  if (m.cache_steps) {
    std::pair<std::uint64_t, Element> key{acting.value_or(0), {}};
    for (std::size_t i : m.step_key) key.second.push_back(ncs[i]);
    auto it = m.step_cache.find(key);
    if (it == m.step_cache.end()) it = m.step_cache.emplace(std::move(key), cofactor()).first;
    fresh = &it->second;
  } else {
    computed = cofactor();
  }
  const std::size_t du = m.input_components.size();
  for (const Element& e : *fresh) {
    Successor s{Element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(du)), Element(m.assemble.size(), 0)};
    for (std::size_t i = 0; i < m.assemble.size(); ++i) {
      const Impl::Source& src = m.assemble[i];
      s.target[i] = src.from_current ? ncs.at(src.offset) : e.at(src.offset);
    }
    if (acting) s.target.push_back(*acting);
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::uint32_t> GraphSource::state_values(const Element& state) const {
  std::vector<std::uint32_t> out;
  for (const Impl::Read& r : impl_->reads) {
    const bool empty = r.flag && state.at(*r.flag) == 1;
    out.push_back(static_cast<std::uint32_t>(empty ? r.points : state.at(r.offset)));
  }
  return out;
}

std::vector<std::uint32_t> GraphSource::input_values(const Element& input) const {
  return {input.begin(), input.end()};
}

std::string GraphSource::state_text(const Element& state) const {
  const std::vector<std::uint32_t> values = state_values(state);
  std::string out;
  std::size_t component = 0;
  // The mode (Modes::product) is no slot: its component follows the slots' and is written apart.
  for (std::size_t slot = 0; slot < impl_->read_slot_end.size(); ++slot) {
    if (slot > 0) out += '/';
    const std::size_t first = component;
    const std::size_t end = impl_->read_slot_end[slot];
    const bool empty = impl_->reads[first].flag && state.at(*impl_->reads[first].flag) == 1;
    if (empty) {
      out += 'q';
    } else {
      for (; component < end; ++component) {
        out += (component > first ? "," : "") + impl_->state_components[component].values.at(values[component]);
      }
    }
    component = end;
  }
  if (modes() > 0) out += " mode " + std::to_string(state.back());
  return out;
}

std::string GraphSource::input_text(const Element& input) const {
  std::string out;
  for (std::size_t a = 0; a < input.size(); ++a) {
    out += (a ? "," : "") + impl_->input_components.at(a).values.at(input[a]);
  }
  return out;
}

std::vector<bool> GraphSource::memberships(const Element& state) const {
  std::vector<bool> out;
  for (std::size_t i = 0; i < impl_->sets.size(); ++i) {
    const Set& s = impl_->sets[i].set;
    const std::size_t offset = impl_->set_offsets[i];
    const std::span<const std::uint64_t> part(state.data() + offset, s.axes());
    const std::vector<bool>& bitmap = impl_->set_bitmaps[i];
    out.push_back(bitmap.empty() ? s.contains(part) : bitmap[impl_->set_grids[i].flat(part)]);
  }
  return out;
}

}  // namespace sense
