#pragma once
// The plant model file: a plant abstraction with its provenance, as a .sense
// archive of kind "plant". Payloads: "transitions" F(x, u, x'), "states" (the
// state set), "obstacles" (removed cells) and one "set:<name>" per named set
// of the problem file. The abstraction of a shard gives a file of kind
// "plant-shard" (metadata "shard": index, count, its state range), whose
// transitions and boxes are its states' only; plant_shards.hpp merges them.
#include <sense/abstraction.hpp>
#include <sense/archive.hpp>
#include <sense/export.hpp>
#include <sense/problem.hpp>

#include <nlohmann/json.hpp>

namespace sense {

SENSE_API Archive plant_archive(const Problem& problem, const Plant& plant, const PlantAbstraction& abstraction);
SENSE_API nlohmann::json abstraction_summary(const AbstractionStats& stats);

}  // namespace sense
