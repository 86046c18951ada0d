#include <sense/error.hpp>
#include <sense/memory.hpp>

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>

namespace sense {
namespace {

std::optional<std::uint64_t> read_number(const std::string& path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word) || word == "max") return std::nullopt;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(word.c_str(), &end, 10);
  if (end == word.c_str() || *end != '\0') return std::nullopt;
  return v;
}

// What the address-space limit (ulimit -v) leaves: the limit less what the process maps now.
std::optional<std::uint64_t> address_space_left() {
  rlimit rl{};
  if (getrlimit(RLIMIT_AS, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) return std::nullopt;
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0;
  statm >> pages;
  const std::uint64_t mapped = pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
  return rl.rlim_cur > mapped ? rl.rlim_cur - mapped : 1;
}

// What the cgroup (v2) memory limit leaves: memory.max less memory.current.
std::optional<std::uint64_t> cgroup_memory_left() {
  std::ifstream self("/proc/self/cgroup");
  std::string line, path;
  while (std::getline(self, line)) {
    if (line.rfind("0::", 0) == 0) path = line.substr(3);
  }
  if (path.empty()) return std::nullopt;
  const std::string dir = "/sys/fs/cgroup" + (path == "/" ? std::string() : path);
  const auto max = read_number(dir + "/memory.max");
  if (!max) return std::nullopt;
  const std::uint64_t current = read_number(dir + "/memory.current").value_or(0);
  return *max > current ? *max - current : 1;
}

}  // namespace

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
  // The tighter of the limits on this process: ulimit -v and a container's cgroup.
  for (const auto& left : {address_space_left(), cgroup_memory_left()}) {
    if (left && (available == 0 || *left < available)) available = *left;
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
