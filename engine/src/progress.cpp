#include "progress.hpp"

#include <sense/log.hpp>

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace sense::detail {

Progress::Progress(std::string label, std::uint64_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled && ::isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

Progress::~Progress() { finish(); }

void Progress::update(std::uint64_t done) {
  const auto now = std::chrono::steady_clock::now();
  if (now - observed_ >= std::chrono::milliseconds(100)) {
    observed_ = now;
    log::progress(label_, done, total_);
  }
  if (!enabled_) return;
  if (now - start_ < std::chrono::seconds(1) || now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  shown_ = true;
  const double fraction = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  const int width = 30;
  const int filled = static_cast<int>(fraction * width);
  const double seconds = std::chrono::duration<double>(now - start_).count();
  std::fprintf(stderr, "\r%s [%s%s] %3.0f%%  %.1f s", label_.c_str(), std::string(filled, '#').c_str(),
               std::string(width - filled, ' ').c_str(), fraction * 100, seconds);
  std::fflush(stderr);
}

void Progress::finish() {
  if (!finished_) {
    finished_ = true;
    log::progress(label_, total_, total_);
  }
  if (shown_) {
    std::fprintf(stderr, "\r%s\r", std::string(label_.size() + 50, ' ').c_str());
    std::fflush(stderr);
    shown_ = false;
  }
}

}  // namespace sense::detail
