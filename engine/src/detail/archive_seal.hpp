#pragma once
// The envelope of a .sense file as encode_archive closes it. Exposed so that the
// fuzz targets (tests/fuzz) can re-seal mutated bytes: a mutation then gets past
// the length and checksum check and reaches the checks of the content behind it.
#include <sense/export.hpp>

#include <string>

namespace sense::detail {

// Writes bytes.size() into the header's total-length field and rewrites the
// trailer (the CRC-32 of everything before it, the end marker). Bytes too short
// for a header and a trailer are left as they are.
SENSE_API void seal_archive_bytes(std::string& bytes);

}  // namespace sense::detail
