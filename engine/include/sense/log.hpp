#pragma once
// Diagnostics on stderr (stdout is for results and --json). Quiet suppresses
// everything but errors; verbose adds details (GC, fixed-point iterations).
#include <sense/export.hpp>

#include <string_view>

namespace sense::log {

enum class Level { quiet = 0, normal = 1, verbose = 2 };

SENSE_API void set_level(Level level) noexcept;
SENSE_API Level level() noexcept;
SENSE_API void info(std::string_view message);  // shown unless quiet
SENSE_API void detail(std::string_view message);  // shown when verbose
SENSE_API void warning(std::string_view message);  // shown unless quiet

}  // namespace sense::log
