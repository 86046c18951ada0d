#include <sense/automaton_product.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/hoa.hpp>
#include <sense/transfer.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <map>

namespace sense {
namespace {

// The model's layout with the memory slot first (above every variable), the
// other slots, grids, groups and orders as they were.
std::shared_ptr<const Layout> layout_with_memory(const Layout& old, std::size_t automaton_states, Context& context) {
  if (old.find_slot(automaton_slot_name))
    throw Error(fmt::format("the model has a slot named '{}' already: it cannot take an automaton specification",
                            automaton_slot_name));
  LayoutBuilder b;
  std::string grid = "AUTOMATON";
  while (std::any_of(old.grids().begin(), old.grids().end(), [&](const auto& g) { return g.first == grid; }))
    grid += "_";
  b.grid(grid, Grid::discrete(automaton_states));
  b.slot(automaton_slot_name, grid, {automaton_slot_name, true});
  for (const auto& [name, g] : old.grids()) b.grid(name, g);
  for (const Slot& s : old.slots()) b.slot(s.name, s.grid_name, {s.group, s.primed});
  for (const auto& [host, guest] : old.interleaved()) b.interleave(host, guest);
  for (const auto& [group, axes] : old.axis_orders()) b.axis_order(group, axes);
  return b.build(context);
}

}  // namespace

AutomatonProduct automaton_product(const NcsModel& model, const OmegaAutomaton& automaton,
                                   const std::vector<std::pair<std::string, Set>>& propositions, Context& context) {
  if (propositions.size() != automaton.propositions().size())
    throw Error(fmt::format("the automaton reads {} propositions; {} sets were given", automaton.propositions().size(),
                            propositions.size()),
                ErrorCategory::internal);
  const Layout& old = *model.layout;
  AutomatonProduct out;
  out.memory = 0;
  const auto moved = [](std::size_t slot) { return slot + 1; };  // the memory slot comes first
  NcsModel& m = out.model;
  m.layout = layout_with_memory(old, automaton.states(), context);
  const Layout& l = *m.layout;

  // The structure, one slot further, plus the memory.
  static_cast<NcsStructure&>(m) = static_cast<const NcsStructure&>(model);
  m.state.clear();
  m.state.push_back(out.memory);
  for (std::size_t s : model.state) m.state.push_back(moved(s));
  m.input = moved(model.input);
  for (auto& s : m.fresh) s = moved(s);
  m.fresh.push_back(out.memory);
  for (auto& [source, target] : m.shift) source = moved(source), target = moved(target);
  m.plant_state = moved(model.plant_state);
  for (SlotDeclaration& d : m.slots) {
    d.slot = moved(d.slot);
    if (d.flagged) d.flagged = moved(*d.flagged);
  }
  m.slots.push_back({out.memory,
                     SlotRole::memory,
                     0,
                     std::nullopt,
                     Channel::none,
                     {InitialValue::Kind::code, {automaton.initial()}}});
  if (m.execution) {
    for (Observation& o : m.execution->observations) o.slot = moved(o.slot);
  }

  // The BDDs, renamed slot by slot (the relative order is kept: a relabelling).
  std::vector<std::pair<SlotRef, SlotRef>> map;
  for (std::size_t s = 0; s < old.slots().size(); ++s) {
    map.push_back({{s, Copy::current}, {moved(s), Copy::current}});
    if (old.slot(s).primed) map.push_back({{s, Copy::next}, {moved(s), Copy::next}});
  }
  for (const bdd& part : model.valid_parts) m.valid_parts.push_back(transfer(part, old, l, map));
  m.valid_parts.push_back(l.valid(SlotRef{out.memory, Copy::current}));

  // The label of x for every letter, then per automaton state the targets.
  const SlotRef x{m.plant_state, Copy::current};
  std::vector<bdd> holds;
  for (const auto& [name, set] : propositions) {
    if (set.space().size() != 1 || !(set.layout()->slot(set.space()[0].slot).grid == l.slot(x.slot).grid))
      throw Error(fmt::format("proposition '{}' is no set of the model's plant states", name));
    holds.push_back(transfer(set.function(), *set.layout(), l, {{set.space()[0], x}}));
  }
  std::vector<bdd> label(automaton.letters(), bddtrue);
  for (Letter letter = 0; letter < automaton.letters(); ++letter) {
    for (std::size_t p = 0; p < holds.size(); ++p) label[letter] &= (letter >> p & 1U) != 0 ? holds[p] : !holds[p];
  }
  const SlotRef q_now{out.memory, Copy::current}, q_next{out.memory, Copy::next};
  const auto code = [&](SlotRef ref, std::size_t q) {
    const std::uint64_t index = q;
    return l.point(ref, std::span<const std::uint64_t>(&index, 1));
  };
  bdd memory_step = bddfalse;
  out.marks.assign(automaton.mark_count(), bddfalse);
  for (std::size_t q = 0; q < automaton.states(); ++q) {
    std::map<std::size_t, bdd> to;
    std::vector<bdd> marked(automaton.mark_count(), bddfalse);
    for (Letter letter = 0; letter < automaton.letters(); ++letter) {
      auto [it, added] = to.try_emplace(automaton.next(q, letter), bddfalse);
      it->second |= label[letter];
      const MarkSet marks = automaton.marks(q, letter);
      for (unsigned k = 0; k < automaton.mark_count(); ++k) {
        if ((marks >> k & 1U) != 0) marked[k] |= label[letter];
      }
    }
    bdd moves = bddfalse;
    for (const auto& [target, when] : to) moves |= code(q_next, target) & when;
    const bdd here = code(q_now, q);
    out.in_state.push_back(here);
    memory_step |= here & moves;
    for (unsigned k = 0; k < automaton.mark_count(); ++k) out.marks[k] |= here & marked[k];
  }
  m.step = transfer(model.step, old, l, map) & memory_step;
  return out;
}

ControlledModel controlled_model(const Controller& controller, const NcsModel& model, Context& context) {
  const auto& automaton = controller.acceptance.automaton;
  if (!automaton) return {model, rebase(controller, model.layout)};
  const OmegaAutomaton a = read_hoa(automaton->hoa, "the controller's specification automaton");
  ControlledModel out{automaton_product(model, a, automaton->propositions, context).model, {}};
  out.controller = rebase(controller, out.model.layout);
  return out;
}

}  // namespace sense
