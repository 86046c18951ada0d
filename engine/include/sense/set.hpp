#pragma once
// Set: a BDD over a Space (an ordered list of slot copies of one layout), e.g.
// plant states {x}, state-input pairs {x, u}, or a relation's full space
// {x, u, x'}. Only valid grid codes are ever elements: complements and counts
// are taken relative to the valid codes of the space.
#include <sense/bdd.hpp>
#include <sense/count.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace sense {

// One element: the grid indices of every axis of every slot copy of the space,
// in space order (slot by slot, axis by axis).
using Element = std::vector<std::uint64_t>;

class SENSE_API Set {
 public:
  Set(std::shared_ptr<const Layout> layout, Space space, bdd function);

  // A set that keeps codes beyond the grid points: SENSE-compatible models
  // count over all codes of their variables. Operations on it give ordinary sets.
  static Set raw(std::shared_ptr<const Layout> layout, Space space, bdd function);
  bool is_raw() const noexcept { return raw_; }
  // A function its caller knows to depend on the space only (a file's nodes,
  // checked as read) that should hold valid codes only: checked, which costs
  // far less than the conjunction of the constructor (no node is created).
  // Nothing when it holds other codes.
  static std::optional<Set> of_valid_codes(std::shared_ptr<const Layout> layout, Space space, bdd function);

  static Set empty(std::shared_ptr<const Layout> layout, Space space);
  static Set all(std::shared_ptr<const Layout> layout, Space space);  // every valid element
  // A single element, given as indices over the whole space.
  static Set point(std::shared_ptr<const Layout> layout, Space space, std::span<const std::uint64_t> element);
  // A box of indices [lo, hi] over the whole space.
  static Set box(std::shared_ptr<const Layout> layout, Space space, std::span<const std::uint64_t> lo,
                 std::span<const std::uint64_t> hi);

  const std::shared_ptr<const Layout>& layout() const noexcept { return layout_; }
  const Space& space() const noexcept { return space_; }
  const bdd& function() const noexcept { return fn_; }
  std::size_t axes() const noexcept;  // length of an Element

  bool is_empty() const;
  bool contains(std::span<const std::uint64_t> element) const;
  std::size_t nodes() const;
  Count count() const;  // exact, over valid codes only

  // Elements in lexicographic order of their indices; stops after `limit`.
  std::vector<Element> elements(std::size_t limit = SIZE_MAX) const;
  // Visits elements in lexicographic order until the visitor returns false.
  void for_each(const std::function<bool(const Element&)>& visit) const;

  Set operator|(const Set& other) const;
  Set operator&(const Set& other) const;
  Set operator-(const Set& other) const;
  Set complement() const;  // relative to the valid codes
  bool operator==(const Set& other) const;

  // Quantifies the listed slot copies away; the result's space omits them.
  Set exists(const Space& slots) const;
  Set forall(const Space& slots) const;
  // Renames slot copies (same grid shape); the result's space is renamed alike.
  Set rename(const std::vector<std::pair<SlotRef, SlotRef>>& map) const;
  // Conjunction with a set over other slot copies: the space is the union.
  Set product(const Set& other) const;

 private:
  void require_same_space(const Set& other, const char* op) const;
  std::shared_ptr<const Layout> layout_;
  Space space_;
  bdd fn_;
  bool raw_ = false;
};

// Exact number of satisfying assignments of f over the variables `vars`
// (support(f) must lie inside vars; throws sense::Error otherwise).
SENSE_API Count count_assignments(const bdd& f, std::span<const int> vars);

}  // namespace sense
