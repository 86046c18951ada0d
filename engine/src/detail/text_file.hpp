#pragma once
// A whole text file read into memory, bounded: a device or an endless pipe
// (/dev/zero) given as a file is refused instead of read for ever.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace sense::detail {

// The content of `file`, at most `limit` bytes. Throws sense::Error (input) with
// one line when the file is missing, a directory, unreadable or larger; `what`
// names what the file should have been in those lines ("a problem file").
std::string read_bounded_text(const std::filesystem::path& file, std::size_t limit, std::string_view what);

}  // namespace sense::detail
