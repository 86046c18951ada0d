#pragma once
// Moving BDDs between layouts: a plant relation into an NCS layout (x -> x1,
// u -> uM, x' -> x1'), a set into a lifted slot. The slots must have the same
// grid shape; when the relative order of the variables is kept (as between
// the layouts the engine builds) the renaming is a cheap relabelling.
#include <sense/bdd.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>

#include <utility>
#include <vector>

namespace sense {

SENSE_API bdd transfer(const bdd& f, const Layout& from, const Layout& to,
                       const std::vector<std::pair<SlotRef, SlotRef>>& map);

// [a = b] for two slot copies of the same grid shape (bit by bit).
SENSE_API bdd slots_equal(const Layout& layout, SlotRef a, SlotRef b);

}  // namespace sense
