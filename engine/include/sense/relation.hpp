#pragma once
// Relation: a transition relation R(from, labels, to') over one layout. `from`
// and `labels` are current copies (e.g. x and u); the successor lives in the
// next copies of the `to` slots (e.g. x'). image/preimage work with sets over
// current copies and rename internally.
#include <sense/bdd.hpp>
#include <sense/count.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>
#include <sense/set.hpp>

#include <memory>
#include <vector>

namespace sense {

class SENSE_API Relation {
 public:
  Relation(std::shared_ptr<const Layout> layout, std::vector<std::size_t> from, std::vector<std::size_t> labels,
           std::vector<std::size_t> to, bdd function);

  const std::shared_ptr<const Layout>& layout() const noexcept { return layout_; }
  const std::vector<std::size_t>& from() const noexcept { return from_; }
  const std::vector<std::size_t>& labels() const noexcept { return labels_; }
  const std::vector<std::size_t>& to() const noexcept { return to_; }
  const bdd& function() const noexcept { return fn_; }

  Space from_space() const;  // from (current)
  Space pair_space() const;  // from, labels (current)
  Space target_space() const;  // to (current): where images live
  Space full_space() const;  // from, labels (current), to (next)

  // Successors of the elements of s; s ranges over some of from ∪ labels.
  Set image(const Set& s) const;
  // State-label pairs with at least one successor in s (s over target_space()).
  Set preimage_pairs(const Set& s) const;
  // States with some label and some successor in s.
  Set preimage(const Set& s) const;
  // State-label pairs that have a successor at all.
  Set domain() const;

  Set as_set() const;  // over full_space()
  Count count() const;  // number of transitions (valid codes only)
  std::size_t nodes() const;

 private:
  std::shared_ptr<const Layout> layout_;
  std::vector<std::size_t> from_, labels_, to_;
  bdd fn_;
  Renaming to_next_, to_current_;
};

}  // namespace sense
