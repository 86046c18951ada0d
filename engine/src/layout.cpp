#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/layout.hpp>
#include <sense/log.hpp>
#include <sense/memory.hpp>

#include "detail/slot_pairs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace sense {

bdd Renaming::apply(const bdd& f) const {
  if (!pair_) return f;
  return bdd_replace(f, pair_.get());
}

std::optional<std::size_t> Layout::find_slot(std::string_view name) const {
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i].name == name) return i;
  }
  return std::nullopt;
}

std::size_t Layout::slot_index(std::string_view name) const {
  if (const auto i = find_slot(name)) return *i;
  std::string known;
  for (const Slot& s : slots_) known += (known.empty() ? "" : ", ") + s.name;
  throw Error(fmt::format("the layout has no slot '{}' (slots: {})", name, known));
}

std::string Layout::variable_name(std::size_t position) const {
  const Variable& v = variables_.at(position);
  return fmt::format("{}{}[{}].{}", slots_[v.slot].name, v.copy == Copy::next ? "'" : "", v.axis, v.bit);
}

std::string Layout::describe(SlotRef ref) const {
  return slots_.at(ref.slot).name + (ref.copy == Copy::next ? "'" : "");
}

std::string Layout::describe(const Space& space) const {
  std::string out;
  for (const SlotRef& r : space) out += (out.empty() ? "" : ", ") + describe(r);
  return out;
}

std::vector<int> Layout::vars(SlotRef ref) const {
  const Slot& s = slots_.at(ref.slot);
  if (ref.copy == Copy::next && !s.primed) throw Error(fmt::format("slot '{}' has no next copy", s.name));
  std::vector<int> out;
  for (const Domain& d : s.domains) {
    const auto& v = d.vars(ref.copy);
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

std::vector<int> Layout::vars(const Space& space) const {
  std::vector<int> out;
  for (const SlotRef& r : space) {
    const auto v = vars(r);
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

bdd Layout::cube(const Space& space) const {
  std::vector<int> v = vars(space);
  if (v.empty()) return bddtrue;
  std::sort(v.begin(), v.end());
  return bdd_makeset(v.data(), static_cast<int>(v.size()));
}

bdd Layout::interval(SlotRef ref, std::size_t axis, std::uint64_t lo, std::uint64_t hi) const {
  const Slot& s = slots_.at(ref.slot);
  const Domain& d = s.domains.at(axis);
  const auto& v = d.vars(ref.copy);
  if (v.empty()) throw Error(fmt::format("slot '{}' has no next copy", s.name));
  if (lo > hi || hi >= d.size) return bddfalse;
  // Comparators built from the least significant bit up: ge_j says that bits
  // 0..j of the index are >= those of lo, le_j likewise for hi.
  bdd ge = bddtrue, le = bddtrue;
  for (int j = 0; j < d.bits; ++j) {
    const bdd x = bdd_ithvar(v[j]);
    ge = ((lo >> j) & 1) ? (x & ge) : (x | ge);
    le = ((hi >> j) & 1) ? ((!x) | le) : ((!x) & le);
  }
  return ge & le;
}

bdd Layout::valid(SlotRef ref) const {
  const Slot& s = slots_.at(ref.slot);
  bdd out = bddtrue;
  for (std::size_t a = 0; a < s.domains.size(); ++a) {
    const Domain& d = s.domains[a];
    if (d.size < (std::uint64_t{1} << d.bits)) out &= interval(ref, a, 0, d.size - 1);
  }
  return out;
}

bdd Layout::valid(const Space& space) const {
  bdd out = bddtrue;
  for (const SlotRef& r : space) out &= valid(r);
  return out;
}

double Layout::valid_nodes_estimate(const Space& space) const {
  struct Range {
    int top, bottom, bits;
  };
  std::vector<Range> ranges;
  for (const SlotRef& r : space) {
    for (const Domain& d : slots_.at(r.slot).domains) {
      const std::vector<int>& v = d.vars(r.copy);
      if (v.empty() || d.size >= (std::uint64_t{1} << d.bits)) continue;
      int top = bdd_var2level(v[0]), bottom = top;
      for (int var : v) top = std::min(top, bdd_var2level(var)), bottom = std::max(bottom, bdd_var2level(var));
      ranges.push_back({top, bottom, d.bits});
    }
  }
  std::sort(ranges.begin(), ranges.end(), [](const Range& a, const Range& b) { return a.top < b.top; });
  double nodes = 1;
  for (std::size_t i = 0; i < ranges.size();) {  // groups of overlapping level ranges
    std::size_t j = i;
    int bottom = ranges[i].bottom, bits = 0;
    for (; j < ranges.size() && ranges[j].top <= bottom; ++j) {
      bottom = std::max(bottom, ranges[j].bottom);
      bits = std::max(bits, ranges[j].bits);
    }
    nodes += static_cast<double>(bits) * std::ldexp(1.0, static_cast<int>(std::min<std::size_t>(j - i, 1000)));
    i = j;
  }
  return nodes;
}

bdd Layout::point(SlotRef ref, std::span<const std::uint64_t> indices) const {
  const Slot& s = slots_.at(ref.slot);
  if (indices.size() != s.domains.size()) {
    throw Error(fmt::format("slot '{}' has {} axes, got {} indices", s.name, s.domains.size(), indices.size()));
  }
  bdd out = bddtrue;
  for (std::size_t a = 0; a < s.domains.size(); ++a) {
    const Domain& d = s.domains[a];
    if (indices[a] >= d.size) return bddfalse;
    const auto& v = d.vars(ref.copy);
    if (v.empty()) throw Error(fmt::format("slot '{}' has no next copy", s.name));
    for (int j = d.bits - 1; j >= 0; --j) {
      out &= ((indices[a] >> j) & 1) ? bdd_ithvar(v[j]) : bdd_nithvar(v[j]);
    }
  }
  return out;
}

bdd Layout::box(SlotRef ref, std::span<const std::uint64_t> lo, std::span<const std::uint64_t> hi) const {
  const Slot& s = slots_.at(ref.slot);
  if (lo.size() != s.domains.size() || hi.size() != s.domains.size()) {
    throw Error(fmt::format("slot '{}' has {} axes, got a box of {} and {} bounds", s.name, s.domains.size(), lo.size(),
                            hi.size()));
  }
  bdd out = bddtrue;
  for (std::size_t a = 0; a < s.domains.size(); ++a) out &= interval(ref, a, lo[a], hi[a]);
  return out;
}

Renaming Layout::renaming(const std::vector<std::pair<SlotRef, SlotRef>>& map) const {
  std::vector<int> from_vars, to_vars;
  detail::slot_variable_pairs(*this, *this, map, from_vars, to_vars);
  Renaming r;
  if (from_vars.empty()) return r;
  bddPair* p = bdd_newpair();
  if (!p) throw Error("cannot allocate a BDD renaming", ErrorCategory::resource);
  r.pair_ = std::shared_ptr<bddPair>(p, [](bddPair* q) {
    if (bdd_isrunning()) bdd_freepair(q);  // bdd_done frees all pairs itself
  });
  bdd_setpairs(p, from_vars.data(), to_vars.data(), static_cast<int>(from_vars.size()));
  return r;
}

bool Layout::same_structure(const Layout& other) const {
  if (grids_ != other.grids_ || variables_ != other.variables_ || slots_.size() != other.slots_.size()) return false;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const Slot& a = slots_[i];
    const Slot& b = other.slots_[i];
    if (a.name != b.name || a.group != b.group || a.grid_name != b.grid_name || a.primed != b.primed) return false;
  }
  return true;
}

LayoutBuilder& LayoutBuilder::grid(std::string name, Grid grid) {
  for (const auto& [n, g] : grids_) {
    if (n == name) throw Error(fmt::format("grid '{}' is defined twice", name), ErrorCategory::internal);
  }
  if (grid.dimension() == 0) throw Error(fmt::format("grid '{}' has no dimension", name), ErrorCategory::internal);
  grids_.emplace_back(std::move(name), std::move(grid));
  return *this;
}

LayoutBuilder& LayoutBuilder::slot(std::string name, std::string grid_name, SlotOptions options) {
  if (name.empty()) throw Error("a slot needs a name", ErrorCategory::internal);
  for (const PendingSlot& s : slots_) {
    if (s.name == name) throw Error(fmt::format("slot '{}' is defined twice", name), ErrorCategory::internal);
  }
  find_grid(grid_name);
  if (options.group.empty()) options.group = name;
  slots_.push_back({std::move(name), std::move(grid_name), std::move(options)});
  return *this;
}

const Grid& LayoutBuilder::find_grid(const std::string& name) const {
  for (const auto& [n, g] : grids_) {
    if (n == name) return g;
  }
  throw Error(fmt::format("no grid named '{}'", name), ErrorCategory::internal);
}

std::vector<Variable> LayoutBuilder::order() const {
  std::vector<std::string> groups;
  for (const PendingSlot& s : slots_) {
    if (std::find(groups.begin(), groups.end(), s.options.group) == groups.end()) groups.push_back(s.options.group);
  }
  // Per group, per axis: the variables of that axis (bits MSB first, every member slot per bit, next above current).
  auto blocks_of = [&](const std::string& group) {
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      if (slots_[i].options.group == group) members.push_back(i);
    }
    const std::size_t dims = find_grid(slots_[members.front()].grid_name).dimension();
    for (std::size_t m : members) {
      if (find_grid(slots_[m].grid_name).dimension() != dims) {
        throw Error(fmt::format("slots of group '{}' differ in dimension", group), ErrorCategory::internal);
      }
    }
    std::vector<std::vector<Variable>> blocks(dims);
    for (std::size_t axis = 0; axis < dims; ++axis) {
      int max_bits = 0;
      for (std::size_t m : members) max_bits = std::max(max_bits, find_grid(slots_[m].grid_name).axis(axis).bits);
      for (int bit = max_bits - 1; bit >= 0; --bit) {
        for (std::size_t m : members) {
          if (find_grid(slots_[m].grid_name).axis(axis).bits <= bit) continue;
          if (slots_[m].options.primed) blocks[axis].push_back({m, axis, bit, Copy::next});
          blocks[axis].push_back({m, axis, bit, Copy::current});
        }
      }
    }
    return blocks;
  };
  auto attached_to = [&](const std::string& group) -> const std::string* {
    for (const auto& [host, guest] : interleaved_) {
      if (guest == group && std::find(groups.begin(), groups.end(), host) != groups.end()) return &host;
    }
    return nullptr;
  };
  std::vector<Variable> order;
  for (const std::string& group : groups) {
    if (attached_to(group)) continue;  // placed with its host
    const auto blocks = blocks_of(group);
    std::vector<std::vector<std::vector<Variable>>> guests;
    for (const std::string& g : groups) {
      const std::string* host = attached_to(g);
      if (host && *host == group) guests.push_back(blocks_of(g));
    }
    std::vector<std::size_t> axes(blocks.size());
    for (std::size_t a = 0; a < axes.size(); ++a) axes[a] = a;
    for (const auto& [g, perm] : axis_orders_) {
      if (g != group) continue;
      if (perm.size() != blocks.size()) {
        throw Error(
            fmt::format("the axis order of group '{}' names {} axes; it has {}", group, perm.size(), blocks.size()));
      }
      axes = perm;
    }
    for (std::size_t axis : axes) {
      order.insert(order.end(), blocks[axis].begin(), blocks[axis].end());
      for (const auto& guest : guests) {
        if (axis < guest.size()) order.insert(order.end(), guest[axis].begin(), guest[axis].end());
      }
    }
    for (const auto& guest : guests) {
      for (std::size_t axis = blocks.size(); axis < guest.size(); ++axis) {
        order.insert(order.end(), guest[axis].begin(), guest[axis].end());
      }
    }
  }
  return order;
}

LayoutBuilder& LayoutBuilder::interleave(std::string host, std::string guest) {
  if (host == guest) throw Error("a group cannot be interleaved with itself", ErrorCategory::internal);
  interleaved_.emplace_back(std::move(host), std::move(guest));
  return *this;
}

LayoutBuilder& LayoutBuilder::actions(const std::string& grid_name, const std::string& prefix, std::size_t sent,
                                      bool interleaved) {
  if (interleaved) {
    slot("a", grid_name, {"u", false});
    for (std::size_t i = 1; i <= sent; ++i) slot(prefix + std::to_string(i), grid_name, {"u", true});
    return *this;
  }
  for (std::size_t i = sent; i >= 1; --i) slot(prefix + std::to_string(i), grid_name, {"", true});
  return slot("a", grid_name, {"", false});
}

LayoutBuilder& LayoutBuilder::axis_order(std::string group, std::vector<std::size_t> axes) {
  std::vector<std::size_t> sorted = axes;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (sorted[i] != i) throw Error(fmt::format("the axis order of group '{}' is not a permutation", group));
  }
  axis_orders_.emplace_back(std::move(group), std::move(axes));
  return *this;
}

std::shared_ptr<const Layout> LayoutBuilder::build(Context& context) const {
  if (slots_.empty()) throw Error("a layout needs at least one slot", ErrorCategory::internal);
  std::shared_ptr<Layout> layout(new Layout());
  layout->grids_ = grids_;
  layout->interleaved_ = interleaved_;
  layout->axis_orders_ = axis_orders_;
  layout->variables_ = order();
  for (const PendingSlot& p : slots_) {
    Slot s;
    s.name = p.name;
    s.group = p.options.group;
    s.grid_name = p.grid_name;
    s.grid = find_grid(p.grid_name);
    s.primed = p.options.primed;
    for (std::size_t a = 0; a < s.grid.dimension(); ++a) {
      Domain d;
      d.slot = layout->slots_.size();
      d.axis = a;
      d.size = s.grid.axis(a).points;
      d.bits = s.grid.axis(a).bits;
      d.current.assign(static_cast<std::size_t>(d.bits), -1);
      if (s.primed) d.next.assign(static_cast<std::size_t>(d.bits), -1);
      s.domains.push_back(std::move(d));
    }
    layout->slots_.push_back(std::move(s));
  }
  layout->first_var_ = context.allocate_variables(static_cast<int>(layout->variables_.size()));
  for (std::size_t pos = 0; pos < layout->variables_.size(); ++pos) {
    const Variable& v = layout->variables_[pos];
    Domain& d = layout->slots_[v.slot].domains[v.axis];
    (v.copy == Copy::current ? d.current : d.next)[static_cast<std::size_t>(v.bit)] = layout->variable(pos);
  }
  // Every set of the model holds the valid codes of its slots, so a layout whose valid codes
  // alone cannot fit is refused now, not after an hour of construction (issue 19, finding 8:
  // delays (30,30) on a small robot ran out of memory with no word). 64 bytes a node: BuDDy's
  // 20 and the operation caches and the fixed point's other sets.
  Space all;
  for (std::size_t i = 0; i < layout->slots_.size(); ++i) all.push_back({i, Copy::current});
  const double nodes = layout->valid_nodes_estimate(all);
  require_memory(nodes * 64,
                 fmt::format("a model of {} slots ({} BDD variables), whose valid codes alone take about "
                             "{:.3g} BDD nodes (range constraints of grids that are not powers of two, "
                             "interleaved over the delay slots, double with each slot),",
                             layout->slots_.size(), layout->variables_.size(), nodes));
  if (nodes > 1e7)
    log::info(fmt::format("a model whose valid codes alone take about {:.3g} BDD nodes: this takes minutes", nodes));
  return layout;
}

}  // namespace sense
