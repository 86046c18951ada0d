#pragma once
// The BDD variable pairs of a slot-to-slot map (possibly between layouts),
// after checking that the slots have the same grid shape.
#include <sense/layout.hpp>

#include <utility>
#include <vector>

namespace sense::detail {

void slot_variable_pairs(const Layout& from, const Layout& to, const std::vector<std::pair<SlotRef, SlotRef>>& map,
                         std::vector<int>& old_vars, std::vector<int>& new_vars);

}  // namespace sense::detail
