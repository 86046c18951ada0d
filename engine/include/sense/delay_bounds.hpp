#pragma once
// DelayBounds: the network delays an NCS model covers, in sampling periods
// (DESIGN.md 4). The one shape in which delays travel: the command line
// (`--sc`, `--ca`, `--delays`), problem files (`delays`), the metadata of
// .sense files and every JSON summary ({"sc": [min, max], "ca": [min, max]}).
#include <sense/export.hpp>

#include <nlohmann/json_fwd.hpp>

#include <string>
#include <string_view>
#include <utility>

namespace sense {

struct DelayBounds {
  int sc_min = 1, sc_max = 1;  // sensor-to-controller (state slots N = sc_max)
  int ca_min = 1, ca_max = 1;  // controller-to-actuator (input slots M = ca_max)

  bool constant() const noexcept { return sc_min == sc_max && ca_min == ca_max; }
  friend bool operator==(const DelayBounds&, const DelayBounds&) = default;
};

// Checks the bounds (every bound at least 1, min <= max); `what` names the
// source in messages (e.g. "--delays"). Throws sense::Error.
SENSE_API DelayBounds checked_delay_bounds(std::pair<int, int> sc, std::pair<int, int> ca, std::string_view what);
// One channel: "N" (constant) or "MIN:MAX". Throws sense::Error(usage) when it does not parse.
SENSE_API std::pair<int, int> parse_delay_range(std::string_view text, std::string_view what);
// Both channels: "N,M" or "Nmin:Nmax,Mmin:Mmax".
SENSE_API DelayBounds parse_delay_bounds(std::string_view text, std::string_view what);

// "2,2" for constant delays, "1:2,1:3" for ranges (what parse_delay_bounds reads).
SENSE_API std::string to_string(const DelayBounds& bounds);
// {"sc": [min, max], "ca": [min, max]}.
SENSE_API nlohmann::json to_json(const DelayBounds& bounds);
// The JSON form (checked); throws sense::Error naming `what` when it is malformed.
SENSE_API DelayBounds delay_bounds_from_json(const nlohmann::json& j, std::string_view what);

}  // namespace sense
