#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/abstraction.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plant_boxes.hpp>
#include <sense/transfer.hpp>

#include <fmt/format.h>

#include <algorithm>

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
  if (raw_codes)
    throw Error("the monolithic relation of a raw-code (SENSE compat) model is not a Relation",
                ErrorCategory::internal);
  return Relation(layout, state, {input}, state, monolithic());
}

Set NcsModel::lift(const Set& plant_set) const {
  if (plant_set.space().size() != 1) {
    // A set over several slots (of a product with a specification automaton):
    // each slot to this model's slot of the same name.
    std::vector<std::pair<SlotRef, SlotRef>> map;
    Space space;
    for (const SlotRef& r : plant_set.space()) {
      const auto slot = layout->find_slot(plant_set.layout()->slot(r.slot).name);
      if (!slot) {
        throw Error(
            fmt::format("a set over slot '{}' does not belong to this model", plant_set.layout()->slot(r.slot).name));
      }
      map.push_back({r, {*slot, r.copy}});
      space.push_back({*slot, r.copy});
    }
    return Set(layout, space, transfer(plant_set.function(), *plant_set.layout(), *layout, map));
  }
  const bdd on_x1 = transfer(plant_set.function(), *plant_set.layout(), *layout,
                             {{plant_set.space()[0], {plant_state, Copy::current}}});
  return Set(layout, {{plant_state, Copy::current}}, on_x1);
}

bdd initial_values(const NcsStructure& s, const Layout& layout, const bdd& x0,
                   const std::optional<std::vector<std::uint64_t>>& u0) {
  bdd f = bddtrue;
  for (const SlotDeclaration& d : s.slots) {
    const SlotRef ref{d.slot, Copy::current};
    switch (d.initial.kind) {
      case InitialValue::Kind::plant_state:
        // x0 is given on the plant_state slot; other slots starting at x0 copy it.
        f &= d.slot == s.plant_state ? x0 : transfer(x0, layout, layout, {{{s.plant_state, Copy::current}, ref}});
        break;
      case InitialValue::Kind::initial_input:
        if (u0) f &= layout.point(ref, *u0);
        break;
      case InitialValue::Kind::code: f &= layout.point(ref, d.initial.code); break;
      case InitialValue::Kind::any: break;
    }
  }
  return f;
}

void record_expansion(NcsModel& m, std::string rule, std::string version, const DelayBounds& delays) {
  m.rule = std::move(rule);
  m.rule_version = std::move(version);
  m.delays = delays;
  if (!m.layout) throw Error(fmt::format("rule '{}' returned a model without a layout (a bug of the rule)", m.rule));
  try {
    m.validate(*m.layout);
  } catch (const Error& e) {
    throw Error(
        fmt::format("rule '{}' returned an inconsistent model: {} (a bug of the rule: see docs/writing-a-rule.md)",
                    m.rule, e.what()));
  }
}

Set NcsModel::initial(const std::vector<std::uint64_t>& x0, const std::vector<std::uint64_t>& u0) const {
  bdd f = initial_values(*this, *layout, layout->point({plant_state, Copy::current}, x0), u0);
  for (const bdd& part : valid_parts) f &= part;  // a few states: each conjunction is small
  return Set(layout, state_space(), f);
}

Archive ncs_archive(const NcsModel& m, const nlohmann::json& provenance,
                    const std::vector<std::pair<std::string, Set>>& lifted_sets, const std::optional<bdd>& monolithic) {
  Archive a;
  a.layout = m.layout;
  a.metadata.kind = ArtifactKind::ncs;
  a.metadata.rule = m.rule;
  a.metadata.delays = m.delays;
  a.metadata.extra = provenance;
  a.metadata.extra["ncs"] = m.to_json(*m.layout);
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
  const std::string source = a.source.empty() ? std::string("the file") : fmt::format("'{}'", a.source);
  auto corrupted = [&](const std::string& why) { return Error(fmt::format("{} is corrupted: {}", source, why)); };
  NcsModel m;
  m.layout = a.layout;
  if (!a.metadata.extra.contains("ncs")) throw corrupted("it has no NCS description (metadata extra.ncs)");
  try {
    static_cast<NcsStructure&>(m) =
        NcsStructure::from_json(a.metadata.extra["ncs"], *a.layout, a.metadata.delays, a.metadata.rule);
  } catch (const Error& e) {
    if (e.category() != ErrorCategory::input) throw;
    throw corrupted(fmt::format("its NCS description is invalid: {}", e.what()));
  }
  for (std::size_t i = 0; a.find("valid:" + std::to_string(i)); ++i) {
    const Set& part = a.at("valid:" + std::to_string(i)).set;
    if (part.space() != m.state_space()) throw corrupted(fmt::format("payload valid:{} is not over the NCS state", i));
    m.valid_parts.push_back(part.function());
  }
  if (m.valid_parts.empty()) throw corrupted("it has no payload valid:0 (the valid states)");
  const Payload* step = a.find("step");
  if (!step) throw corrupted("it has no payload step (G)");
  if (step->set.space() != m.step_space())
    throw corrupted("payload step is not over the state, the action and the fresh slots");
  m.step = step->set.function();
  return m;
}

PlantModel plant_model_from(const Archive& a) {
  if (a.metadata.kind == ArtifactKind::plant_shard) {
    throw Error(
        "expected a plant model (kind plant), got one shard of an abstraction (kind plant-shard): combine the "
        "shards into a plant model with `sense-engine merge`");
  }
  if (a.metadata.kind != ArtifactKind::plant) {
    throw Error(fmt::format("expected a plant model (kind plant), got a file of kind {}", to_string(a.metadata.kind)));
  }
  const Layout& l = *a.layout;
  const auto x = l.find_slot("x"), u = l.find_slot("u");
  if (!x || !u || !l.slot(*x).primed) throw Error("the plant model has no slots x (with x') and u");
  const Payload& t = a.at("transitions");
  const Space expected{{*x, Copy::current}, {*u, Copy::current}, {*x, Copy::next}};
  if (t.set.space() != expected) throw Error("the plant model's transitions are not over (x, u, x')");
  PlantModel p{a.layout,
               Relation(a.layout, {*x}, {*u}, {*x}, t.set.function()),
               a.at("states").set,
               {},
               a.metadata.tau.value_or(0),
               nullptr,
               nullptr,
               nullptr};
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
