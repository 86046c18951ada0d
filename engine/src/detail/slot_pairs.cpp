#include "detail/slot_pairs.hpp"

#include <sense/error.hpp>

#include <fmt/format.h>

namespace sense::detail {

void slot_variable_pairs(const Layout& from, const Layout& to, const std::vector<std::pair<SlotRef, SlotRef>>& map,
                         std::vector<int>& old_vars, std::vector<int>& new_vars) {
  for (const auto& [a, b] : map) {
    const Slot& sa = from.slot(a.slot);
    const Slot& sb = to.slot(b.slot);
    if (sa.domains.size() != sb.domains.size()) {
      throw Error(fmt::format("cannot map slot '{}' to '{}': different dimensions", sa.name, sb.name),
                  ErrorCategory::internal);
    }
    for (std::size_t i = 0; i < sa.domains.size(); ++i) {
      if (sa.domains[i].bits != sb.domains[i].bits) {
        throw Error(fmt::format("cannot map slot '{}' to '{}': axis {} has {} and {} bits", sa.name, sb.name, i,
                                sa.domains[i].bits, sb.domains[i].bits),
                    ErrorCategory::internal);
      }
    }
    const auto va = from.vars(a), vb = to.vars(b);  // throw for a copy that does not exist
    old_vars.insert(old_vars.end(), va.begin(), va.end());
    new_vars.insert(new_vars.end(), vb.begin(), vb.end());
  }
}

}  // namespace sense::detail
