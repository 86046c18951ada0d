#pragma once
// The delaying network of a closed-loop simulation: per-packet delays for the
// sensor-to-controller and controller-to-actuator channels, within the bounds
// an NCS model covers (docs/simulation.md, "The network"):
//   sensor packets:   delay in [sensor_min, sensor_max] periods: [0, sc_max - 1] when the
//                     controller buffers measurements to a fixed age, [sc_min - 1, sc_max - 1]
//                     when it uses the freshest;
//   actuator packets: delay in [0, ca_max] periods (the actuator applies a packet at a
//                     sampling instant, at least ca_min and at most ca_max periods after it
//                     was sent).
// Packets may be lost (dropouts), at most as many in a row as the bounds say, and
// since every packet draws its own delay they may arrive out of order.
#include <sense/export.hpp>
#include <sense/delay_bounds.hpp>
#include <sense/ncs_structure.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <random>
#include <vector>

namespace sense {

enum class DelayProfile { max, uniform, trace };

// One line of a delay trace: the delays (periods) of the packets sent at one step.
struct PacketDelays {
  double sensor = 0;
  double actuator = 0;
};

// What the network may do, in sampling periods.
struct NetworkBounds {
  double sensor_min = 0, sensor_max = 0;
  double actuator_max = 1;
  int sensor_losses = -1, actuator_losses = -1;  // most consecutive lost packets; -1: no limit
};
// The network a model covers: its delays, and the losses its semantics covers.
SENSE_API NetworkBounds network_bounds(const DelayBounds& delays, const ExecutionSemantics& semantics);

// Reads a trace file: CSV lines "sensor,actuator" (periods; a header line and
// '#' comments allowed), replayed cyclically. Throws sense::Error naming the
// line when a delay lies outside `bounds` or a line is malformed.
SENSE_API std::vector<PacketDelays> read_delay_trace(const std::filesystem::path& file, const NetworkBounds& bounds);

class SENSE_API Network {
 public:
  // `dropout`: the probability that a packet is lost, within the loss bounds.
  Network(NetworkBounds bounds, DelayProfile profile, std::vector<PacketDelays> trace, double dropout,
          std::uint64_t seed)
      : Network(bounds, profile, std::move(trace), dropout, dropout, seed) {}
  // The same, with a probability per channel (a lossy radio link to the controller, a wired one
  // to the actuator).
  Network(NetworkBounds bounds, DelayProfile profile, std::vector<PacketDelays> trace, double sensor_dropout,
          double actuator_dropout, std::uint64_t seed);

  // The packets sent at step `step`: their delays, or nothing when lost.
  struct Sent {
    std::optional<double> sensor, actuator;
  };
  Sent send(std::size_t step);

  const NetworkBounds& bounds() const noexcept { return bounds_; }

 private:
  NetworkBounds bounds_;
  DelayProfile profile_;
  std::vector<PacketDelays> trace_;
  double sensor_dropout_, actuator_dropout_;
  std::mt19937_64 rng_;
  int lost_sensor_ = 0, lost_actuator_ = 0;  // in a row, so far
};

}  // namespace sense
