#pragma once
// Progress of long work (docs/cli.md, "Progress"), one stage at a time: the
// abstraction's successor boxes, a rule's expansion, a fixed point, a
// verification, an export, simulation runs. A stage is shown two ways:
//   - to the progress observer of log.hpp (a binding's callback), at most every 100 ms;
//   - while terminal progress is on (sense-engine turns it on when stderr is a
//     terminal and neither --quiet nor --json is given), as one line on stderr,
//     redrawn in place at most every 100 ms once the stage has run for a second
//     (SENSE_PROGRESS_AFTER=S: after S seconds; the tests use 0), and erased when
//     the stage ends or a message is written to stderr. The elapsed time ticks
//     even when the work gives no updates (a rule's expansion in its plugin).
#include <sense/export.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace sense {

SENSE_API void set_terminal_progress(bool on) noexcept;
SENSE_API bool terminal_progress() noexcept;

class SENSE_API ProgressStage {
 public:
  // total 0: a counter without an end. draw: on a terminal, draw the line even when terminal
  // progress is off (AbstractionOptions::progress).
  explicit ProgressStage(std::string label, std::uint64_t total = 0, bool draw = false);
  ~ProgressStage();
  ProgressStage(const ProgressStage&) = delete;
  ProgressStage& operator=(const ProgressStage&) = delete;

  // Whether update() would show anything now: lets a caller skip formatting a detail.
  bool due() const noexcept;
  // From one thread at a time. `detail`: what the line shows after the count (e.g. a set's size).
  void update(std::uint64_t done, std::string_view detail = {});
  void finish();  // the observer's last call and the line erased (the destructor does it too)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sense
