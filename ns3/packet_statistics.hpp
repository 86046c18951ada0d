#pragma once
// What the network did to the packets of a co-simulation or a calibration run,
// per channel, against the bounds a model covers: delays in seconds and as the
// model counts them (sampling periods), losses, and the packets beyond the bounds.
#include <nlohmann/json.hpp>

#include <cstddef>
#include <map>
#include <optional>
#include <vector>

namespace sense::ns3cosim {

struct PacketRecord {
  std::size_t run = 0;
  std::size_t step = 0;  // the sampling step it belongs to (its time stamp)
  double sent = 0;  // simulated seconds
  std::optional<double> arrived;
  // The delay as the model counts it, in periods: for a measurement the controller step it
  // is first usable at minus its step; for an action the first sampling instant at which the
  // actuator can apply it minus its step. None: lost.
  std::optional<int> periods;
};

// A packet's delay as the model counts it, in periods (co_simulation.hpp): a measurement taken at
// `step` that arrives at `time` (seconds) first serves the controller step k with
// k·tau + phase·tau >= time; an action sent at `step` first acts at the instant j with j·tau >= time.
int measurement_periods(double time, double tau, double phase, std::size_t step);
int action_periods(double time, double tau, std::size_t step);

// The bounds of one channel, in periods: a packet is on time when periods <= max; at most
// `losses` consecutive packets may be lost or late (-1: no limit).
struct ChannelBounds {
  int min = 0, max = 0;
  int losses = -1;
};

struct ChannelReport {
  std::size_t sent = 0, delivered = 0, lost = 0, late = 0;
  std::size_t longest_loss_run = 0;  // consecutive lost or late packets
  std::size_t loss_runs_beyond = 0;  // runs of them longer than the bound allows
  std::vector<double> delays;  // seconds, of the delivered packets
  std::map<int, std::size_t> periods;  // histogram of the delivered packets' delays (periods)
  std::optional<ChannelBounds> bounds;

  bool within_bounds() const noexcept { return late == 0 && loss_runs_beyond == 0; }
  nlohmann::json to_json() const;
};

// The report of one channel's packets (in send order per run); `bounds` none: nothing is late.
ChannelReport report_of(const std::vector<PacketRecord>& packets, const std::optional<ChannelBounds>& bounds);

// The q-quantile (0..1) of sorted values (nearest rank).
double quantile(const std::vector<double>& sorted, double q);

}  // namespace sense::ns3cosim
