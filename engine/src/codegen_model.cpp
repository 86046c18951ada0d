#include <sense/codegen_model.hpp>
#include <sense/error.hpp>

#include "detail/netlist_builder.hpp"

#include <fmt/format.h>

#include <bit>
#include <functional>
#include <unordered_map>

namespace sense {
namespace {

// Selects per_mode[m] by the mode bits (inputs first_input.., LSB first);
// codes beyond the last mode are don't-cares and take a neighbour's function.
BooleanNetlist::Ref select_by_mode(BooleanNetlist& n, std::size_t first_input, std::size_t mode_bits,
                                   const std::vector<BooleanNetlist::Ref>& per_mode) {
  std::function<BooleanNetlist::Ref(int, std::size_t)> build = [&](int b, std::size_t v) -> BooleanNetlist::Ref {
    if (b < 0) return per_mode.at(v);
    const BooleanNetlist::Ref low = build(b - 1, v);
    const std::size_t hv = v + (std::size_t{1} << b);
    if (hv >= per_mode.size()) return low;
    return n.mux(static_cast<std::uint32_t>(first_input + static_cast<std::size_t>(b)), low, build(b - 1, hv));
  };
  return build(static_cast<int>(mode_bits) - 1, 0);
}

}  // namespace

std::vector<bool> CodegenModel::encode(const Element& state, std::size_t mode) const {
  std::vector<bool> out(input_bits(), false);
  std::size_t component = 0;
  for (const CodegenSlot& s : slots) {
    for (const CodegenAxis& a : s.axes) {
      const std::uint64_t k = state.at(component++);
      for (int j = 0; j < a.bits; ++j) out[a.first_bit + static_cast<std::size_t>(j)] = ((k >> j) & 1) != 0;
    }
  }
  for (std::size_t j = 0; j < mode_bits; ++j) out[state_bits + j] = ((mode >> j) & 1) != 0;
  return out;
}

std::uint64_t CodegenModel::action_index(const Element& action) const {
  std::uint64_t index = 0, weight = 1;
  for (std::size_t a = 0; a < action_axes.size(); ++a) {
    index += action.at(a) * weight;
    weight *= action_axes[a].points;
  }
  return index;
}

CodegenModel make_codegen_model(const Controller& controller, DeterminizationPolicy policy, std::uint64_t seed) {
  if (controller.domain == bddfalse) {
    throw Error("the controller's domain is empty: there is no state to generate code for (did synthesis fail?)");
  }
  auto det = std::make_shared<Controller>(determinize(controller, policy, seed));
  const Layout& layout = *controller.layout;
  CodegenModel m;
  m.admissible = std::make_shared<Controller>(controller);
  m.policy = det->policy;
  m.domain_states = controller.domain_size();
  m.provenance = controller.provenance;
  m.modes = controller.modes.size();
  m.mode_bits = m.modes > 1 ? static_cast<std::size_t>(std::bit_width(m.modes - 1)) : 0;
  for (const ControllerMode& mode : controller.modes) m.mode_targets.push_back(mode.target);

  // State slots and their bits, in state order.
  std::unordered_map<int, std::uint32_t> input_of;
  std::size_t bit = 0;
  for (const SlotRef& ref : controller.state) {
    const Slot& slot = layout.slot(ref.slot);
    CodegenSlot s;
    s.name = slot.name;
    for (std::size_t a = 0; a < slot.domains.size(); ++a) {
      const Axis& g = slot.grid.axis(a);
      const Domain& d = slot.domains[a];
      s.axes.push_back({g.first, g.eta, g.points, g.bits, bit});
      for (int v : d.current) input_of.emplace(v, static_cast<std::uint32_t>(bit++));
    }
    m.slots.push_back(std::move(s));
  }
  m.state_bits = bit;
  // Packet flags fold into the slot they flag (the user passes a `waiting` bit for it).
  auto find = [&](std::size_t slot) -> std::size_t {
    for (std::size_t i = 0; i < controller.state.size(); ++i) {
      if (controller.state[i].slot == slot) return i;
    }
    throw Error(
        fmt::format("internal: slot {} of the controller's structure is outside its state", layout.slot(slot).name),
        ErrorCategory::internal);
  };
  for (const SlotDeclaration& d : controller.ncs.slots) {
    if (d.role != SlotRole::packet_flag) continue;
    const std::size_t flag = find(d.slot);
    m.slots[flag].is_flag = true;
    m.slots[find(*d.flagged)].flag = flag;
  }
  for (std::size_t i = 0; i < m.slots.size(); ++i) {
    if (m.slots[i].is_flag) continue;
    m.fields.push_back({i, m.state_values, m.slots[i].flag.has_value()});
    m.state_values += m.slots[i].axes.size();
  }

  // The action.
  const Slot& input = layout.slot(controller.input);
  m.action_name = input.name;
  std::size_t abit = 0;
  for (const Axis& g : input.grid.axes()) {
    m.action_axes.push_back({g.first, g.eta, g.points, g.bits, abit});
    abit += static_cast<std::size_t>(g.bits);
    m.action_points *= g.points;
  }
  m.action_bits = abit;

  // The boolean functions.
  m.netlist = BooleanNetlist(m.input_bits());
  detail::NetlistBuilder builder(m.netlist, input_of);
  const bdd action_cube = layout.cube({{controller.input, Copy::current}});
  std::vector<std::vector<BooleanNetlist::Ref>> bits(m.action_bits), advance(1);
  // The care set of the simplification, without the variables that no pairs or switching set
  // reads (the history slots): BuDDy's bdd_simplify may bring in variables of the care set,
  // and the actions should read only what the controller reads.
  bdd read = bdd_support(action_cube);
  for (std::size_t k = 0; k < m.modes; ++k) {
    read &= bdd_support(det->modes[k].pairs);
    if (m.dynamic()) read &= bdd_support(controller.modes[k].advance);
  }
  bdd unread = bddtrue;
  for (int v : layout.vars(controller.state)) {
    if (bdd_exist(read, bdd_ithvar(v)) == read) unread &= bdd_ithvar(v);
  }
  const bdd care = bdd_exist(controller.domain, unread);
  for (std::size_t k = 0; k < m.modes; ++k) {
    // Not conjoined with the domain: the functions matter on the domain only (simplified with it
    // as the care set below), and the domain reads the history slots through C, which the
    // actions never need (a lookup table can then leave them out of its index).
    const bdd& pairs = det->modes[k].pairs;
    for (const Domain& d : input.domains) {
      for (std::size_t j = 0; j < d.current.size(); ++j) {
        const bdd f = bdd_simplify(bdd_exist(pairs & bdd_ithvar(d.current[j]), action_cube), care);
        bits[m.action_axes[d.axis].first_bit + j].push_back(builder.convert(f));
      }
    }
    if (m.dynamic()) advance[0].push_back(builder.convert(bdd_simplify(controller.modes[k].advance, care)));
  }
  for (std::size_t j = 0; j < m.action_bits; ++j) {
    m.netlist.add_output(fmt::format("a{}", j), select_by_mode(m.netlist, m.state_bits, m.mode_bits, bits[j]));
  }
  m.netlist.add_output("valid", builder.convert(controller.domain));
  if (m.dynamic()) m.netlist.add_output("advance", select_by_mode(m.netlist, m.state_bits, m.mode_bits, advance[0]));
  m.deterministic = std::move(det);
  return m;
}

}  // namespace sense
