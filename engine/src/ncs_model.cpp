#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/abstraction.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plant_boxes.hpp>
#include <sense/transfer.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <charconv>

namespace sense {
namespace {

Space current(const std::vector<std::size_t>& slots) {
  Space out;
  for (std::size_t s : slots) out.push_back({s, Copy::current});
  return out;
}

Count raw_count(const bdd& f, const Layout& layout, const Space& space) {
  return count_assignments(f, layout.vars(space));
}

}  // namespace

DelayBounds parse_delay_bounds(std::string_view text, std::string_view what) {
  auto bad = [&] {
    return Error(fmt::format("{} '{}': expected N,M or Nmin:Nmax,Mmin:Mmax (whole sampling periods)", what, text),
                 ErrorCategory::usage);
  };
  auto whole = [&](std::string_view t) {
    int v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size() || t.empty()) throw bad();
    return v;
  };
  auto range = [&](std::string_view part) {
    const std::size_t colon = part.find(':');
    if (colon == std::string_view::npos) {
      const int v = whole(part);
      return std::make_pair(v, v);
    }
    return std::make_pair(whole(part.substr(0, colon)), whole(part.substr(colon + 1)));
  };
  const std::size_t comma = text.find(',');
  if (comma == std::string_view::npos || text.find(',', comma + 1) != std::string_view::npos) throw bad();
  const auto [sc_min, sc_max] = range(text.substr(0, comma));
  const auto [ca_min, ca_max] = range(text.substr(comma + 1));
  const DelayBounds d{sc_min, sc_max, ca_min, ca_max};
  if (d.sc_min < 1 || d.ca_min < 1) {
    throw Error(fmt::format("{} '{}': every bound must be at least 1 (one slot is the plant's own step)", what, text));
  }
  if (d.sc_min > d.sc_max || d.ca_min > d.ca_max) throw Error(fmt::format("{} '{}': a minimum exceeds its maximum", what, text));
  return d;
}

bdd NcsModel::valid() const {
  bdd out = bddtrue;
  for (const bdd& part : valid_parts) out &= part;
  return out;
}

Space NcsModel::state_space() const { return current(state); }

Space NcsModel::step_space() const {
  Space s = state_space();
  s.push_back({input, Copy::current});
  for (std::size_t f : fresh) s.push_back({f, Copy::next});
  return s;
}

Space NcsModel::pair_space() const {
  Space s = state_space();
  s.push_back({input, Copy::current});
  return s;
}

Set NcsModel::pre_pairs(const Set& z) const {
  if (z.layout() != layout || z.space() != state_space()) {
    throw Error("internal: pre of a set that is not over the NCS state", ErrorCategory::internal);
  }
  // Z at the successor: fresh slots read their next copy, shifted slots their source.
  std::vector<std::pair<SlotRef, SlotRef>> successor;
  for (std::size_t f : fresh) successor.push_back({{f, Copy::current}, {f, Copy::next}});
  for (const auto& [from, to] : shift) successor.push_back({{to, Copy::current}, {from, Copy::current}});
  const bdd z_next = layout->renaming(successor).apply(z.function());
  Space fresh_next;
  for (std::size_t f : fresh) fresh_next.push_back({f, Copy::next});
  const bdd fresh_cube = layout->cube(fresh_next);
  bdd out = bdd_exist(step, fresh_cube) & bdd_appall(step, z_next, bddop_imp, fresh_cube);
  for (const bdd& part : valid_parts) out &= part;
  return Set(layout, pair_space(), out);
}

Space NcsModel::full_space() const {
  Space s = state_space();
  s.push_back({input, Copy::current});
  for (std::size_t x : state) s.push_back({x, Copy::next});
  return s;
}

Count NcsModel::states() const { return state_count ? *state_count : states_symbolic(); }
Count NcsModel::transitions() const { return transition_count ? *transition_count : transitions_symbolic(); }

Count NcsModel::states_symbolic() const {
  const Space space = state_space();
  const bdd c = valid();
  return raw_codes ? raw_count(c, *layout, space) : Set(layout, space, c).count();
}

Count NcsModel::transitions_symbolic() const {
  const Space space = step_space();
  const bdd product = valid() & step;
  return raw_codes ? raw_count(product, *layout, space) : Set(layout, space, product).count();
}

Count NcsModel::valid_transitions() const {
  if (!raw_codes) return transitions();
  if (valid_transition_count) return *valid_transition_count;
  return Set(layout, step_space(), valid() & step).count();
}

std::size_t NcsModel::nodes() const {
  std::vector<bdd> all = valid_parts;
  all.push_back(step);
  return static_cast<std::size_t>(bdd_anodecount(all.data(), static_cast<int>(all.size())));
}

bdd NcsModel::shift_constraint() const {
  bdd out = bddtrue;
  // Bottom-up keeps the intermediate conjunctions small.
  for (auto it = shift.rbegin(); it != shift.rend(); ++it) {
    out &= slots_equal(*layout, {it->first, Copy::current}, {it->second, Copy::next});
  }
  return out;
}

bdd NcsModel::monolithic() const {
  // Each product grows the relation: room first, so that no product stops half-way for a resize.
  Context& context = Context::get();
  context.reserve_nodes(static_cast<std::size_t>(bdd_getnodenum()));
  bdd out = step & shift_constraint();
  for (const bdd& part : valid_parts) {
    context.reserve_nodes(static_cast<std::size_t>(bdd_getnodenum()));
    out &= part;
  }
  return out;
}

Relation NcsModel::relation() const {
  if (raw_codes) throw Error("the monolithic relation of a raw-code (SENSE compat) model is not a Relation", ErrorCategory::internal);
  return Relation(layout, state, {input}, state, monolithic());
}

Set NcsModel::lift(const Set& plant_set) const {
  if (plant_set.space().size() != 1) throw Error("internal: only state sets are lifted", ErrorCategory::internal);
  const bdd on_x1 = transfer(plant_set.function(), *plant_set.layout(), *layout,
                             {{plant_set.space()[0], {plant_state, Copy::current}}});
  return Set(layout, {{plant_state, Copy::current}}, on_x1);
}

Set NcsModel::initial(const std::vector<std::uint64_t>& x0, const std::vector<std::uint64_t>& u0) const {
  bdd f = layout->point({x_slots.at(0), Copy::current}, x0);
  for (std::size_t i = 0; i < q_slots.size(); ++i) {
    const std::size_t x = x_slots.at(i + q_offset);
    const std::uint64_t one[] = {1}, zero[] = {0};
    const bool is_q = i + q_offset > 0;  // the current plant state is never q
    f &= layout->point({q_slots[i], Copy::current}, is_q ? one : zero);
    if (is_q) {
      const std::vector<std::uint64_t> cell0(layout->slot(x).domains.size(), 0);
      f &= layout->point({x, Copy::current}, cell0);
    }
  }
  for (std::size_t u : u_slots) f &= layout->point({u, Copy::current}, u0);
  for (std::size_t d : delay_slots) {
    const std::uint64_t last[] = {layout->slot(d).domains[0].size - 1};
    f &= layout->point({d, Copy::current}, last);
  }
  for (const bdd& part : valid_parts) f &= part;  // a single state: each conjunction is small
  return Set(layout, state_space(), f);
}

nlohmann::json NcsModel::structure() const {
  auto names = [&](const std::vector<std::size_t>& slots) {
    nlohmann::json a = nlohmann::json::array();
    for (std::size_t s : slots) a.push_back(layout->slot(s).name);
    return a;
  };
  nlohmann::json sh = nlohmann::json::array();
  for (const auto& [from, to] : shift) sh.push_back({layout->slot(from).name, layout->slot(to).name});
  return {{"state", names(state)},       {"input", layout->slot(input).name},
          {"fresh", names(fresh)},       {"shift", sh},
          {"plant_state", layout->slot(plant_state).name},
          {"x_slots", names(x_slots)},   {"q_slots", names(q_slots)},
          {"q_offset", q_offset},        {"u_slots", names(u_slots)},
          {"delay_slots", names(delay_slots)}, {"raw_codes", raw_codes}, {"closed", closed},
          {"delay_bounds", {delays.sc_min, delays.sc_max, delays.ca_min, delays.ca_max}}};
}

Archive ncs_archive(const NcsModel& m, const nlohmann::json& provenance,
                    const std::vector<std::pair<std::string, Set>>& lifted_sets, const std::optional<bdd>& monolithic) {
  Archive a;
  a.layout = m.layout;
  a.metadata.kind = ArtifactKind::ncs;
  a.metadata.rule = m.rule;
  a.metadata.delays = std::make_pair(m.delays.sc_max, m.delays.ca_max);
  a.metadata.extra = provenance;
  a.metadata.extra["ncs"] = m.structure();
  // C and G are stored as built (raw payloads): their conjunction holds valid
  // codes only (the first part of C checks every current slot, G the action
  // and the fresh slots), and conjoining each part with every slot's code
  // check would multiply their sizes.
  for (std::size_t i = 0; i < m.valid_parts.size(); ++i) {
    a.payloads.push_back({"valid:" + std::to_string(i), Set::raw(m.layout, m.state_space(), m.valid_parts[i])});
  }
  a.payloads.push_back({"step", Set::raw(m.layout, m.step_space(), m.step)});
  if (monolithic) a.payloads.push_back({"monolithic", Set::raw(m.layout, m.full_space(), *monolithic)});
  for (const auto& [name, set] : lifted_sets) a.payloads.push_back({name, set});
  return a;
}

NcsModel ncs_model_from(const Archive& a) {
  if (a.metadata.kind != ArtifactKind::ncs) {
    throw Error(fmt::format("expected an NCS model (kind ncs), got a file of kind {}", to_string(a.metadata.kind)));
  }
  NcsModel m;
  m.layout = a.layout;
  m.rule = a.metadata.rule;
  try {
    const nlohmann::json& s = a.metadata.extra.at("ncs");
    auto slot = [&](const nlohmann::json& name) { return a.layout->slot_index(name.get<std::string>()); };
    auto slots = [&](const nlohmann::json& names) {
      std::vector<std::size_t> out;
      for (const auto& n : names) out.push_back(slot(n));
      return out;
    };
    m.state = slots(s.at("state"));
    m.input = slot(s.at("input"));
    m.fresh = slots(s.at("fresh"));
    for (const auto& p : s.at("shift")) m.shift.emplace_back(slot(p.at(0)), slot(p.at(1)));
    m.plant_state = slot(s.at("plant_state"));
    m.x_slots = slots(s.at("x_slots"));
    m.q_slots = slots(s.at("q_slots"));
    m.q_offset = s.at("q_offset").get<std::size_t>();
    m.u_slots = slots(s.at("u_slots"));
    m.delay_slots = slots(s.at("delay_slots"));
    m.raw_codes = s.at("raw_codes").get<bool>();
    m.closed = s.value("closed", false);
    const auto& d = s.at("delay_bounds");
    m.delays = {d.at(0).get<int>(), d.at(1).get<int>(), d.at(2).get<int>(), d.at(3).get<int>()};
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("the NCS description of the file is malformed ({})", e.what()));
  }
  for (std::size_t i = 0; a.find("valid:" + std::to_string(i)); ++i) {
    m.valid_parts.push_back(a.at("valid:" + std::to_string(i)).set.function());
  }
  m.step = a.at("step").set.function();
  return m;
}

PlantModel plant_model_from(const Archive& a) {
  if (a.metadata.kind != ArtifactKind::plant) {
    throw Error(fmt::format("expected a plant model (kind plant), got a file of kind {}", to_string(a.metadata.kind)));
  }
  const Layout& l = *a.layout;
  const auto x = l.find_slot("x"), u = l.find_slot("u");
  if (!x || !u || !l.slot(*x).primed) throw Error("the plant model has no slots x (with x') and u");
  const Payload& t = a.at("transitions");
  const Space expected{{*x, Copy::current}, {*u, Copy::current}, {*x, Copy::next}};
  if (t.set.space() != expected) throw Error("the plant model's transitions are not over (x, u, x')");
  PlantModel p{a.layout, Relation(a.layout, {*x}, {*u}, {*x}, t.set.function()), a.at("states").set, {},
               a.metadata.tau.value_or(0), nullptr, nullptr, nullptr};
  for (const Payload& pl : a.payloads) {
    if (pl.name.rfind("set:", 0) == 0) p.sets.emplace_back(pl.name.substr(4), pl.set);
  }
  if (const Section* s = a.section("boxes")) {
    // Decoded when used; the plant graph checks them against |F| then.
    const std::string source = a.source.empty() ? std::string("the plant file") : a.source;
    p.boxes = std::make_shared<const PlantBoxes>(encoded_boxes(s->bytes, l.slot(*x).grid, l.slot(*u).grid, source));
  }
  return p;
}

PlantModel plant_model_of(const PlantAbstraction& a, double tau) {
  return PlantModel{a.layout, a.transitions, a.state_set, {}, tau, nullptr, nullptr, a.boxes};
}

}  // namespace sense
