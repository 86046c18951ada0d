// ns-3 side of the co-simulation (C++17; see channel_simulation.hpp).
#include "channel_simulation.hpp"

#include <ns3/applications-module.h>
#include <ns3/core-module.h>
#include <ns3/csma-module.h>
#include <ns3/internet-module.h>
#include <ns3/mobility-module.h>
#include <ns3/network-module.h>
#include <ns3/point-to-point-module.h>
#include <ns3/traffic-control-module.h>
#include <ns3/wifi-module.h>

#include <cmath>
#include <stdexcept>

namespace sense::ns3net {
namespace {

constexpr std::uint16_t controller_port = 5000, actuator_port = 5001, sink_port = 6000;

ns3::WifiStandard wifi_standard(const std::string& s) {
  if (s == "802.11a") return ns3::WIFI_STANDARD_80211a;
  if (s == "802.11b") return ns3::WIFI_STANDARD_80211b;
  if (s == "802.11g") return ns3::WIFI_STANDARD_80211g;
  if (s == "802.11n") return ns3::WIFI_STANDARD_80211n;
  throw std::invalid_argument("wifi standard '" + s + "': expected 802.11a, 802.11b, 802.11g or 802.11n");
}

std::vector<std::uint8_t> payload_of(ns3::Ptr<ns3::Packet> p) {
  std::vector<std::uint8_t> bytes(p->GetSize());
  p->CopyData(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
  return bytes;
}

ns3::NetDeviceContainer install_csma(const ChannelConfig& c, const ns3::NodeContainer& nodes) {
  ns3::CsmaHelper csma;
  csma.SetChannelAttribute("DataRate", ns3::StringValue(c.data_rate));
  csma.SetChannelAttribute("Delay", ns3::TimeValue(ns3::Seconds(c.propagation_delay)));
  csma.SetQueue("ns3::DropTailQueue<Packet>", "MaxSize",
                ns3::QueueSizeValue(ns3::QueueSize(std::to_string(c.queue_packets) + "p")));
  return csma.Install(nodes);
}

ns3::NetDeviceContainer install_wifi(const ChannelConfig& c, const ns3::NodeContainer& nodes) {
  ns3::Config::SetDefault("ns3::WifiMacQueue::MaxSize",
                          ns3::QueueSizeValue(ns3::QueueSize(std::to_string(c.queue_packets) + "p")));
  ns3::WifiHelper wifi;
  wifi.SetStandard(wifi_standard(c.standard));
  if (c.wifi_mode.empty()) {
    wifi.SetRemoteStationManager("ns3::IdealWifiManager");
  } else {
    wifi.SetRemoteStationManager("ns3::ConstantRateWifiManager", "DataMode", ns3::StringValue(c.wifi_mode),
                                 "ControlMode", ns3::StringValue(c.wifi_mode));
  }
  ns3::YansWifiChannelHelper channel = ns3::YansWifiChannelHelper::Default();
  ns3::YansWifiPhyHelper phy;
  phy.SetChannel(channel.Create());
  ns3::WifiMacHelper mac;
  mac.SetType("ns3::AdhocWifiMac");
  ns3::NetDeviceContainer devices = wifi.Install(phy, mac, nodes);
  // Every station on a circle around the cell's centre.
  ns3::MobilityHelper mobility;
  ns3::Ptr<ns3::ListPositionAllocator> positions = ns3::CreateObject<ns3::ListPositionAllocator>();
  const double n = static_cast<double>(nodes.GetN());
  for (std::uint32_t i = 0; i < nodes.GetN(); ++i) {
    const double angle = 2 * M_PI * static_cast<double>(i) / n;
    positions->Add(ns3::Vector(c.distance * std::cos(angle), c.distance * std::sin(angle), 0));
  }
  mobility.SetPositionAllocator(positions);
  mobility.SetMobilityModel("ns3::ConstantPositionMobilityModel");
  mobility.Install(nodes);
  return devices;
}

std::string exponential(double mean) { return "ns3::ExponentialRandomVariable[Mean=" + std::to_string(mean) + "]"; }

}  // namespace

ChannelRunStats run_channel(const ChannelConfig& c, double tau, double phase, double grace, std::uint64_t seed,
                            const LoopCallbacks& loop) {
  using namespace ns3;
  RngSeedManager::SetSeed(1);
  RngSeedManager::SetRun(seed);
  Ipv4AddressGenerator::Reset();
  const bool split = c.bottleneck.has_value();
  const std::size_t remote_cross = split ? c.cross_stations / 2 : 0;
  const std::size_t local_cross = c.cross_stations - remote_cross;
  // The plant's medium: sensor, actuator, [controller | router], sink, cross stations.
  NodeContainer medium;
  medium.Create(static_cast<std::uint32_t>(4 + local_cross));
  Ptr<Node> sensor_node = medium.Get(0), actuator_node = medium.Get(1), local_sink = medium.Get(3);
  NodeContainer remote;  // with a bottleneck: router, controller, sink, cross stations
  if (split) remote.Create(static_cast<std::uint32_t>(3 + remote_cross));
  Ptr<Node> controller_node = split ? remote.Get(1) : medium.Get(2);
  Ptr<Node> remote_sink = split ? remote.Get(2) : local_sink;

  NetDeviceContainer medium_devices = c.kind == ChannelConfig::Kind::csma ? install_csma(c, medium)
                                                                          : install_wifi(c, medium);
  InternetStackHelper stack;
  stack.Install(medium);
  if (split) stack.Install(remote);
  Ipv4AddressHelper ip("10.1.0.0", "255.255.0.0");
  Ipv4InterfaceContainer medium_ifs = ip.Assign(medium_devices);
  NetDeviceContainer all_devices = medium_devices;
  Ipv4InterfaceContainer remote_ifs;
  if (split) {
    PointToPointHelper link;
    link.SetDeviceAttribute("DataRate", StringValue(c.bottleneck->data_rate));
    link.SetChannelAttribute("Delay", TimeValue(Seconds(c.bottleneck->delay)));
    link.SetQueue("ns3::DropTailQueue<Packet>", "MaxSize",
                  QueueSizeValue(QueueSize(std::to_string(c.bottleneck->queue_packets) + "p")));
    NetDeviceContainer uplink = link.Install(medium.Get(2), remote.Get(0));
    Ipv4AddressHelper(("10.2.0.0"), "255.255.255.0").Assign(uplink);
    // The controller's LAN: switched Ethernet at 1 Gbit/s (it is not the bottleneck).
    CsmaHelper lan;
    lan.SetChannelAttribute("DataRate", StringValue("1Gbps"));
    lan.SetChannelAttribute("Delay", TimeValue(MicroSeconds(1)));
    NetDeviceContainer lan_devices = lan.Install(remote);
    remote_ifs = Ipv4AddressHelper("10.3.0.0", "255.255.0.0").Assign(lan_devices);
    all_devices.Add(uplink);
    all_devices.Add(lan_devices);
    Ipv4GlobalRoutingHelper::PopulateRoutingTables();
  }
  // The device queues are the queues (Assign installs a traffic-control queue in front of each).
  TrafficControlHelper().Uninstall(all_devices);
  // Static ARP, as a deployed control network configures it: no resolution delays the first packets.
  NeighborCacheHelper().PopulateNeighborCache();
  auto address_of = [&](Ptr<Node> n) { return n->GetObject<Ipv4>()->GetAddress(1, 0).GetLocal(); };

  Ptr<Socket> at_controller = Socket::CreateSocket(controller_node, UdpSocketFactory::GetTypeId());
  at_controller->Bind(InetSocketAddress(Ipv4Address::GetAny(), controller_port));
  at_controller->SetRecvCallback(Callback<void, Ptr<Socket>>([&loop](Ptr<Socket> s) {
    while (Ptr<Packet> p = s->Recv()) loop.measurement_arrived(payload_of(p), Simulator::Now().GetSeconds());
  }));
  Ptr<Socket> at_actuator = Socket::CreateSocket(actuator_node, UdpSocketFactory::GetTypeId());
  at_actuator->Bind(InetSocketAddress(Ipv4Address::GetAny(), actuator_port));
  at_actuator->SetRecvCallback(Callback<void, Ptr<Socket>>([&loop](Ptr<Socket> s) {
    while (Ptr<Packet> p = s->Recv()) loop.action_arrived(payload_of(p), Simulator::Now().GetSeconds());
  }));
  Ptr<Socket> sensor = Socket::CreateSocket(sensor_node, UdpSocketFactory::GetTypeId());
  sensor->Connect(InetSocketAddress(address_of(controller_node), controller_port));
  Ptr<Socket> controller = Socket::CreateSocket(controller_node, UdpSocketFactory::GetTypeId());
  controller->Connect(InetSocketAddress(address_of(actuator_node), actuator_port));

  // Cross traffic: the medium's stations send to the far side's sink (the one sink without a
  // bottleneck), the remote LAN's stations to the medium's.
  ApplicationContainer sinks;
  PacketSinkHelper sink_helper("ns3::UdpSocketFactory", InetSocketAddress(Ipv4Address::GetAny(), sink_port));
  if (c.cross_stations > 0) {
    sinks.Add(sink_helper.Install(local_sink));
    if (split) sinks.Add(sink_helper.Install(remote_sink));
  }
  auto cross_from = [&](Ptr<Node> station, Ptr<Node> to, std::size_t i) {
    OnOffHelper onoff("ns3::UdpSocketFactory", InetSocketAddress(address_of(to), sink_port));
    onoff.SetAttribute("DataRate", DataRateValue(DataRate(c.cross_rate)));
    onoff.SetAttribute("PacketSize", UintegerValue(static_cast<std::uint32_t>(c.cross_packet_bytes)));
    if (c.cross_off <= 0) {
      onoff.SetAttribute("OnTime", StringValue("ns3::ConstantRandomVariable[Constant=1e9]"));
      onoff.SetAttribute("OffTime", StringValue("ns3::ConstantRandomVariable[Constant=0]"));
    } else {
      onoff.SetAttribute("OnTime", StringValue(exponential(c.cross_on)));
      onoff.SetAttribute("OffTime", StringValue(exponential(c.cross_off)));
    }
    ApplicationContainer app = onoff.Install(station);
    // Staggered starts: the stations do not begin in lock step.
    app.Start(Seconds(tau * static_cast<double>(i) / static_cast<double>(c.cross_stations)));
  };
  for (std::size_t i = 0; i < local_cross; ++i)
    cross_from(medium.Get(static_cast<std::uint32_t>(4 + i)), remote_sink, i);
  for (std::size_t i = 0; i < remote_cross; ++i)
    cross_from(remote.Get(static_cast<std::uint32_t>(3 + i)), local_sink, local_cross + i);

  // The sampling instants: the sensor sends at k·tau, the controller at k·tau + phase.
  std::function<void(std::size_t)> instant = [&](std::size_t k) {
    const std::optional<std::vector<std::uint8_t>> measurement = loop.sample(k);
    if (!measurement) {
      Simulator::Stop(Seconds(grace));
      return;
    }
    sensor->Send(Create<Packet>(measurement->data(), static_cast<std::uint32_t>(measurement->size())));
    Simulator::Schedule(Seconds(phase), [&, k] {
      if (const auto action = loop.control(k))
        controller->Send(Create<Packet>(action->data(), static_cast<std::uint32_t>(action->size())));
    });
    Simulator::Schedule(Seconds(static_cast<double>(k + 1) * tau) - Simulator::Now(), [&, k] { instant(k + 1); });
  };
  Simulator::Schedule(Seconds(0), [&] { instant(0); });
  try {
    Simulator::Run();
  } catch (...) {
    Simulator::Destroy();
    throw;
  }
  ChannelRunStats stats;
  stats.simulated_seconds = Simulator::Now().GetSeconds();
  for (std::uint32_t i = 0; i < sinks.GetN(); ++i) {
    const Ptr<PacketSink> s = DynamicCast<PacketSink>(sinks.Get(i));
    stats.cross_packets_received += s->GetTotalRx() / std::max<std::uint64_t>(1, c.cross_packet_bytes);
  }
  Simulator::Destroy();
  return stats;
}

}  // namespace sense::ns3net
