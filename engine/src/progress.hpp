#pragma once
// A progress bar on stderr, shown only on a terminal and only once the work
// has run for a second (short runs stay quiet), and the progress observer of
// log.hpp told every 100 ms. Not thread-safe: update it from one thread.
#include <chrono>
#include <cstdint>
#include <string>

namespace sense::detail {

class Progress {
 public:
  Progress(std::string label, std::uint64_t total, bool enabled);
  ~Progress();
  void update(std::uint64_t done);
  void finish();

 private:
  std::string label_;
  std::uint64_t total_;
  bool enabled_;
  bool shown_ = false, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_, observed_{};
};

}  // namespace sense::detail
