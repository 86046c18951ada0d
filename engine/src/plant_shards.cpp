#include <sense/context.hpp>
#include <sense/count.hpp>
#include <sense/error.hpp>
#include <sense/grid.hpp>
#include <sense/plant_boxes.hpp>
#include <sense/plant_shards.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>

namespace sense {
namespace {

using nlohmann::json;

struct ShardInfo {
  unsigned index = 0, count = 0;
  std::uint64_t first = 0, last = 0;
};

ShardInfo shard_of(const Archive& a, const std::string& file) {
  if (a.metadata.kind != ArtifactKind::plant_shard) {
    throw Error(fmt::format("{}: not a shard of a plant abstraction (kind {}; shards come from `abstract --shard`)",
                            file, to_string(a.metadata.kind)));
  }
  try {
    const json& s = a.metadata.extra.at("shard");
    ShardInfo info{s.at("index").get<unsigned>(), s.at("count").get<unsigned>(),
                   s.at("first_state").get<std::uint64_t>(), s.at("last_state").get<std::uint64_t>()};
    if (info.count == 0 || info.index >= info.count || info.first >= info.last) throw Error("out of range");
    return info;
  } catch (const std::exception&) {
    throw Error(fmt::format("'{}' is corrupted: its shard description (index, count, state range) is invalid", file));
  }
}

// The metadata every shard of one abstraction has in common.
json common_part(const Metadata& m) {
  json extra = m.extra;
  extra.erase("shard");
  extra.erase("abstraction");
  return {{"tau", m.tau ? json(*m.tau) : json(nullptr)}, {"extra", extra}};
}

std::string shard_name(unsigned index, unsigned count) { return fmt::format("{}/{}", index, count); }

// The shards' boxes (kept encoded, as read) re-encoded in state order, one block
// at a time: the pairs are never all in memory.
class BoxesMerger {
 public:
  void add(PlantBoxes part, const ShardInfo& shard, std::string file) {
    parts_.push_back({shard, std::move(part), std::move(file)});
  }
  // The section's bytes. A block inside one shard's range is copied as that shard stored it
  // (the same bytes a single run writes: the blocks are compressed one by one); the few blocks
  // that straddle two shards are decoded and encoded again.
  std::string finish() {
    std::sort(parts_.begin(), parts_.end(), [](const Part& a, const Part& b) { return a.shard.first < b.shard.first; });
    std::optional<BoxesEncoder> encoder;
    for (Part& p : parts_) {
      if (!encoder) encoder.emplace(p.boxes.extent, p.boxes.inputs);
      const std::uint64_t per_block = p.boxes.block_states, states = p.boxes.states();
      for (std::uint64_t b = 0; b < p.boxes.blocks.size(); ++b) {
        const std::uint64_t begin = b * per_block, end = std::min(states, begin + per_block);
        if (end <= p.shard.first || begin >= p.shard.last) {  // outside: must hold nothing
          if (p.boxes.blocks[b].pairs != 0) {
            throw Error(fmt::format("'{}' is corrupted: it has boxes outside its shard's states", p.file));
          }
        } else if (begin >= p.shard.first && end <= p.shard.last) {
          encoder->copy_block(p.boxes, b);
        } else {
          p.boxes.for_each_state(
              [&](std::uint64_t s, const std::uint32_t* in, const std::uint32_t* bounds, std::size_t n) {
                if (s >= p.shard.first && s < p.shard.last) {
                  encoder->add(s, in, bounds, n);
                } else if (n != 0) {
                  throw Error(fmt::format("'{}' is corrupted: it has boxes outside its shard's states", p.file));
                }
                return true;
              },
              begin, end);
        }
      }
      p.boxes = {};
    }
    return encoder->finish();
  }

 private:
  struct Part {
    ShardInfo shard;
    PlantBoxes boxes;
    std::string file;
  };
  std::vector<Part> parts_;
};

}  // namespace

Archive merge_plant_shards(const std::vector<std::string>& files, Context& context) {
  return merge_plant_shards(ShardSource{
      files.size(),
      [&](std::size_t i, const std::shared_ptr<const Layout>& onto) { return read_archive(files[i], context, onto); },
      [&](std::size_t i) { return files[i]; }});
}

Archive merge_plant_shards(const ShardSource& source) {
  const auto start = std::chrono::steady_clock::now();
  if (source.count == 0) throw Error("no shards to merge", ErrorCategory::usage);
  Archive merged;
  json common;
  std::map<unsigned, std::string> given;  // index -> file
  std::vector<ShardInfo> shards;
  bdd transitions = bddfalse;
  BoxesMerger boxes;
  json summary;  // the sums over the shards' abstraction summaries
  std::uint64_t pairs = 0;
  Count total = 0;  // the shards' transitions
  bool deterministic = true;
  double seconds_explicit = 0, seconds_bdd = 0, seconds = 0;
  unsigned threads = 0;
  for (std::size_t i = 0; i < source.count; ++i) {
    const std::string file = source.name(i);
    Archive a = source.read(i, merged.layout);
    const ShardInfo shard = shard_of(a, file);
    if (!merged.layout) {
      merged.layout = a.layout;
      common = common_part(a.metadata);
      merged.metadata = a.metadata;
      merged.payloads = a.payloads;
    } else {
      if (shard.count != shards.front().count) {
        throw Error(fmt::format("{} is shard {} but {} is shard {}: the shards of one abstraction share their count",
                                file, shard_name(shard.index, shard.count), given.begin()->second,
                                shard_name(shards.front().index, shards.front().count)));
      }
      const std::string first_file = given.begin()->second;
      if (common_part(a.metadata) != common) {
        throw Error(fmt::format("{} is a shard of another abstraction than {} (problem, plant or sampling differ)",
                                file, first_file));
      }
      bool same_payloads = a.payloads.size() == merged.payloads.size();
      for (std::size_t i = 0; same_payloads && i < a.payloads.size(); ++i) {
        same_payloads = a.payloads[i].name == merged.payloads[i].name &&
            (a.payloads[i].name == "transitions" || a.payloads[i].set == merged.payloads[i].set);
      }
      if (!same_payloads) {
        throw Error(fmt::format("{} is a shard of another abstraction than {} (its state set or named sets differ)",
                                file, first_file));
      }
    }
    if (const auto seen = given.find(shard.index); seen != given.end()) {
      throw Error(
          fmt::format("shard {} is given twice: {} and {}", shard_name(shard.index, shard.count), seen->second, file));
    }
    given.emplace(shard.index, file);
    shards.push_back(shard);

    transitions |= a.at("transitions").set.function();
    const Section* section = a.section("boxes");
    if (!section) throw Error(fmt::format("'{}' is corrupted: it has no boxes section", file));
    const Layout& l = *a.layout;
    const Grid& xg = l.slot(l.slot_index("x")).grid;
    const Grid& ug = l.slot(l.slot_index("u")).grid;
    boxes.add(encoded_boxes(section->bytes, xg, ug, file), shard, file);
    try {
      const json& s = a.metadata.extra.at("abstraction");
      if (summary.is_null()) summary = s;
      pairs += s.at("pairs").get<std::uint64_t>();
      const json& t = s.at("transitions");
      total += t.is_string() ? Count(t.get<std::string>()) : Count(t.get<std::uint64_t>());
      deterministic = deterministic && s.at("deterministic").get<bool>();
      seconds_explicit += s.at("seconds_explicit").get<double>();
      seconds_bdd += s.at("seconds_bdd").get<double>();
      seconds += s.at("seconds").get<double>();
      threads = std::max(threads, s.at("threads").get<unsigned>());
    } catch (const nlohmann::json::exception&) {
      throw Error(fmt::format("'{}' is corrupted: its abstraction summary is incomplete", file));
    }
  }

  const unsigned count = shards.front().count;
  std::vector<std::string> missing;
  for (unsigned i = 0; i < count; ++i) {
    if (!given.count(i)) missing.push_back(shard_name(i, count));
  }
  if (!missing.empty()) {
    std::vector<std::string> have;
    for (const auto& [i, file] : given) have.push_back(shard_name(i, count));
    throw Error(fmt::format("{} {} {} missing (given: {})", missing.size() == 1 ? "shard" : "shards",
                            fmt::join(missing, ", "), missing.size() == 1 ? "is" : "are", fmt::join(have, ", ")));
  }
  std::sort(shards.begin(), shards.end(), [](const ShardInfo& a, const ShardInfo& b) { return a.index < b.index; });
  const Layout& l = *merged.layout;
  const std::uint64_t n_states = l.slot(l.slot_index("x")).grid.points();
  for (std::size_t i = 0; i < shards.size(); ++i) {
    const std::uint64_t expected_first = i == 0 ? 0 : shards[i - 1].last;
    if (shards[i].first != expected_first || (i + 1 == shards.size() && shards[i].last != n_states)) {
      throw Error(fmt::format("the shards' state ranges do not cover the grid once: {} holds states {}..{}",
                              given.at(shards[i].index), shards[i].first, shards[i].last - 1));
    }
  }

  std::string section = boxes.finish();
  for (Payload& p : merged.payloads) {
    if (p.name == "transitions") p.set = Set(merged.layout, p.set.space(), transitions);
  }
  // The boxes are checked against |F| where they are used (plant_graph); here the relations
  // against the shards' own counts.
  if (Set(merged.layout, merged.payloads.front().set.space(), transitions).count() != total) {
    throw Error(
        "the shards' relations and their transition counts disagree (a shard was abstracted by another build?)");
  }
  merged.sections = {{"boxes", std::move(section)}};

  Metadata& m = merged.metadata;
  m.kind = ArtifactKind::plant;
  m.tool_version.clear();
  m.created.clear();
  m.extra.erase("shard");
  summary["pairs"] = pairs;
  summary["transitions"] = count_to_json<json>(total);
  summary["deterministic"] = deterministic;
  summary["bdd_nodes"] = static_cast<std::size_t>(bdd_nodecount(transitions));
  summary["threads"] = threads;
  summary["seconds_explicit"] = seconds_explicit;
  summary["seconds_bdd"] = seconds_bdd;
  summary["seconds"] = seconds;
  summary["shards"] = count;
  summary["seconds_merge"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  m.extra["abstraction"] = summary;
  return merged;
}

}  // namespace sense
