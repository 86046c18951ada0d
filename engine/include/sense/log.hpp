#pragma once
// Diagnostics on stderr (stdout is for results and --json). Quiet suppresses
// everything but errors; verbose adds details (GC, fixed-point iterations).
#include <sense/export.hpp>

#include <cstdint>
#include <functional>
#include <string_view>

namespace sense::log {

enum class Level { quiet = 0, normal = 1, verbose = 2 };

SENSE_API void set_level(Level level) noexcept;
SENSE_API Level level() noexcept;
SENSE_API void info(std::string_view message);  // shown unless quiet
SENSE_API void detail(std::string_view message);  // shown when verbose
SENSE_API void warning(std::string_view message);  // shown unless quiet

// Progress of long work, for a binding's callback (the Python module's sense.set_progress): the
// abstraction's successor boxes (done of total states), every fixed-point iteration of synthesis
// ("synthesis", iterations so far, total 0: unknown). At most every 100 ms per stage, and once at
// the end of the abstraction. The observer runs on the thread doing the work (perhaps a worker
// thread, perhaps a destructor) and must not throw. None by default.
using ProgressObserver = std::function<void(std::string_view stage, std::uint64_t done, std::uint64_t total)>;
SENSE_API void set_progress_observer(ProgressObserver observer);
SENSE_API void progress(std::string_view stage, std::uint64_t done, std::uint64_t total);

}  // namespace sense::log
