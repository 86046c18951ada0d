#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/plugin_registry.hpp>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <optional>
#include <set>
#include <string>

namespace sense {
namespace {

namespace fs = std::filesystem;
using Library = boost::dll::shared_library;
using Factory = std::unique_ptr<Plugin>();

std::optional<PluginKind> kind_from(std::string_view s) {
  for (PluginKind k : {PluginKind::rule, PluginKind::spec, PluginKind::backend, PluginKind::plant}) {
    if (s == plugin_kind_name(k)) return k;
  }
  return std::nullopt;
}

// "libsense-plant-dcdc.so" -> ("plant", "dcdc")
std::optional<std::pair<std::string, std::string>> split_name(const std::string& file) {
  const std::string prefix = "libsense-", suffix = ".so";
  if (file.size() <= prefix.size() + suffix.size() || file.rfind(prefix, 0) != 0 ||
      file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return std::nullopt;
  }
  const std::string core = file.substr(prefix.size(), file.size() - prefix.size() - suffix.size());
  const std::size_t dash = core.find('-');
  if (dash == std::string::npos || dash == 0 || dash + 1 == core.size()) return std::nullopt;
  return std::make_pair(core.substr(0, dash), core.substr(dash + 1));
}

}  // namespace

std::string_view to_string(PluginRecord::Status status) {
  switch (status) {
    case PluginRecord::Status::loaded: return "loaded";
    case PluginRecord::Status::refused: return "refused";
    case PluginRecord::Status::shadowed: return "shadowed";
    case PluginRecord::Status::not_selected: return "not selected";
  }
  return "?";
}

struct PluginRegistry::Impl {
  std::vector<fs::path> directories;
  std::vector<PluginRecord> records;
  struct Entry {
    std::size_t record;
    PluginKind kind;
    std::shared_ptr<Library> library;
  };
  std::vector<Entry> entries;

  // Kinds (from file names) that --plugins restricts: those of which it names a plugin. The
  // others stay whole, so that `--plugins robot` picks the plant and keeps every rule and spec.
  std::set<std::string> restricted_kinds;

  static std::vector<fs::path> files_in(const fs::path& dir) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      if (split_name(e.path().filename().string())) files.push_back(fs::absolute(e.path()));
    }
    std::sort(files.begin(), files.end());  // deterministic order within a directory
    return files;
  }

  // Candidate files in search order, each directory listed once.
  void scan(const std::vector<fs::path>& dirs, const std::vector<std::string>& selected) {
    std::vector<fs::path> files;
    for (const fs::path& d : dirs)
      for (fs::path& f : files_in(d)) files.push_back(std::move(f));
    std::set<std::string> named;
    for (const fs::path& file : files) {
      const auto [kind_text, name] = *split_name(file.filename().string());
      if (std::find(selected.begin(), selected.end(), name) == selected.end()) continue;
      restricted_kinds.insert(kind_text);
      named.insert(name);
    }
    for (const std::string& name : selected)
      if (!named.contains(name))
        log::warning(fmt::format("--plugins names '{}', which no plugin in the search path is", name));
    for (const fs::path& file : files) consider(file, selected);
  }

  void consider(const fs::path& file, const std::vector<std::string>& selected) {
    const auto [kind_text, name] = *split_name(file.filename().string());
    PluginRecord rec;
    rec.path = file;
    rec.kind = kind_text;
    rec.name = name;
    const auto kind = kind_from(kind_text);
    auto refuse = [&](std::string reason) {
      rec.status = PluginRecord::Status::refused;
      rec.reason = std::move(reason);
      records.push_back(rec);
    };
    if (!kind) return refuse(fmt::format("unknown plugin kind '{}' in the file name", kind_text));
    if (restricted_kinds.contains(kind_text) && std::find(selected.begin(), selected.end(), name) == selected.end()) {
      rec.status = PluginRecord::Status::not_selected;
      rec.reason = fmt::format("not in --plugins, which names a {} plugin", kind_text);
      records.push_back(rec);
      return;
    }
    for (const Entry& e : entries) {
      if (e.kind == *kind && records[e.record].name == name) {
        rec.status = PluginRecord::Status::shadowed;
        rec.reason = fmt::format("shadowed by {}", records[e.record].path.string());
        log::warning(
            fmt::format("{} plugin '{}' in {} is shadowed by the one in {} (the first in the search path wins)",
                        kind_text, name, file.string(), records[e.record].path.string()));
        records.push_back(rec);
        return;
      }
    }
    std::shared_ptr<Library> lib;
    try {
      lib = std::make_shared<Library>(file, boost::dll::load_mode::rtld_now);
    } catch (const std::exception& e) {
      return refuse(fmt::format("cannot be loaded: {}", e.what()));
    }
    if (!lib->has(plugin_info_symbol)) {
      return refuse(fmt::format("not a sense plugin (no '{}' symbol)", plugin_info_symbol));
    }
    // Only plain data is read before the checks pass.
    const sense_plugin_info& info = lib->get_alias<const sense_plugin_info>(plugin_info_symbol);
    if (info.abi_version != plugin_abi_version) {
      return refuse(
          fmt::format("built for plugin ABI version {}, this sense needs version {}; rebuild it against "
                      "this SDK",
                      info.abi_version, plugin_abi_version));
    }
    if (info.kind != static_cast<std::uint32_t>(*kind)) {
      return refuse(fmt::format("the file name says a {} plugin, the library says kind {}", kind_text, info.kind));
    }
    if (!info.name || name != info.name) {
      return refuse(fmt::format("the file name says '{}', the library calls itself '{}'", name,
                                info.name ? info.name : "(null)"));
    }
    if (!lib->has(plugin_factory_symbol)) {
      return refuse(fmt::format("missing the factory symbol '{}'", plugin_factory_symbol));
    }
    rec.version = info.version ? info.version : "";
    rec.summary = info.summary ? info.summary : "";
    rec.status = PluginRecord::Status::loaded;
    records.push_back(rec);
    entries.push_back({records.size() - 1, *kind, std::move(lib)});
  }
};

PluginRegistry::PluginRegistry(const PluginSearch& search) : impl_(std::make_unique<Impl>()) {
  std::vector<fs::path> dirs;
  for (const fs::path& p : search.paths) {
    std::error_code ec;
    if (!fs::is_directory(p, ec)) {
      throw Error(
          fmt::format("plugin path '{}' {}", p.string(), fs::exists(p, ec) ? "is not a directory" : "does not exist"));
    }
    dirs.push_back(fs::absolute(p));
  }
  if (search.use_environment) {
    if (const char* env = std::getenv("SENSE_PLUGIN_PATH")) {
      std::string_view rest(env);
      while (!rest.empty()) {
        const std::size_t colon = rest.find(':');
        const std::string item(rest.substr(0, colon));
        rest = colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);
        if (item.empty()) continue;
        std::error_code ec;
        if (!fs::is_directory(item, ec)) {
          log::warning(fmt::format("SENSE_PLUGIN_PATH names '{}', which is not a directory", item));
          continue;
        }
        dirs.push_back(fs::absolute(item));
      }
    }
  }
  if (search.use_default) {
    const fs::path d = default_directory();
    std::error_code ec;
    if (fs::is_directory(d, ec)) dirs.push_back(d);
  }
  for (const fs::path& d : dirs) {
    if (std::find(impl_->directories.begin(), impl_->directories.end(), d) != impl_->directories.end()) continue;
    impl_->directories.push_back(d);
  }
  impl_->scan(impl_->directories, search.selected);
}

PluginRegistry::~PluginRegistry() = default;
PluginRegistry::PluginRegistry(PluginRegistry&&) noexcept = default;
PluginRegistry& PluginRegistry::operator=(PluginRegistry&&) noexcept = default;

const std::vector<PluginRecord>& PluginRegistry::records() const noexcept { return impl_->records; }
const std::vector<fs::path>& PluginRegistry::directories() const noexcept { return impl_->directories; }

std::vector<const PluginRecord*> PluginRegistry::loaded(PluginKind kind) const {
  std::vector<const PluginRecord*> out;
  for (const Impl::Entry& e : impl_->entries) {
    if (e.kind == kind) out.push_back(&impl_->records[e.record]);
  }
  return out;
}

std::shared_ptr<Plugin> PluginRegistry::create(PluginKind kind, std::string_view name) const {
  for (const Impl::Entry& e : impl_->entries) {
    if (e.kind != kind || impl_->records[e.record].name != name) continue;
    auto& factory = e.library->get_alias<Factory>(plugin_factory_symbol);
    // A plugin that fails here is the plugin's fault, not ours: named, with its file, exit 1.
    const std::string where = impl_->records[e.record].path.string();
    std::unique_ptr<Plugin> raw;
    try {
      raw = factory();
    } catch (const std::exception& x) {
      throw Error(fmt::format("{} plugin '{}' ({}) failed to create its object: {}", plugin_kind_name(kind), name,
                              where, x.what()));
    } catch (...) {
      throw Error(fmt::format("{} plugin '{}' ({}) failed to create its object (an exception of unknown type)",
                              plugin_kind_name(kind), name, where));
    }
    if (!raw || raw->kind() != kind) {
      throw Error(
          fmt::format("{} plugin '{}' ({}) created no object of its kind", plugin_kind_name(kind), name, where));
    }
    // The deleter holds the library: the object's destructor runs while its code is mapped.
    // The object knows its library too, for what it hands out (Plant::evaluator).
    std::shared_ptr<Library> library = e.library;
    raw->library_ = library;
    return std::shared_ptr<Plugin>(raw.release(), [library](Plugin* p) { delete p; });
  }
  std::string known;
  for (const PluginRecord* r : loaded(kind)) known += (known.empty() ? "" : ", ") + r->name;
  std::string refused;
  for (const PluginRecord& r : impl_->records) {
    if (r.name == name && r.kind == plugin_kind_name(kind) && r.status != PluginRecord::Status::loaded) {
      refused = fmt::format(" ({} was {}: {})", r.path.string(), to_string(r.status), r.reason);
    }
  }
  throw Error(fmt::format("unknown {} plugin '{}'{}; available: {}", plugin_kind_name(kind), name, refused,
                          known.empty() ? "none" : known));
}

void PluginRegistry::throw_wrong_interface(PluginKind kind, std::string_view name) {
  throw Error(fmt::format("{} plugin '{}' does not implement the {} interface of this sense", plugin_kind_name(kind),
                          name, plugin_kind_name(kind)),
              ErrorCategory::internal);
}

fs::path PluginRegistry::default_directory() {
  return fs::path(boost::dll::this_line_location()).parent_path() / "sense" / "plugins";
}

}  // namespace sense
