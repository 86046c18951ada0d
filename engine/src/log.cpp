#include <sense/log.hpp>

#include "detail/progress_line.hpp"

#include <atomic>
#include <mutex>
#include <cstdio>
#include <string>

namespace sense::log {
namespace {
std::atomic<Level> current_level{Level::normal};
std::mutex observer_mutex;
ProgressObserver observer;

void emit(const char* prefix, std::string_view message) {
  std::string line(prefix);
  line.append(message);
  line.push_back('\n');
  detail::erase_progress_line();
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

void set_progress_observer(ProgressObserver o) {
  const std::lock_guard<std::mutex> lock(observer_mutex);
  observer = std::move(o);
}

void progress(std::string_view stage, std::uint64_t done, std::uint64_t total) {
  ProgressObserver o;
  {
    const std::lock_guard<std::mutex> lock(observer_mutex);
    o = observer;
  }
  if (o) o(stage, done, total);
}

}  // namespace sense::log
