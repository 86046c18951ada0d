#pragma once
// The plugin ABI: the plain C struct every plugin exports next to its
// factory. The host reads it before it calls any C++ code of the plugin and
// refuses a plugin whose ABI version or kind does not match.
//
// Bump SENSE_PLUGIN_ABI_VERSION whenever any plugin interface, or any type
// that crosses the boundary, changes (appending a virtual function counts).
// Third-party plugins must be built with the same compiler, standard library
// and flags as the host: interfaces pass std::string, std::vector and bdd.
#include <cstdint>

#define SENSE_PLUGIN_ABI_VERSION 3

extern "C" {
struct sense_plugin_info {
  std::uint32_t abi_version;  // SENSE_PLUGIN_ABI_VERSION of the SDK it was built with
  std::uint32_t kind;  // a sense::PluginKind
  const char* name;  // e.g. "prolonged", "dcdc"
  const char* version;  // the plugin's own version
  const char* summary;  // one line for `sense-engine plugins`
};
}

namespace sense {

enum class PluginKind : std::uint32_t { rule = 1, spec = 2, backend = 3, plant = 4 };

inline constexpr std::uint32_t plugin_abi_version = SENSE_PLUGIN_ABI_VERSION;
inline constexpr const char* plugin_info_symbol = "sense_plugin_info";
inline constexpr const char* plugin_factory_symbol = "sense_plugin_create";

// File names are libsense-<kind>-<name>.so.
inline constexpr const char* plugin_kind_name(PluginKind kind) {
  switch (kind) {
    case PluginKind::rule: return "rule";
    case PluginKind::spec: return "spec";
    case PluginKind::backend: return "backend";
    case PluginKind::plant: return "plant";
  }
  return "unknown";
}

}  // namespace sense
