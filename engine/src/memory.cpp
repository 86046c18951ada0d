#include <sense/error.hpp>
#include <sense/memory.hpp>

#include <fmt/format.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>

namespace sense {

std::uint64_t available_memory() {
  std::uint64_t available = 0;
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::uint64_t kib = 0;
  std::string unit;
  while (meminfo >> key >> kib >> unit) {
    if (key == "MemAvailable:") {
      available = kib * 1024;
      break;
    }
  }
  if (available == 0) {
    const long pages = sysconf(_SC_AVPHYS_PAGES);
    const long page = sysconf(_SC_PAGESIZE);
    if (pages > 0 && page > 0) available = static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page);
  }
  if (const char* limit = std::getenv("SENSE_MEMORY_LIMIT")) {
    char* end = nullptr;
    const unsigned long long value = std::strtoull(limit, &end, 10);
    if (end != limit && *end == '\0' && (available == 0 || value < available)) available = value;
  }
  return available;
}

std::string format_bytes(double bytes) {
  static const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int unit = 0;
  while (bytes >= 1024 && unit < 6) {
    bytes /= 1024;
    ++unit;
  }
  if (bytes >= 1024) return fmt::format("{:.3g} {}", bytes, units[unit]);
  return unit == 0 ? fmt::format("{:.0f} {}", bytes, units[unit]) : fmt::format("{:.1f} {}", bytes, units[unit]);
}

void require_memory(double bytes, std::string_view what) {
  const std::uint64_t available = available_memory();
  if (available != 0 && bytes > static_cast<double>(available)) {
    throw Error(fmt::format("{} needs about {}, but only {} of memory is available", what, format_bytes(bytes),
                            format_bytes(static_cast<double>(available))),
                ErrorCategory::resource);
  }
}

}  // namespace sense
