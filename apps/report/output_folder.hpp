#pragma once
// The output folder of a command that writes several files.
#include <sense/error.hpp>

#include <fmt/format.h>

#include <filesystem>
#include <system_error>

namespace sense::cli {

// Creates the folder (with its parents) or says in one line why it cannot: a file already at
// the path, no permission.
inline void make_output_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw Error(fmt::format("cannot create the output folder '{}' ({})", dir.string(),
                            ec ? ec.message() : "a file of that name is in the way"));
  }
}

}  // namespace sense::cli
