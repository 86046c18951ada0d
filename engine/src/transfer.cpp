#include <sense/error.hpp>
#include <sense/transfer.hpp>

#include "detail/slot_pairs.hpp"

#include <fmt/format.h>

#include <memory>

namespace sense {

bdd transfer(const bdd& f, const Layout& from, const Layout& to, const std::vector<std::pair<SlotRef, SlotRef>>& map) {
  std::vector<int> old_vars, new_vars;
  detail::slot_variable_pairs(from, to, map, old_vars, new_vars);
  if (old_vars.empty() || old_vars == new_vars) return f;
  std::unique_ptr<bddPair, void (*)(bddPair*)> pair(bdd_newpair(), [](bddPair* p) { bdd_freepair(p); });
  bdd_setpairs(pair.get(), old_vars.data(), new_vars.data(), static_cast<int>(old_vars.size()));
  return bdd_replace(f, pair.get());
}

bdd slots_equal(const Layout& layout, SlotRef a, SlotRef b) {
  const auto va = layout.vars(a), vb = layout.vars(b);
  if (va.size() != vb.size()) throw Error("slots_equal: different widths", ErrorCategory::internal);
  bdd out = bddtrue;
  // From the bottom of the order up keeps the intermediate BDDs small.
  for (std::size_t k = va.size(); k-- > 0;) out &= bdd_biimp(bdd_ithvar(va[k]), bdd_ithvar(vb[k]));
  return out;
}

}  // namespace sense
