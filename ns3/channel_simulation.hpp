#pragma once
// The network of a co-simulation in ns-3. The plant's sensor and actuator sit
// on one medium (a CSMA bus or an 802.11 cell). The remote controller is on the
// same medium, or, with a bottleneck, on a LAN of its own behind a
// point-to-point link (the plant's uplink) whose queue every packet between the
// two sides shares. Cross-traffic stations send UDP to a sink: on one medium
// all of them on it; with a bottleneck half of them on each side, each sending
// across it. The sensor sends one UDP packet at each sampling instant k·tau,
// the controller one at k·tau + phase; the callbacks fill them and receive them.
//
// This layer is compiled as C++17 and shows neither ns-3 nor sense types:
// ns-3.37's headers do not compile as C++20, and the sense side (C++20) must not
// see them.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace sense::ns3net {

struct ChannelConfig {
  enum class Kind { csma, wifi };
  Kind kind = Kind::csma;
  // CSMA: the bus's rate and propagation delay.
  std::string data_rate = "10Mbps";
  double propagation_delay = 2e-6;  // seconds
  // 802.11 (ad hoc, one cell): the standard, the rate manager's fixed data mode (empty: the
  // ideal rate manager) and the distance of every station from the cell's centre.
  std::string standard = "802.11g";
  std::string wifi_mode;  // e.g. ErpOfdmRate6Mbps
  double distance = 5;  // metres
  // Every device's transmit queue, in packets (a full queue drops).
  std::size_t queue_packets = 100;
  // Cross traffic: stations sending UDP to a sink, each on/off with exponential periods
  // (mean seconds; off 0: always on) at `cross_rate` while on.
  std::size_t cross_stations = 0;
  std::string cross_rate = "1Mbps";
  std::size_t cross_packet_bytes = 1000;
  double cross_on = 1, cross_off = 0;
  // The link between the plant's medium and the controller's LAN (none: one medium).
  struct Bottleneck {
    std::string data_rate = "1Mbps";
    double delay = 0.01;  // seconds, one way
    std::size_t queue_packets = 50;
  };
  std::optional<Bottleneck> bottleneck;
};

struct LoopCallbacks {
  // At k·tau (k = 0, 1, ...) on the plant: the plant is at instant k; the sensor's payload, or
  // none when the run is over (nothing more is sent).
  std::function<std::optional<std::vector<std::uint8_t>>(std::size_t k)> sample;
  // At k·tau + phase on the controller: the action's payload, or none (the controller sends nothing).
  std::function<std::optional<std::vector<std::uint8_t>>(std::size_t k)> control;
  // Arrivals (simulated seconds) at the controller and at the actuator.
  std::function<void(const std::vector<std::uint8_t>& payload, double time)> measurement_arrived;
  std::function<void(const std::vector<std::uint8_t>& payload, double time)> action_arrived;
};

struct ChannelRunStats {
  double simulated_seconds = 0;
  std::uint64_t cross_packets_received = 0;  // at the sink
};

// Runs one co-simulation: from the first instant until `sample` returns none, then `grace`
// seconds more for packets in flight. `seed` is ns-3's run number (independent streams per
// seed). Throws std::invalid_argument for a configuration ns-3 refuses (its message).
ChannelRunStats run_channel(const ChannelConfig& config, double tau, double phase, double grace, std::uint64_t seed,
                            const LoopCallbacks& loop);

}  // namespace sense::ns3net
