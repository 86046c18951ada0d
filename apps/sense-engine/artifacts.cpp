#include "artifacts.hpp"

#include <sense/context.hpp>
#include <sense/error.hpp>

#include <fmt/format.h>

namespace sense::cli {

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

}  // namespace sense::cli
