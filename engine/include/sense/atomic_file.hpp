#pragma once
// Writes a file through a temporary in the same directory, flushed and renamed
// into place, so that an existing file is never left half-written.
#include <sense/export.hpp>

#include <filesystem>
#include <functional>
#include <iosfwd>

namespace sense {

// Calls `write` with a stream on a temporary file next to `path`, then renames
// it over `path`. If anything fails (including `write` throwing), the temporary
// is removed, `path` is untouched and a sense::Error names the cause.
SENSE_API void write_file_atomically(const std::filesystem::path& path,
                                     const std::function<void(std::ostream&)>& write);

}  // namespace sense
