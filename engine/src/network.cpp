#include <sense/error.hpp>
#include <sense/network.hpp>

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <string>

namespace sense {

NetworkBounds network_bounds(const DelayBounds& d, const ExecutionSemantics& e) {
  NetworkBounds b;
  b.sensor_max = static_cast<double>(d.sc_max - 1);
  b.sensor_min = e.measurement == ExecutionSemantics::MeasurementUse::freshest ? static_cast<double>(d.sc_min - 1)
                                                                               : 0.0;
  b.actuator_max = static_cast<double>(d.ca_max);
  b.sensor_losses = e.sensor_losses;
  b.actuator_losses = e.actuator_losses;
  return b;
}

namespace {

std::optional<double> number(std::string s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  if (b == std::string::npos) return std::nullopt;
  s = s.substr(b, e - b + 1);
  double v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace

std::vector<PacketDelays> read_delay_trace(const std::filesystem::path& file, const NetworkBounds& bounds) {
  std::ifstream in(file);
  if (!in) throw Error(fmt::format("{}: cannot read the delay trace", file.string()));
  std::vector<PacketDelays> out;
  std::string line;
  std::size_t number_of_line = 0;
  bool first = true;  // the first line that is not a comment may be a header
  const double sc = bounds.sensor_max, ca = bounds.actuator_max;
  while (std::getline(in, line)) {
    ++number_of_line;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t\r")] == '#') continue;
    const auto comma = line.find(',');
    const auto s = comma == std::string::npos ? std::nullopt : number(line.substr(0, comma));
    const auto a = comma == std::string::npos ? std::nullopt : number(line.substr(comma + 1));
    const bool header_allowed = first;
    first = false;
    if (!s || !a) {
      if (header_allowed) continue;
      throw Error(
          fmt::format("{}:{}: expected 'sensor,actuator' delays in sampling periods", file.string(), number_of_line));
    }
    if (*s < bounds.sensor_min - 1e-9 || *s > sc + 1e-9) {
      throw Error(fmt::format("{}:{}: sensor delay {} is outside the model's bounds [{}, {}] (periods)", file.string(),
                              number_of_line, *s, bounds.sensor_min, sc));
    }
    if (*a < 0 || *a > ca + 1e-9) {
      throw Error(fmt::format("{}:{}: actuator delay {} is outside the model's bounds [0, {}] (periods)", file.string(),
                              number_of_line, *a, ca));
    }
    out.push_back({*s, *a});
  }
  if (out.empty()) throw Error(fmt::format("{}: the delay trace has no lines", file.string()));
  return out;
}

Network::Network(NetworkBounds bounds, DelayProfile profile, std::vector<PacketDelays> trace, double sensor_dropout,
                 double actuator_dropout, std::uint64_t seed)
    : bounds_(bounds),
      profile_(profile),
      trace_(std::move(trace)),
      sensor_dropout_(sensor_dropout),
      actuator_dropout_(actuator_dropout),
      rng_(seed) {
  for (const double p : {sensor_dropout, actuator_dropout})
    if (!(p >= 0 && p <= 1)) throw Error(fmt::format("the dropout probability {} is not in [0, 1]", p));
  if (profile == DelayProfile::trace && trace_.empty()) throw Error("a trace delay profile needs a trace");
}

Network::Sent Network::send(std::size_t step) {
  PacketDelays d;
  switch (profile_) {
    case DelayProfile::max: d = {bounds_.sensor_max, bounds_.actuator_max}; break;
    case DelayProfile::uniform: {
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      d.sensor = bounds_.sensor_min + unit(rng_) * (bounds_.sensor_max - bounds_.sensor_min);
      d.actuator = unit(rng_) * bounds_.actuator_max;
      break;
    }
    case DelayProfile::trace: d = trace_[step % trace_.size()]; break;
  }
  Sent out{d.sensor, d.actuator};
  if (sensor_dropout_ > 0 || actuator_dropout_ > 0) {
    std::bernoulli_distribution sensor(sensor_dropout_), actuator(actuator_dropout_);
    // Drawn for both channels every step (the same sequence whatever the bounds), then kept
    // within the bounds: a packet that would make one loss too many in a row arrives.
    const bool sensor_lost = sensor(rng_), actuator_lost = actuator(rng_);
    if (sensor_lost && (bounds_.sensor_losses < 0 || lost_sensor_ < bounds_.sensor_losses)) out.sensor.reset();
    if (actuator_lost && (bounds_.actuator_losses < 0 || lost_actuator_ < bounds_.actuator_losses))
      out.actuator.reset();
  }
  lost_sensor_ = out.sensor ? 0 : lost_sensor_ + 1;
  lost_actuator_ = out.actuator ? 0 : lost_actuator_ + 1;
  return out;
}

}  // namespace sense
