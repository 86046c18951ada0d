#include <sense/error.hpp>
#include <sense/relation.hpp>

#include <fmt/format.h>

namespace sense {
namespace {

Space refs(const std::vector<std::size_t>& slots, Copy copy) {
  Space out;
  for (std::size_t s : slots) out.push_back({s, copy});
  return out;
}

Space concat(Space a, const Space& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace

Relation::Relation(std::shared_ptr<const Layout> layout, std::vector<std::size_t> from, std::vector<std::size_t> labels,
                   std::vector<std::size_t> to, bdd function)
    : layout_(std::move(layout)), from_(std::move(from)), labels_(std::move(labels)), to_(std::move(to)) {
  if (!layout_) throw Error("a relation needs a layout", ErrorCategory::internal);
  std::vector<std::pair<SlotRef, SlotRef>> forward, backward;
  for (std::size_t s : to_) {
    if (!layout_->slot(s).primed) {
      throw Error(fmt::format("relation target slot '{}' has no next copy", layout_->slot(s).name),
                  ErrorCategory::internal);
    }
    forward.push_back({{s, Copy::current}, {s, Copy::next}});
    backward.push_back({{s, Copy::next}, {s, Copy::current}});
  }
  to_next_ = layout_->renaming(forward);
  to_current_ = layout_->renaming(backward);
  fn_ = Set(layout_, full_space(), function).function();
}

Space Relation::from_space() const { return refs(from_, Copy::current); }
Space Relation::pair_space() const { return concat(refs(from_, Copy::current), refs(labels_, Copy::current)); }
Space Relation::target_space() const { return refs(to_, Copy::current); }
Space Relation::full_space() const { return concat(pair_space(), refs(to_, Copy::next)); }

Set Relation::image(const Set& s) const {
  const bdd successors_next = bdd_appex(s.function(), fn_, bddop_and, layout_->cube(pair_space()));
  return Set(layout_, target_space(), to_current_.apply(successors_next));
}

Set Relation::preimage_pairs(const Set& s) const {
  const bdd target_next = to_next_.apply(s.function());
  return Set(layout_, pair_space(), bdd_appex(fn_, target_next, bddop_and, layout_->cube(refs(to_, Copy::next))));
}

Set Relation::preimage(const Set& s) const {
  const bdd target_next = to_next_.apply(s.function());
  const Space quantified = concat(refs(labels_, Copy::current), refs(to_, Copy::next));
  return Set(layout_, from_space(), bdd_appex(fn_, target_next, bddop_and, layout_->cube(quantified)));
}

Set Relation::domain() const {
  return Set(layout_, pair_space(), bdd_exist(fn_, layout_->cube(refs(to_, Copy::next))));
}

Set Relation::as_set() const { return Set(layout_, full_space(), fn_); }

Count Relation::count() const { return count_assignments(fn_, layout_->vars(full_space())); }

std::size_t Relation::nodes() const { return static_cast<std::size_t>(bdd_nodecount(fn_)); }

}  // namespace sense
