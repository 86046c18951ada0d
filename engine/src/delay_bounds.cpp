#include <sense/delay_bounds.hpp>
#include <sense/error.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <charconv>

namespace sense {
namespace {

int whole(std::string_view t, std::string_view text, std::string_view what) {
  int v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size()) {
    throw Error(fmt::format("{} '{}': expected N or MIN:MAX (whole sampling periods)", what, text),
                ErrorCategory::usage);
  }
  return v;
}

}  // namespace

DelayBounds checked_delay_bounds(std::pair<int, int> sc, std::pair<int, int> ca, std::string_view what) {
  const DelayBounds d{sc.first, sc.second, ca.first, ca.second};
  // A measurement is at least its own step old (sensor bounds from 1, as in SENSE); an action
  // may act in the period it is sent (actuator bounds from 0: SCOTS's delay-free loop at 1,0).
  if (d.sc_min < 1 || d.ca_min < 0) {
    throw Error(fmt::format(
        "{} {}: a sensor bound must be at least 1 (the measurement's own step), an actuator bound at least 0", what,
        to_string(d)));
  }
  if (d.sc_min > d.sc_max || d.ca_min > d.ca_max)
    throw Error(fmt::format("{} {}: a minimum exceeds its maximum", what, to_string(d)));
  return d;
}

std::pair<int, int> parse_delay_range(std::string_view text, std::string_view what) {
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) {
    const int v = whole(text, text, what);
    return {v, v};
  }
  return {whole(text.substr(0, colon), text, what), whole(text.substr(colon + 1), text, what)};
}

DelayBounds parse_delay_bounds(std::string_view text, std::string_view what) {
  const std::size_t comma = text.find(',');
  if (comma == std::string_view::npos || text.find(',', comma + 1) != std::string_view::npos) {
    throw Error(fmt::format("{} '{}': expected N,M or Nmin:Nmax,Mmin:Mmax (whole sampling periods)", what, text),
                ErrorCategory::usage);
  }
  return checked_delay_bounds(parse_delay_range(text.substr(0, comma), what),
                              parse_delay_range(text.substr(comma + 1), what), what);
}

std::string to_string(const DelayBounds& d) {
  auto range = [](int lo, int hi) { return lo == hi ? std::to_string(lo) : fmt::format("{}:{}", lo, hi); };
  return range(d.sc_min, d.sc_max) + "," + range(d.ca_min, d.ca_max);
}

nlohmann::json to_json(const DelayBounds& d) { return {{"sc", {d.sc_min, d.sc_max}}, {"ca", {d.ca_min, d.ca_max}}}; }

DelayBounds delay_bounds_from_json(const nlohmann::json& j, std::string_view what) {
  auto range = [&](const char* key) -> std::pair<int, int> {
    const nlohmann::json& r = j.at(key);
    if (!r.is_array() || r.size() != 2 || !r[0].is_number_integer() || !r[1].is_number_integer()) {
      throw Error(fmt::format("{}: delays.{} must be [min, max] (whole periods)", what, key));
    }
    return {r[0].get<int>(), r[1].get<int>()};
  };
  try {
    if (!j.is_object()) throw Error(fmt::format("{}: delays must be {{\"sc\": [min, max], \"ca\": [min, max]}}", what));
    return checked_delay_bounds(range("sc"), range("ca"), what);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: malformed delays ({})", what, e.what()));
  }
}

}  // namespace sense
