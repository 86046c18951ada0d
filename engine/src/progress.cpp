#include <sense/log.hpp>
#include <sense/progress.hpp>

#include "detail/progress_line.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <thread>

namespace sense {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto redraw_every = std::chrono::milliseconds(100);
constexpr auto tick_every = std::chrono::milliseconds(250);

std::atomic<bool> terminal_on{false};
std::mutex line_mutex;  // the one progress line on stderr
bool line_shown = false;

// Seconds a stage runs before its line appears: SENSE_PROGRESS_AFTER, else 1.
double show_after() {
  static const double after = [] {
    const char* v = std::getenv("SENSE_PROGRESS_AFTER");
    if (!v) return 1.0;
    char* end = nullptr;
    const double s = std::strtod(v, &end);
    return end != v && s >= 0 ? s : 1.0;
  }();
  return after;
}

void erase_locked() {
  if (!line_shown) return;
  std::fputs("\r\x1b[K", stderr);
  std::fflush(stderr);
  line_shown = false;
}

}  // namespace

namespace detail {
void erase_progress_line() {
  const std::lock_guard<std::mutex> lock(line_mutex);
  erase_locked();
}
}  // namespace detail

void set_terminal_progress(bool on) noexcept { terminal_on = on; }
bool terminal_progress() noexcept { return terminal_on; }

struct ProgressStage::Impl {
  std::string label;
  std::uint64_t total = 0;
  bool draw = false;
  Clock::time_point start = Clock::now(), last_update{}, last_observed{}, last_drawn{};
  std::mutex m;  // done and detail, shared with the ticker
  std::uint64_t done = 0;
  std::string detail;
  bool finished = false;
  std::condition_variable stop;
  std::thread ticker;

  double seconds(Clock::time_point now) const { return std::chrono::duration<double>(now - start).count(); }

  // The line, from the state under m.
  std::string text(Clock::time_point now) const {
    std::string out = label;
    if (total > 0) {
      const double fraction = std::min(1.0, static_cast<double>(done) / static_cast<double>(total));
      const int width = 30, filled = static_cast<int>(fraction * width);
      out +=
          fmt::format(" [{}{}] {:3.0f}%", std::string(filled, '#'), std::string(width - filled, ' '), fraction * 100);
    } else if (!detail.empty() || done > 0) {
      out += ":";
    }
    if (!detail.empty()) {
      out += " " + detail;
    } else if (total == 0 && done > 0) {
      out += fmt::format(" {}", done);
    }
    out += fmt::format("  {:.1f} s", seconds(now));
    return out;
  }

  void draw_now(Clock::time_point now) {
    std::string line;
    {
      const std::lock_guard<std::mutex> lock(m);
      if (finished) return;
      line = text(now);
      last_drawn = now;
    }
    const std::lock_guard<std::mutex> lock(line_mutex);
    std::fprintf(stderr, "\r%s\x1b[K", line.c_str());
    std::fflush(stderr);
    line_shown = true;
  }

  bool may_draw(Clock::time_point now) const { return draw && seconds(now) >= show_after(); }
};

ProgressStage::ProgressStage(std::string label, std::uint64_t total, bool draw) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.label = std::move(label);
  s.total = total;
  s.draw = (draw || terminal_on) && ::isatty(STDERR_FILENO);
  if (!s.draw) return;
  if (show_after() == 0) s.draw_now(Clock::now());
  // The elapsed time ticks on between updates (and for work that gives none).
  s.ticker = std::thread([&s] {
    std::unique_lock<std::mutex> lock(s.m);
    while (!s.finished) {
      s.stop.wait_for(lock, tick_every);
      if (s.finished) break;
      const auto now = Clock::now();
      if (s.may_draw(now) && now - s.last_drawn >= tick_every) {
        lock.unlock();
        s.draw_now(now);
        lock.lock();
      }
    }
  });
}

ProgressStage::~ProgressStage() { finish(); }

bool ProgressStage::due() const noexcept { return Clock::now() - impl_->last_update >= redraw_every; }

void ProgressStage::update(std::uint64_t done, std::string_view detail) {
  Impl& s = *impl_;
  const auto now = Clock::now();
  {
    const std::lock_guard<std::mutex> lock(s.m);
    if (s.finished) return;
    s.done = done;
    s.detail.assign(detail);
  }
  if (now - s.last_update < redraw_every) return;
  s.last_update = now;
  if (now - s.last_observed >= redraw_every) {
    s.last_observed = now;
    log::progress(s.label, done, s.total);
  }
  if (s.may_draw(now)) s.draw_now(now);
}

void ProgressStage::finish() {
  Impl& s = *impl_;
  std::uint64_t done = 0;
  {
    const std::lock_guard<std::mutex> lock(s.m);
    if (s.finished) return;
    s.finished = true;
    done = s.total ? s.total : s.done;
  }
  s.stop.notify_all();
  if (s.ticker.joinable()) s.ticker.join();
  log::progress(s.label, done, s.total);
  if (s.draw) detail::erase_progress_line();
}

}  // namespace sense
