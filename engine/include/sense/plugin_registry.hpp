#pragma once
// Discovery and loading of plugins (DESIGN.md 2.2). Directories are searched
// in precedence order: --plugin-path (as given), SENSE_PLUGIN_PATH
// (colon-separated), then the directory next to libsense-engine.so
// (<libdir>/sense/plugins, in the build tree and when installed). Files are
// named libsense-<kind>-<name>.so; the first plugin of a kind and name wins,
// later ones are reported as shadowed. Each library is loaded with RTLD_NOW
// from its absolute path, and its ABI struct is checked before any C++ call.
// Every object a plugin creates keeps its library loaded.
#include <sense/export.hpp>
#include <sense/plugin/abi.hpp>
#include <sense/plugin/plugin.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace sense {

struct PluginSearch {
  std::vector<std::filesystem::path> paths;  // highest precedence first; must exist
  bool use_environment = true;  // SENSE_PLUGIN_PATH
  bool use_default = true;  // the build/install directory
  std::vector<std::string> selected;  // load only these names (empty: all)
};

struct PluginRecord {
  enum class Status { loaded, refused, shadowed, not_selected };
  std::filesystem::path path;
  std::string kind;  // from the file name
  std::string name;
  std::string version;
  std::string summary;
  Status status = Status::refused;
  std::string reason;  // why refused or shadowed
};

SENSE_API std::string_view to_string(PluginRecord::Status status);

class SENSE_API PluginRegistry {
 public:
  explicit PluginRegistry(const PluginSearch& search = {});
  ~PluginRegistry();
  PluginRegistry(PluginRegistry&&) noexcept;
  PluginRegistry& operator=(PluginRegistry&&) noexcept;

  const std::vector<PluginRecord>& records() const noexcept;
  const std::vector<std::filesystem::path>& directories() const noexcept;
  std::vector<const PluginRecord*> loaded(PluginKind kind) const;

  // A new object of plugin `name`; throws sense::Error naming the available ones.
  std::shared_ptr<Plugin> create(PluginKind kind, std::string_view name) const;
  template <class T>
  std::shared_ptr<T> create_as(PluginKind kind, std::string_view name) const {
    std::shared_ptr<T> typed = std::dynamic_pointer_cast<T>(create(kind, name));
    if (!typed) throw_wrong_interface(kind, name);
    return typed;
  }

  static std::filesystem::path default_directory();

 private:
  [[noreturn]] static void throw_wrong_interface(PluginKind kind, std::string_view name);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sense
