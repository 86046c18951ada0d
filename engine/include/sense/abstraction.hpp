#pragma once
// The plant abstraction (DESIGN.md 3.2, SCOTS v0.2 bit for bit): for every
// grid point x of the state set and every input u, the successor box of the
// cell around x is computed from the plant's post and growth bound; pairs
// whose box leaves the grid or touches a removed cell get no transition.
// The explicit part runs on several threads; the relation is then built in
// bulk, directly in the layout's variable order.
#include <sense/count.hpp>
#include <sense/export.hpp>
#include <sense/grid.hpp>
#include <sense/relation.hpp>
#include <sense/set.hpp>
#include <sense/plugin/plant.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace sense {

class Context;
struct PlantBoxes;

// How the relation BDD is built from the successor boxes (docs/performance.md).
enum class BulkConstruction {
  automatic,  // bounds when boxes average more than two cells, else transitions
  transitions,  // one sorted key per transition (x, u, x')
  bounds,  // one sorted key per pair (x, u, lo, hi), then exists lo, hi. lo <= x' <= hi
};

// One part of an abstraction split over processes (`abstract --shard i/K`, job
// arrays): the states of a contiguous range of flat indices, the ranges balanced
// by kept (not removed) states, which is where the work is.
struct AbstractionShard {
  unsigned index = 0;  // 0 .. count-1
  unsigned count = 1;
};
// Flat state indices [first, last).
struct StateRange {
  std::uint64_t first = 0, last = 0;
  bool operator==(const StateRange&) const = default;
};
// The range of shard `index` of `count`: the kept states split as evenly as they can be,
// each border then moved to the nearest block of the boxes section (plant_boxes.hpp) when
// every part still keeps a state, so that merging copies the blocks as stored; the ranges
// tile [0, removed.size()) in index order.
SENSE_API StateRange shard_range(const std::vector<bool>& removed, unsigned index, unsigned count);

struct AbstractionOptions {
  unsigned threads = 0;  // 0: all hardware threads
  bool progress = false;  // a progress bar on stderr for runs over a second
  BulkConstruction construction = BulkConstruction::automatic;
  std::optional<AbstractionShard> shard;  // only this part's states (their pairs, boxes and transitions)
  // The pairs are computed in slabs of states that fit in this many bytes (0: 1 GiB), each
  // slab's relation joined and its boxes encoded before the next: large grids abstract in
  // bounded memory. The result does not depend on it.
  std::uint64_t slab_bytes = 0;
};

struct AbstractionStats {
  std::uint64_t states = 0;  // grid points in the state set
  std::uint64_t removed = 0;  // grid points removed from it (obstacles)
  std::uint64_t inputs = 0;
  std::uint64_t pairs = 0;  // state-input pairs with a transition
  Count transitions = 0;  // |F|
  bool deterministic = true;  // every pair has exactly one successor
  std::size_t bdd_nodes = 0;
  unsigned threads = 1;
  double seconds_explicit = 0;  // successor boxes
  double seconds_bdd = 0;  // bulk construction
  double seconds = 0;
};

struct PlantAbstraction {
  std::shared_ptr<const Layout> layout;  // slots x (with x'), u
  Relation transitions;  // F(x, u, x'); of a shard: the pairs of its states only
  Set state_set;  // over x
  AbstractionStats stats;
  std::shared_ptr<const PlantBoxes> boxes;  // the successor box of every pair (explicit side; encoded
      // when computed in more than one slab)
  std::optional<AbstractionShard> shard;  // set when this is one part (plant_shards.hpp merges them)
  StateRange range;  // the states abstracted: all of them, or the shard's
};

// `removed` has one entry per state grid point (flat index, axis 0 fastest):
// true for cells removed from the state set before the abstraction.
SENSE_API PlantAbstraction abstract_plant(const Plant& plant, const Grid& states, const Grid& inputs,
                                          const std::vector<bool>& removed, const AbstractionOptions& options,
                                          Context& context);

// The layout every plant model uses: x (state, primed) above u (input).
SENSE_API std::shared_ptr<const Layout> plant_layout(const Grid& states, const Grid& inputs, Context& context);

}  // namespace sense
