#pragma once
// Domains (meta-variables) and the Layout of a model: its named slots, the BDD
// variables of every slot, and the variable order.
//
// A slot is a vector-valued variable on a grid (the plant state x, the input
// u, an NCS slot x2, a delay counter...). Each grid axis of a slot is a Domain
// with `bits` BDD variables for its current copy and, for primed slots, as many
// for its next copy. The order (DESIGN.md 4.0) is chosen here and nowhere else:
// slot groups in order of first appearance (states before inputs); inside a
// group, axis by axis, bits most significant first, and for each bit every slot
// of the group, next copy above current copy (x1', x1, x2', x2, ...).
#include <sense/bdd.hpp>
#include <sense/export.hpp>
#include <sense/grid.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace sense {

class Context;

enum class Copy : std::uint8_t { current = 0, next = 1 };

struct Domain {
  std::size_t slot = 0;
  std::size_t axis = 0;
  std::uint64_t size = 0;  // valid codes 0 .. size-1
  int bits = 0;
  std::vector<int> current;  // BDD variable of bit j (weight 2^j)
  std::vector<int> next;  // empty unless the slot is primed
  const std::vector<int>& vars(Copy c) const { return c == Copy::current ? current : next; }
};

struct Slot {
  std::string name;
  std::string group;
  std::string grid_name;
  Grid grid;
  bool primed = false;
  std::vector<Domain> domains;  // one per grid axis
};

// One BDD variable of the layout, in order (position 0 is the top variable).
struct Variable {
  std::size_t slot = 0;
  std::size_t axis = 0;
  int bit = 0;
  Copy copy = Copy::current;
  bool operator==(const Variable&) const = default;
};

// A slot in one of its copies; a Space is the ordered list of slot copies a
// set or relation ranges over.
struct SlotRef {
  std::size_t slot = 0;
  Copy copy = Copy::current;
  bool operator==(const SlotRef&) const = default;
};
using Space = std::vector<SlotRef>;

// A renaming of BDD variables (RAII over a bddPair).
class SENSE_API Renaming {
 public:
  Renaming() = default;
  bdd apply(const bdd& f) const;
  bool empty() const noexcept { return !pair_; }

 private:
  friend class Layout;
  std::shared_ptr<bddPair> pair_;
};

class SENSE_API Layout {
 public:
  const std::vector<Slot>& slots() const noexcept { return slots_; }
  const Slot& slot(std::size_t i) const { return slots_.at(i); }
  std::optional<std::size_t> find_slot(std::string_view name) const;
  std::size_t slot_index(std::string_view name) const;  // throws sense::Error if absent
  SlotRef ref(std::string_view name, Copy copy = Copy::current) const { return {slot_index(name), copy}; }

  const std::vector<std::pair<std::string, Grid>>& grids() const noexcept { return grids_; }
  const std::vector<Variable>& variables() const noexcept { return variables_; }
  int first_variable() const noexcept { return first_var_; }
  int variable(std::size_t position) const noexcept { return first_var_ + static_cast<int>(position); }
  std::string variable_name(std::size_t position) const;  // e.g. "x'[0].3"
  std::string describe(const Space& space) const;  // e.g. "x, u, x'"
  std::string describe(SlotRef ref) const;

  // BDD variables of a slot copy (all axes, each LSB first) and of a space.
  std::vector<int> vars(SlotRef ref) const;
  std::vector<int> vars(const Space& space) const;
  bdd cube(const Space& space) const;
  // Valid codes only: each axis index below its point count.
  bdd valid(const Space& space) const;
  bdd valid(SlotRef ref) const;
  // About how many BDD nodes valid(space) has, without building it. Axes whose point count is
  // not a power of two are range constraints; k of them whose bits are interleaved (the axis
  // passes of the delay slots) keep up to 2^k comparisons open at once, so the estimate is
  // Σ over such groups of bits * 2^k: exact in shape, within a small factor in size.
  double valid_nodes_estimate(const Space& space) const;

  bdd point(SlotRef ref, std::span<const std::uint64_t> indices) const;
  bdd box(SlotRef ref, std::span<const std::uint64_t> lo, std::span<const std::uint64_t> hi) const;
  // Axis `axis` of `ref` in [lo, hi].
  bdd interval(SlotRef ref, std::size_t axis, std::uint64_t lo, std::uint64_t hi) const;

  // Renames the variables of each `from` slot copy to the `to` slot copy (same grid shape).
  Renaming renaming(const std::vector<std::pair<SlotRef, SlotRef>>& map) const;

  // Group pairs (host, guest) placed axis by axis (LayoutBuilder::interleave).
  const std::vector<std::pair<std::string, std::string>>& interleaved() const noexcept { return interleaved_; }
  // Groups whose axes are placed in another order than 0, 1, ... (LayoutBuilder::axis_order).
  const std::vector<std::pair<std::string, std::vector<std::size_t>>>& axis_orders() const noexcept {
    return axis_orders_;
  }

  // True when both layouts have the same slots, grids and variable table.
  bool same_structure(const Layout& other) const;

 private:
  friend class LayoutBuilder;
  Layout() = default;
  std::vector<std::pair<std::string, Grid>> grids_;
  std::vector<Slot> slots_;
  std::vector<Variable> variables_;
  std::vector<std::pair<std::string, std::string>> interleaved_;
  std::vector<std::pair<std::string, std::vector<std::size_t>>> axis_orders_;
  int first_var_ = 0;
};

struct SlotOptions {
  std::string group;  // empty: the slot's own name
  bool primed = false;  // has a next copy
};

class SENSE_API LayoutBuilder {
 public:
  LayoutBuilder& grid(std::string name, Grid grid);
  LayoutBuilder& slot(std::string name, std::string grid_name, SlotOptions options = {});
  // Places group `guest` axis by axis right after the same axis of group
  // `host` (guest axes beyond the host's dimension after the host), instead
  // of after all of the host: e.g. inputs next to the state axes they drive.
  LayoutBuilder& interleave(std::string host, std::string guest);
  // Places the axes of `group` in the order `axes` (a permutation of its
  // axes) instead of 0, 1, ...; groups interleaved with it follow its axes.
  // E.g. (x_r1, y_r1, x_r2, y_r2) as 0, 2, 1, 3 puts the axes that obstacles
  // compare next to each other.
  LayoutBuilder& axis_order(std::string group, std::vector<std::size_t> axes);
  // The action slot `a` and the sent actions <prefix>1 .. <prefix>sent (newest first) over
  // grid `grid_name`, as every rule with sent actions places them. `interleaved`: one group
  // "u" (interleave it with the states' group to place it axis by axis). Otherwise below
  // everything declared before, the oldest first, each slot's bits together, `a` at the
  // bottom: the plant step reads the state with the oldest action, and the controllable
  // predecessor quantifies `a` last (Vehi's reach at (2,2): 46 s → 1.8 s against the slots'
  // bits interleaved; docs/performance.md, "Sent actions oldest first").
  LayoutBuilder& actions(const std::string& grid_name, const std::string& prefix, std::size_t sent, bool interleaved);
  // Computes the order and allocates the variables in `context`.
  std::shared_ptr<const Layout> build(Context& context) const;
  // The variable table the layout would have, without allocating anything.
  std::vector<Variable> order() const;

 private:
  struct PendingSlot {
    std::string name;
    std::string grid_name;
    SlotOptions options;
  };
  const Grid& find_grid(const std::string& name) const;
  std::vector<std::pair<std::string, Grid>> grids_;
  std::vector<PendingSlot> slots_;
  std::vector<std::pair<std::string, std::string>> interleaved_;
  std::vector<std::pair<std::string, std::vector<std::size_t>>> axis_orders_;
};

}  // namespace sense
