#pragma once
// Memory estimates made before large allocations, so that a model too large
// for the machine is refused with the estimate instead of being killed.
#include <sense/export.hpp>

#include <cstdint>
#include <string>
#include <string_view>

namespace sense {

// Bytes the system can still give us: the least of MemAvailable, what the address-space
// limit (ulimit -v) and the cgroup's memory.max leave this process, and the environment
// variable SENSE_MEMORY_LIMIT (bytes).
SENSE_API std::uint64_t available_memory();
// Throws sense::Error (resource) with the estimate when `bytes` exceed what is available.
SENSE_API void require_memory(double bytes, std::string_view what);
SENSE_API std::string format_bytes(double bytes);

}  // namespace sense
