#pragma once
// The closed loop over an ns-3 network (docs/simulation.md, "Over a simulated
// network"): the plant (the problem's ODE, with its disturbance) sampled at
// k·tau, its measurement sent in a timestamped UDP packet; the remote
// controller (sense::RemoteSession: what it received and sent, nothing else)
// running at k·tau + phase·tau on the packets that arrived; the actuator
// (sense::Actuator) applying the newest action that has arrived at a sampling
// instant. The model's timing maps onto the network so: a measurement taken at
// step t that arrives at time a is usable at the first controller step k with
// k·tau + phase·tau >= a (its delay: k - t periods; one younger than the
// model's minimum waits, one older than its maximum is dropped, "late"); an
// action sent at step t that arrives at a can act from the first instant
// j·tau >= a (its delay j - t; beyond ca_max it is never applied, "late").
#include "channel_simulation.hpp"
#include "packet_statistics.hpp"

#include <sense/plugin_registry.hpp>
#include <sense/simulate_stage.hpp>
#include <sense/simulation.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sense::ns3cosim {

struct CoSimulation {
  // The controller, its model and problem, x0, run lengths, policy, disturbance, runs and seed
  // (its network fields are unused: the network is ns-3's).
  SimulateStage stage;
  ns3net::ChannelConfig channel;
  double phase = 0.5;  // the controller's step, in periods after each sampling instant (0 < phase < 1)
};

struct CoSimulationResult {
  Controller controller;  // on the model's layout
  std::vector<double> initial;
  std::vector<SimulationRun> runs;
  std::optional<std::size_t> first_violation;
  std::vector<std::string> target_names;
  std::vector<PacketRecord> sensor_packets, actuator_packets;  // every run's, in send order
  ChannelReport sensor, actuator;
  // Run 0's delays (sensor, actuator) per step in periods, as `sense-engine simulate --delays
  // trace` reads them: replayed there it is the same run. None when a packet was lost or late.
  std::optional<std::vector<std::pair<int, int>>> replay;
  nlohmann::json summary;  // sense-ns3 run --json, but for the files it writes
};

// Throws sense::Error for a bad file, option or channel.
CoSimulationResult co_simulate(const CoSimulation& cosim, const PluginRegistry& registry);

// The payload sizes the loop sends (bytes): what a calibration must send to see the same network.
std::size_t measurement_bytes(std::size_t state_dimension, std::size_t input_dimension, bool acknowledgements);
std::size_t action_bytes(std::size_t input_dimension);

}  // namespace sense::ns3cosim
