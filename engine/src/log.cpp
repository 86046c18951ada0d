#include <sense/log.hpp>

#include <atomic>
#include <cstdio>
#include <string>

namespace sense::log {
namespace {
std::atomic<Level> current_level{Level::normal};

void emit(const char* prefix, std::string_view message) {
  std::string line(prefix);
  line.append(message);
  line.push_back('\n');
  std::fwrite(line.data(), 1, line.size(), stderr);
}
}  // namespace

void set_level(Level level) noexcept { current_level = level; }
Level level() noexcept { return current_level; }
void info(std::string_view message) {
  if (current_level >= Level::normal) emit("", message);
}
void detail(std::string_view message) {
  if (current_level >= Level::verbose) emit("  ", message);
}
void warning(std::string_view message) {
  if (current_level >= Level::normal) emit("warning: ", message);
}

}  // namespace sense::log
