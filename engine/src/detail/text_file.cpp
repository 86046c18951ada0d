#include "detail/text_file.hpp"

#include <sense/error.hpp>

#include <fmt/format.h>

#include <fstream>

namespace sense::detail {

std::string read_bounded_text(const std::filesystem::path& file, std::size_t limit, std::string_view what) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw Error(fmt::format("'{}' does not exist", file.string()));
  if (std::filesystem::is_directory(file, ec))
    throw Error(fmt::format("'{}' is a directory, not {}", file.string(), what));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot open '{}'", file.string()));
  // One byte more than the limit tells a file of exactly `limit` bytes from a larger one.
  std::string text(limit + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw Error(fmt::format("cannot read '{}'", file.string()));
  if (text.size() > limit) {
    const std::string size = limit % (std::size_t{1} << 20) == 0 ? fmt::format("{} MiB", limit >> 20)
                                                                 : fmt::format("{} bytes", limit);
    throw Error(fmt::format("'{}' is larger than {}: not {}", file.string(), size, what));
  }
  return text;
}

}  // namespace sense::detail
