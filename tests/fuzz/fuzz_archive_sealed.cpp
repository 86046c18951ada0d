// The .sense reader behind its envelope (docs/fuzzing.md): each input gets
// its total length and trailer (CRC-32, end marker) fixed before decoding, so
// that mutations reach the checks of the metadata, the layout, the payloads
// and the sections.
#include "archive_input.hpp"

#include "detail/archive_seal.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  sense::fuzz::init_context();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(sense::fuzz::text_of(data, size));
  sense::detail::seal_archive_bytes(bytes);
  sense::fuzz::decode_input(bytes);
  return 0;
}
