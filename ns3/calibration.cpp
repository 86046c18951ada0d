#include "calibration.hpp"

#include "channel_config.hpp"

#include <sense/error.hpp>
#include <sense/progress.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace sense::ns3cosim {
namespace {

// The smallest and the q-quantile of the delivered packets' delays (periods).
std::pair<int, int> covered(const std::vector<PacketRecord>& packets, double q) {
  std::vector<double> periods;
  for (const PacketRecord& p : packets) {
    if (p.periods) periods.push_back(*p.periods);
  }
  std::sort(periods.begin(), periods.end());
  return {static_cast<int>(periods.front()), static_cast<int>(quantile(periods, q))};
}

}  // namespace

CalibrationResult calibrate(const Calibration& cal) {
  const auto start = std::chrono::steady_clock::now();
  if (!(cal.tau > 0) || !std::isfinite(cal.tau)) throw Error("--tau: expected a period > 0", ErrorCategory::usage);
  if (!(cal.phase > 0 && cal.phase < 1))
    throw Error(fmt::format("--phase {}: expected a fraction of the period in (0, 1)", cal.phase),
                ErrorCategory::usage);
  if (!(cal.quantile > 0 && cal.quantile <= 1))
    throw Error(fmt::format("--quantile {}: expected a share in (0, 1]", cal.quantile), ErrorCategory::usage);
  if (cal.steps == 0 || cal.runs == 0) throw Error("--steps and --runs must be at least 1", ErrorCategory::usage);
  if (cal.measurement_bytes < 16 || cal.action_bytes < 16 || cal.measurement_bytes > 1472 || cal.action_bytes > 1472)
    throw Error("packet sizes: expected 16 to 1472 bytes (one UDP datagram in one Ethernet frame)",
                ErrorCategory::usage);

  CalibrationResult result;
  const double tau = cal.tau, phase = cal.phase;
  ProgressStage progress("calibration", cal.runs);
  for (std::size_t r = 0; r < cal.runs; ++r) {
    progress.update(r, fmt::format("run {} of {}", r + 1, cal.runs));
    std::vector<PacketRecord> sensor, actuator;
    auto stamped = [](std::size_t k, std::size_t bytes) {
      std::vector<std::uint8_t> p(bytes, 0);
      for (std::size_t i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(k >> (8 * i));
      return p;
    };
    auto step_of = [](const std::vector<std::uint8_t>& p) {
      std::size_t k = 0;
      for (std::size_t i = 0; i < 8; ++i) k |= static_cast<std::size_t>(p[i]) << (8 * i);
      return k;
    };
    ns3net::LoopCallbacks loop;
    loop.sample = [&](std::size_t k) -> std::optional<std::vector<std::uint8_t>> {
      if (k == cal.steps) return std::nullopt;
      sensor.push_back({r, k, static_cast<double>(k) * tau, std::nullopt, std::nullopt});
      return stamped(k, cal.measurement_bytes);
    };
    loop.control = [&](std::size_t k) -> std::optional<std::vector<std::uint8_t>> {
      actuator.push_back({r, k, (static_cast<double>(k) + phase) * tau, std::nullopt, std::nullopt});
      return stamped(k, cal.action_bytes);
    };
    loop.measurement_arrived = [&](const std::vector<std::uint8_t>& p, double time) {
      PacketRecord& rec = sensor.at(step_of(p));
      rec.arrived = time;
      rec.periods = measurement_periods(time, tau, phase, rec.step);
    };
    loop.action_arrived = [&](const std::vector<std::uint8_t>& p, double time) {
      PacketRecord& rec = actuator.at(step_of(p));
      rec.arrived = time;
      rec.periods = action_periods(time, tau, rec.step);
    };
    try {
      // Ten periods of grace: what arrives later than that is lost to any model worth its name.
      ns3net::run_channel(cal.channel, tau, phase * tau, 10 * tau, cal.seed + r, loop);
    } catch (const std::invalid_argument& e) {
      throw Error(fmt::format("the channel: {}", e.what()));
    }
    result.sensor_packets.insert(result.sensor_packets.end(), sensor.begin(), sensor.end());
    result.actuator_packets.insert(result.actuator_packets.end(), actuator.begin(), actuator.end());
  }
  const auto arrived = [](const std::vector<PacketRecord>& v) {
    return std::any_of(v.begin(), v.end(), [](const PacketRecord& p) { return p.arrived.has_value(); });
  };
  if (!arrived(result.sensor_packets) || !arrived(result.actuator_packets))
    throw Error(
        "no packet arrived over this channel (stations out of range, or a channel overloaded from the start): no model covers it");

  // The delay bounds covering the quantile; what lies beyond counts as lost.
  const auto [s_lo, s_hi] = covered(result.sensor_packets, cal.quantile);
  const auto [a_lo, a_hi] = covered(result.actuator_packets, cal.quantile);
  result.bounds = checked_delay_bounds({s_lo + 1, s_hi + 1}, {std::max(1, a_lo), std::max(1, a_hi)}, "calibration");
  result.sensor = report_of(result.sensor_packets, ChannelBounds{s_lo, s_hi, -1});
  result.actuator = report_of(result.actuator_packets, ChannelBounds{a_lo, a_hi, -1});
  result.sensor_losses = static_cast<int>(result.sensor.longest_loss_run);
  result.actuator_losses = static_cast<int>(result.actuator.longest_loss_run);

  const DelayBounds& b = result.bounds;
  const bool lossless = result.sensor_losses == 0 && result.actuator_losses == 0;
  nlohmann::json& s = result.summary;
  s["channel"] = to_json(cal.channel);
  s["tau"] = tau;
  s["phase"] = phase;
  s["steps"] = cal.steps;
  s["runs"] = cal.runs;
  s["seed"] = cal.seed;
  s["quantile"] = cal.quantile;
  s["packet_bytes"] = {{"measurement", cal.measurement_bytes}, {"action", cal.action_bytes}};
  s["sensor"] = result.sensor.to_json();
  s["actuator"] = result.actuator.to_json();
  s["bounds"] = to_json(b);
  s["losses"] = {{"sensor", result.sensor_losses}, {"actuator", result.actuator_losses}};
  // What to give expand: time-varying delays under rule information (with the losses as rule
  // options), and the constant delays that cover the same maxima (prolonged: no losses).
  std::string information =
      fmt::format("--rule information --sc {}:{} --ca {}:{}", b.sc_min, b.sc_max, b.ca_min, b.ca_max);
  if (result.sensor_losses > 0) information += fmt::format(" --rule-option sc_losses={}", result.sensor_losses);
  if (result.actuator_losses > 0) information += fmt::format(" --rule-option ca_losses={}", result.actuator_losses);
  s["expand"] = {{"information", information},
                 {"prolonged",
                  lossless ? nlohmann::json(fmt::format("--rule prolonged --sc {} --ca {}", b.sc_max, b.ca_max))
                           : nlohmann::json()}};
  s["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sense::ns3cosim
