#include <sense/error.hpp>
#include <sense/set.hpp>

#include "detail/bdd_walk.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace sense {
namespace {

bool space_contains(const Space& space, SlotRef r) { return std::find(space.begin(), space.end(), r) != space.end(); }

// The component (slot copy, axis) list of a space, with each component's
// variables (LSB first).
struct Component {
  std::uint64_t size;
  std::vector<int> vars;
};

std::vector<Component> components_of(const Layout& layout, const Space& space) {
  std::vector<Component> out;
  for (const SlotRef& r : space) {
    for (const Domain& d : layout.slot(r.slot).domains) out.push_back({d.size, d.vars(r.copy)});
  }
  return out;
}

}  // namespace

Set::Set(std::shared_ptr<const Layout> layout, Space space, bdd function)
    : layout_(std::move(layout)), space_(std::move(space)) {
  if (!layout_) throw Error("a set needs a layout", ErrorCategory::internal);
  for (std::size_t i = 0; i < space_.size(); ++i) {
    for (std::size_t j = i + 1; j < space_.size(); ++j) {
      if (space_[i] == space_[j]) throw Error("a space lists a slot copy twice", ErrorCategory::internal);
    }
  }
  const bdd cube = layout_->cube(space_);
  // bdd_support gives bddfalse for constants, otherwise the cube of the support.
  const bdd support = bdd_support(function);
  if (support != bddfalse && bdd_exist(support, cube) != bddtrue) {
    throw Error(fmt::format("internal: a set over ({}) depends on variables outside it", layout_->describe(space_)),
                ErrorCategory::internal);
  }
  // Invariant: a set holds valid codes only.
  fn_ = function & layout_->valid(space_);
}

Set Set::raw(std::shared_ptr<const Layout> layout, Space space, bdd function) {
  Set s(layout, space, bddfalse);
  const bdd support = bdd_support(function);
  if (support != bddfalse && bdd_exist(support, layout->cube(space)) != bddtrue) {
    throw Error("internal: a raw set depends on variables outside its space", ErrorCategory::internal);
  }
  s.fn_ = function;
  s.raw_ = true;
  return s;
}

std::optional<Set> Set::of_valid_codes(std::shared_ptr<const Layout> layout, Space space, bdd function) {
  if ((function & !layout->valid(space)) != bddfalse) return std::nullopt;
  Set s(std::move(layout), std::move(space), bddfalse);
  s.fn_ = function;
  return s;
}

Set Set::empty(std::shared_ptr<const Layout> layout, Space space) {
  return Set(std::move(layout), std::move(space), bddfalse);
}

Set Set::all(std::shared_ptr<const Layout> layout, Space space) {
  return Set(std::move(layout), std::move(space), bddtrue);
}

Set Set::point(std::shared_ptr<const Layout> layout, Space space, std::span<const std::uint64_t> element) {
  bdd f = bddtrue;
  std::size_t offset = 0;
  for (const SlotRef& r : space) {
    const std::size_t n = layout->slot(r.slot).domains.size();
    if (offset + n > element.size()) throw Error("element too short for its space");
    f &= layout->point(r, element.subspan(offset, n));
    offset += n;
  }
  if (offset != element.size()) throw Error("element too long for its space");
  return Set(std::move(layout), std::move(space), f);
}

Set Set::box(std::shared_ptr<const Layout> layout, Space space, std::span<const std::uint64_t> lo,
             std::span<const std::uint64_t> hi) {
  bdd f = bddtrue;
  std::size_t offset = 0;
  for (const SlotRef& r : space) {
    const std::size_t n = layout->slot(r.slot).domains.size();
    if (offset + n > lo.size() || offset + n > hi.size()) throw Error("box bounds too short for its space");
    f &= layout->box(r, lo.subspan(offset, n), hi.subspan(offset, n));
    offset += n;
  }
  if (offset != lo.size() || offset != hi.size()) throw Error("box bounds too long for its space");
  return Set(std::move(layout), std::move(space), f);
}

std::size_t Set::axes() const noexcept {
  std::size_t n = 0;
  for (const SlotRef& r : space_) n += layout_->slot(r.slot).domains.size();
  return n;
}

bool Set::is_empty() const { return fn_ == bddfalse; }

bool Set::contains(std::span<const std::uint64_t> element) const {
  return !(Set::point(layout_, space_, element) & *this).is_empty();
}

std::size_t Set::nodes() const { return static_cast<std::size_t>(bdd_nodecount(fn_)); }

Count Set::count() const { return count_assignments(fn_, layout_->vars(space_)); }

Count count_assignments(const bdd& f, std::span<const int> vars) {
  return detail::count_minterms(f, detail::sort_by_level(vars));
}

void Set::for_each(const std::function<bool(const Element&)>& visit) const {
  const std::vector<Component> comps = components_of(*layout_, space_);
  // rest[c]: the cube of the variables of components after c.
  std::vector<bdd> rest(comps.size() + 1, bddtrue);
  for (std::size_t c = comps.size(); c-- > 0;) {
    std::vector<int> v = comps[c].vars;
    std::sort(v.begin(), v.end());
    rest[c] = rest[c + 1] & bdd_makeset(v.data(), static_cast<int>(v.size()));
  }
  Element e(comps.size(), 0);
  // Lexicographic order: the values of component c present in f come out of
  // its projection in increasing order, because an axis's bits are ordered
  // most significant first; each value's cofactor is enumerated recursively.
  std::function<bool(const bdd&, std::size_t)> rec = [&](const bdd& f, std::size_t c) -> bool {
    if (f == bddfalse) return true;
    if (c == comps.size()) return visit(e);
    const bdd projection = bdd_exist(f, rest[c + 1]);
    const std::vector<int> sorted = detail::sort_by_level(comps[c].vars);
    // bit j (weight 2^j) of the value is comps[c].vars[j].
    std::vector<int> weight_of_position(sorted.size());
    for (std::size_t p = 0; p < sorted.size(); ++p) {
      const auto it = std::find(comps[c].vars.begin(), comps[c].vars.end(), sorted[p]);
      weight_of_position[p] = static_cast<int>(it - comps[c].vars.begin());
    }
    bool go_on = true;
    detail::for_each_minterm(projection, sorted, [&](const std::vector<std::uint8_t>& bits) {
      std::uint64_t value = 0;
      bdd cofactor_cube = bddtrue;
      for (std::size_t p = 0; p < bits.size(); ++p) {
        value |= std::uint64_t{bits[p]} << weight_of_position[p];
        cofactor_cube &= bits[p] ? bdd_ithvar(sorted[p]) : bdd_nithvar(sorted[p]);
      }
      e[c] = value;
      go_on = rec(bdd_restrict(f, cofactor_cube), c + 1);
      return go_on;
    });
    return go_on;
  };
  rec(fn_, 0);
}

std::vector<Element> Set::elements(std::size_t limit) const {
  std::vector<Element> out;
  if (limit == 0) return out;
  for_each([&](const Element& e) {
    out.push_back(e);
    return out.size() < limit;
  });
  return out;
}

void Set::require_same_space(const Set& other, const char* op) const {
  if (layout_ != other.layout_ || space_ != other.space_) {
    throw Error(fmt::format("internal: '{}' of sets over different spaces ({} and {})", op, layout_->describe(space_),
                            other.layout_->describe(other.space_)),
                ErrorCategory::internal);
  }
}

Set Set::operator|(const Set& other) const {
  require_same_space(other, "|");
  return Set(layout_, space_, fn_ | other.fn_);
}

Set Set::operator&(const Set& other) const {
  require_same_space(other, "&");
  return Set(layout_, space_, fn_ & other.fn_);
}

Set Set::operator-(const Set& other) const {
  require_same_space(other, "-");
  return Set(layout_, space_, fn_ & !other.fn_);
}

Set Set::complement() const { return Set(layout_, space_, !fn_); }

bool Set::operator==(const Set& other) const {
  return layout_ == other.layout_ && space_ == other.space_ && fn_ == other.fn_;
}

Set Set::exists(const Space& slots) const {
  Space rest;
  for (const SlotRef& r : space_) {
    if (!space_contains(slots, r)) rest.push_back(r);
  }
  return Set(layout_, rest, bdd_exist(fn_, layout_->cube(slots)));
}

Set Set::forall(const Space& slots) const {
  Space rest;
  for (const SlotRef& r : space_) {
    if (!space_contains(slots, r)) rest.push_back(r);
  }
  // Over valid codes only: an invalid code of a quantified slot is no witness against f.
  return Set(layout_, rest, bdd_forall(layout_->valid(slots) >> fn_, layout_->cube(slots)));
}

Set Set::rename(const std::vector<std::pair<SlotRef, SlotRef>>& map) const {
  Space renamed = space_;
  for (SlotRef& r : renamed) {
    for (const auto& [from, to] : map) {
      if (r == from) {
        r = to;
        break;
      }
    }
  }
  return Set(layout_, renamed, layout_->renaming(map).apply(fn_));
}

Set Set::product(const Set& other) const {
  if (layout_ != other.layout_) throw Error("internal: product of sets of different layouts", ErrorCategory::internal);
  Space joined = space_;
  for (const SlotRef& r : other.space_) {
    if (!space_contains(joined, r)) joined.push_back(r);
  }
  return Set(layout_, joined, fn_ & other.fn_);
}

}  // namespace sense
