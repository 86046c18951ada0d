// The .sense reader on raw bytes (docs/fuzzing.md): the envelope (magic,
// length, checksum) rejects almost every mutation; fuzz_archive_sealed gets
// past it.
#include "archive_input.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  sense::fuzz::init_context();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sense::fuzz::decode_input(sense::fuzz::text_of(data, size));
  return 0;
}
