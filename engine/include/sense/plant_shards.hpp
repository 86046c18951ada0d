#pragma once
// The shards of a plant abstraction (`abstract --shard i/K`, one process or job
// array task each; docs/cluster.md) merged into the plant model that one
// process would have written: the relation is the union of the shards'
// relations (each over its own range of states), the boxes section is theirs
// concatenated in state order, every other payload is the shards' common one.
// The payloads and the section come out byte for byte as a single run's; only
// the metadata's timings differ (and it records the shard count).
//
// The shards are read one at a time onto the first one's layout, so the merge
// holds one shard's file, the union built so far and the shards' boxes as
// stored (compressed, a few bytes a pair), which it re-encodes block by block:
// never the explicit relation, nor all pairs decoded.
#include <sense/archive.hpp>
#include <sense/export.hpp>

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace sense {

class Context;

// Throws sense::Error (one line naming the file) for a file that is no shard,
// shards of different abstractions (problem, plant, grids, sets, sampling) or
// counts, a shard given twice or missing, ranges that do not tile the state
// grid, and boxes outside their shard's range.
SENSE_API Archive merge_plant_shards(const std::vector<std::string>& files, Context& context);

// The same over shards from anywhere (files, an MPI rank's message): `read(i, onto)` gives
// the i-th of `count` shards, its payloads on `onto` (null for the first one read), and
// `name(i)` what messages call it.
struct ShardSource {
  std::size_t count = 0;
  std::function<Archive(std::size_t, const std::shared_ptr<const Layout>&)> read;
  std::function<std::string(std::size_t)> name;
};
SENSE_API Archive merge_plant_shards(const ShardSource& source);

}  // namespace sense
