#pragma once
// Calibration: the channel run with the loop's traffic (one measurement at each
// sampling instant, one action phase·tau later, of the loop's sizes) and no
// controller, to see which delay and loss bounds a model must cover for it:
// the delays as the model counts them (periods), their histogram and quantiles,
// and the bounds that cover a chosen quantile, the packets beyond it counted as
// lost (docs/simulation.md, "Choosing the bounds").
#include "channel_simulation.hpp"
#include "packet_statistics.hpp"

#include <sense/delay_bounds.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sense::ns3cosim {

struct Calibration {
  ns3net::ChannelConfig channel;
  double tau = 1;
  double phase = 0.5;
  std::size_t steps = 1000, runs = 1;
  std::uint64_t seed = 1;
  std::size_t measurement_bytes = 32, action_bytes = 32;
  double quantile = 1;  // the share of delivered packets the delay bounds cover
};

struct CalibrationResult {
  std::vector<PacketRecord> sensor_packets, actuator_packets;
  ChannelReport sensor, actuator;  // against the suggested bounds
  DelayBounds bounds;  // time-varying: --sc MIN:MAX --ca MIN:MAX
  int sensor_losses = 0, actuator_losses = 0;  // consecutive packets lost or beyond the bounds
  nlohmann::json summary;
};

// Throws sense::Error for bad options (usage) or a channel nothing arrives over.
CalibrationResult calibrate(const Calibration& calibration);

}  // namespace sense::ns3cosim
