// Sharded abstraction (abstract --shard, merge_plant_shards): the merged plant
// file holds the single run's payloads and boxes byte for byte, and every
// inconsistent set of shards is refused.
#include <sense/abstraction.hpp>
#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/plant_boxes.hpp>
#include <sense/plant_model.hpp>
#include <sense/plant_shards.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>

#include "test_util.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <random>

namespace sense {
namespace {

namespace fs = std::filesystem;

// The container without its metadata (which carries timings): the payloads' node tables and the sections.
std::string body_of(const Archive& a) {
  const std::string bytes = encode_archive(a);
  std::uint64_t metadata = 0;
  std::memcpy(&metadata, bytes.data() + 24, sizeof metadata);  // little-endian, as written
  return bytes.substr(32 + metadata, bytes.size() - 32 - metadata - 8);
}

class Shards : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("sense-shards-test-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }

  Archive abstract(const Problem& p, std::optional<AbstractionShard> shard, unsigned threads = 2,
                   std::uint64_t slab_bytes = 0) {
    const auto plant = make_plant(p, registry);
    AbstractionOptions o;
    o.threads = threads;
    o.shard = shard;
    o.slab_bytes = slab_bytes;
    return plant_archive(p, *plant, abstract_plant(*plant, p.states, p.inputs, removed_cells(p), o, Context::get()));
  }
  // The shards of `p` written as files, in the order given.
  std::vector<std::string> write_shards(const Problem& p, unsigned count, const std::vector<unsigned>& order) {
    std::vector<std::string> files;
    for (unsigned i : order) {
      files.push_back((dir / (p.name + "-" + std::to_string(i) + "-of-" + std::to_string(count) + ".sense")).string());
      write_archive(files.back(), abstract(p, AbstractionShard{i, count}, 1 + i % 2));
    }
    return files;
  }
  static Problem problem(const std::string& name) { return load_problem(std::string(SENSE_EXAMPLES_DIR) + "/" + name); }

  fs::path dir;
  PluginRegistry registry;
};

// The shards' ranges of a grid: they must tile it in order, each keeping a state; returns the
// fewest and most kept states of a shard, and whether every border lies on a block.
struct Tiling {
  std::uint64_t least = ~std::uint64_t{0}, most = 0;
  bool on_blocks = true;
};
Tiling tiling(const std::vector<bool>& removed, unsigned count) {
  Tiling t;
  std::uint64_t next = 0;
  for (unsigned i = 0; i < count; ++i) {
    const StateRange r = shard_range(removed, i, count);
    EXPECT_EQ(r.first, next) << "shard " << i;
    EXPECT_LT(r.first, r.last) << "shard " << i;
    t.on_blocks = t.on_blocks && r.first % box_block_states(removed.size()) == 0;
    next = r.last;
    const auto k = static_cast<std::uint64_t>(
        std::count(removed.begin() + static_cast<long>(r.first), removed.begin() + static_cast<long>(r.last), false));
    t.least = std::min(t.least, k);
    t.most = std::max(t.most, k);
  }
  EXPECT_EQ(next, removed.size());
  return t;
}

TEST_F(Shards, RangesTileTheGridAndBalanceTheKeptStates) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {  // one block: as even as integers allow
    const std::size_t n = 1 + rng() % 300;
    std::vector<bool> removed(n);
    for (std::size_t s = 0; s < n; ++s) removed[s] = rng() % 3 == 0;
    const std::size_t kept = static_cast<std::size_t>(std::count(removed.begin(), removed.end(), false));
    if (kept == 0) continue;
    const Tiling t = tiling(removed, 1 + static_cast<unsigned>(rng() % kept));
    EXPECT_LE(t.most - t.least, 1u) << trial;
    EXPECT_GE(t.least, 1u) << trial;
  }
  for (int trial = 0; trial < 20; ++trial) {  // many blocks: borders on blocks, parts within two blocks
    const std::size_t n = 40000 + rng() % 400000;
    std::vector<bool> removed(n);
    for (std::size_t s = 0; s < n; ++s) removed[s] = (s / 1000) % 7 == 3 || rng() % 5 == 0;
    const Tiling t = tiling(removed, 1 + static_cast<unsigned>(rng() % 6));
    EXPECT_TRUE(t.on_blocks) << trial;
    EXPECT_LE(t.most - t.least, 2 * box_block_states(n) + 1) << trial;  // each border moves half a block at most
  }
}

// Deterministic (DI), obstacles (robot64), nondeterministic with boxes of several cells (DC-DC).
TEST_F(Shards, MergedShardsAreTheSingleRunByteForByte) {
  for (const auto& [name, count] : std::vector<std::pair<std::string, unsigned>>{
           {"di.toml", 1}, {"di.toml", 4}, {"robot64.toml", 3}, {"dcdc.toml", 3}, {"dcdc.toml", 7}}) {
    const Problem p = problem(name);
    const Archive single = abstract(p, std::nullopt);
    std::vector<unsigned> order(count);  // any order is allowed: last to first
    for (unsigned i = 0; i < count; ++i) order[i] = count - 1 - i;
    const Archive merged = merge_plant_shards(write_shards(p, count, order), Context::get());
    EXPECT_EQ(merged.metadata.kind, ArtifactKind::plant) << name;
    EXPECT_FALSE(merged.metadata.extra.contains("shard")) << name;
    EXPECT_EQ(merged.metadata.extra.at("abstraction").at("shards"), count) << name;
    EXPECT_EQ(merged.metadata.extra.at("abstraction").at("pairs"), single.metadata.extra.at("abstraction").at("pairs"))
        << name;
    EXPECT_EQ(merged.metadata.extra.at("abstraction").at("transitions"),
              single.metadata.extra.at("abstraction").at("transitions"))
        << name;
    EXPECT_EQ(merged.metadata.extra.at("abstraction").at("bdd_nodes"),
              single.metadata.extra.at("abstraction").at("bdd_nodes"))
        << name;
    EXPECT_TRUE(body_of(merged) == body_of(single)) << name << " in " << count << " shards";
    // A plant model like any other: expand reads it.
    EXPECT_EQ(plant_model_from(merged).transitions.count(), plant_model_from(single).transitions.count());
  }
}

// Slabs (bounded memory on one machine) give the same file as one pass; so do shards in slabs.
TEST_F(Shards, SlabsChangeNothing) {
  // DC-DC: 640,800 states in 64 blocks; the vehicle: obstacles, 23 blocks (one pass only, it is slower).
  for (const std::string name : {"dcdc.toml", "vehi.toml"}) {
    const Problem p = problem(name);
    const Archive single = abstract(p, std::nullopt);
    const Archive slabs = abstract(p, std::nullopt, 2, 1);  // the smallest slab: one block of the boxes
    EXPECT_TRUE(body_of(slabs) == body_of(single)) << name;
    if (name == "vehi.toml") continue;
    EXPECT_EQ(slabs.metadata.extra.at("abstraction").at("pairs"), single.metadata.extra.at("abstraction").at("pairs"));
    EXPECT_EQ(slabs.metadata.extra.at("abstraction").at("transitions"),
              single.metadata.extra.at("abstraction").at("transitions"));
    std::vector<std::string> files;
    for (unsigned i = 0; i < 2; ++i) {
      files.push_back((dir / (p.name + "-slabbed-" + std::to_string(i) + ".sense")).string());
      write_archive(files.back(), abstract(p, AbstractionShard{i, 2}, 2, 1));
    }
    EXPECT_TRUE(body_of(merge_plant_shards(files, Context::get())) == body_of(single)) << name;
  }
}

TEST_F(Shards, AShardIsNoPlantModel) {
  const Problem p = problem("di.toml");
  const Archive shard = abstract(p, AbstractionShard{1, 2});
  EXPECT_EQ(shard.metadata.kind, ArtifactKind::plant_shard);
  EXPECT_EQ(shard.metadata.extra.at("shard").at("index"), 1);
  EXPECT_NE(test::message_of([&] { plant_model_from(shard); }).find("sense-engine merge"), std::string::npos);
}

TEST_F(Shards, InconsistentShardsAreRefusedNamingTheFiles) {
  const Problem p = problem("robot16.toml");
  const auto files = write_shards(p, 3, {0, 1, 2});
  const auto message = [&](const std::vector<std::string>& given) {
    return test::message_of([&] { merge_plant_shards(given, Context::get()); });
  };
  EXPECT_EQ(message({files[0], files[2]}), "shard 1/3 is missing (given: 0/3, 2/3)");
  EXPECT_EQ(message({files[1]}), "shards 0/3, 2/3 are missing (given: 1/3)");
  EXPECT_EQ(message({files[0], files[1], files[1], files[2]}),
            "shard 1/3 is given twice: " + files[1] + " and " + files[1]);
  // Another count.
  const auto halves = write_shards(p, 2, {1});
  EXPECT_NE(message({files[0], halves[0]}).find("share their count"), std::string::npos);
  // Not a shard.
  const std::string whole = (dir / "whole.sense").string();
  write_archive(whole, abstract(p, std::nullopt));
  EXPECT_NE(message({whole}).find("not a shard"), std::string::npos);
  // Another grid (another layout).
  const auto di = write_shards(problem("di.toml"), 3, {1});
  EXPECT_NE(message({files[0], di[0]}).find("another layout"), std::string::npos);
  // The same grids, another problem (its named sets or sampling differ).
  Problem other = p;
  other.sampling.tau = p.sampling.tau * 2;
  const std::string slower = (dir / "slower-1.sense").string();
  write_archive(slower, abstract(other, AbstractionShard{1, 3}));
  EXPECT_NE(message({files[0], slower, files[2]}).find("another abstraction"), std::string::npos);
  Problem fewer = p;
  fewer.sets.pop_back();
  const std::string sets = (dir / "sets-1.sense").string();
  write_archive(sets, abstract(fewer, AbstractionShard{1, 3}));
  EXPECT_NE(message({files[0], sets, files[2]}).find("another abstraction"), std::string::npos);
  EXPECT_EQ(message({}), "no shards to merge");
}

}  // namespace
}  // namespace sense
