#pragma once
// The .sense container (docs/file-format.md): magic, format version, total
// length, metadata (JSON), named BDD payloads mapped through the layout's
// variable table, raw sections, and a CRC-32 of everything before it. Reading a truncated,
// corrupted, foreign or newer file throws one precise sense::Error; writing is
// atomic (temporary file + rename).
#include <sense/delay_bounds.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>
#include <sense/set.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sense {

class Context;

// Version 2 added raw sections; files without sections are still written as version 1.
inline constexpr std::uint32_t archive_format_version = 2;

// plant_shard: one part of a plant abstraction split over processes ("plant-shard";
// `sense-engine merge` combines the parts into a plant file, plant_shards.hpp).
enum class ArtifactKind { plant, ncs, controller, set, plant_shard };
SENSE_API std::string_view to_string(ArtifactKind kind);
SENSE_API ArtifactKind artifact_kind_from(std::string_view name);  // throws on unknown

struct Metadata {
  ArtifactKind kind = ArtifactKind::set;
  std::string tool_version;  // filled in by write_archive when empty
  std::string created;  // ISO 8601 UTC; filled in by write_archive when empty
  std::optional<double> tau;
  std::optional<DelayBounds> delays;
  std::string rule;
  std::string spec;
  nlohmann::json extra = nlohmann::json::object();  // stage-specific fields
};

struct Payload {
  std::string name;
  Set set;
};

// Raw bytes beside the BDDs, for the explicit side of the hybrid (a plant's
// successor boxes); the section's owner defines and checks its content.
struct Section {
  std::string name;
  std::string bytes;
};

struct SENSE_API Archive {
  Metadata metadata;
  std::shared_ptr<const Layout> layout;
  std::vector<Payload> payloads;
  std::vector<Section> sections;
  std::uint32_t format_version = archive_format_version;  // as read from a file
  std::string source;  // the name it was read under, for messages

  const Payload* find(std::string_view name) const;
  const Payload& at(std::string_view name) const;  // throws sense::Error if absent
  const Section* section(std::string_view name) const;
};

// Bytes of the container; `encode` fills tool version and creation time if empty.
SENSE_API std::string encode_archive(const Archive& archive);
// `source` names the bytes in error messages (usually the file name). The
// layout is rebuilt in `context` and every payload mapped onto it.
// `onto`: map the payloads onto this layout instead of a new one; the file's layout
// must describe it exactly (else sense::Error: another layout).
SENSE_API Archive decode_archive(std::string_view bytes, std::string_view source, Context& context,
                                 const std::shared_ptr<const Layout>& onto = nullptr);

SENSE_API void write_archive(const std::filesystem::path& path, const Archive& archive);
SENSE_API Archive read_archive(const std::filesystem::path& path, Context& context,
                               const std::shared_ptr<const Layout>& onto = nullptr);

// The layout and grid parts of the metadata, as written in the file.
SENSE_API nlohmann::json layout_to_json(const Layout& layout);
SENSE_API nlohmann::json grid_to_json(const Grid& grid);

}  // namespace sense
