#include <sense/artifact_files.hpp>

#include <filesystem>

#include <sense/context.hpp>
#include <sense/error.hpp>

#include <fmt/format.h>

namespace sense {

NcsFile read_ncs(const std::string& path) {
  Archive a = read_archive(path, Context::get());
  try {
    NcsModel m = ncs_model_from(a);
    return {std::move(a), std::move(m)};
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", path, e.what()), e.category());
  }
}

ControllerFile read_controller(const std::string& path) {
  Archive a = read_archive(path, Context::get());
  try {
    Controller c = controller_from(a);
    return {std::move(a), std::move(c)};
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", path, e.what()), e.category());
  }
}

std::optional<std::string> recorded_file(const nlohmann::json& provenance, const char* key,
                                         const std::string& artifact) {
  if (!provenance.contains(key) || !provenance[key].is_string()) return std::nullopt;
  const std::string path = provenance[key].get<std::string>();
  if (std::filesystem::exists(path)) return path;
  const std::filesystem::path near = std::filesystem::path(artifact).parent_path() /
      std::filesystem::path(path).filename();
  if (std::filesystem::exists(near)) return near.string();
  return path;  // reading it will say that it is missing
}

}  // namespace sense
