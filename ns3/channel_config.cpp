#include "channel_config.hpp"

#include <sense/error.hpp>

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>

namespace sense::ns3cosim {
namespace {

using ns3net::ChannelConfig;

// ns-3 aborts the process on a value it cannot parse (and divides by a rate of 0, or loops on
// one): everything is checked here first. The rate in bit/s, or none when it does not parse.
std::optional<double> bits_per_second(const std::string& s) {
  static const std::regex rate(R"(^([0-9]+(\.[0-9]+)?)(bps|b/s|kbps|Kbps|kb/s|Mbps|Mb/s|Gbps|Gb/s)$)");
  std::smatch m;
  if (!std::regex_match(s, m, rate)) return std::nullopt;
  const std::string unit = m[3];
  const double scale = unit[0] == 'G' ? 1e9 : unit[0] == 'M' ? 1e6 : unit[0] == 'k' || unit[0] == 'K' ? 1e3 : 1;
  return std::stod(m[1]) * scale;
}

// The fixed data modes ns-3 knows for each standard (the rate manager's DataMode).
const std::vector<std::string>& modes_of(const std::string& standard) {
  static const std::vector<std::string> a = {"OfdmRate6Mbps",  "OfdmRate9Mbps",  "OfdmRate12Mbps", "OfdmRate18Mbps",
                                             "OfdmRate24Mbps", "OfdmRate36Mbps", "OfdmRate48Mbps", "OfdmRate54Mbps"};
  static const std::vector<std::string> b = {"DsssRate1Mbps", "DsssRate2Mbps", "DsssRate5_5Mbps", "DsssRate11Mbps"};
  static const std::vector<std::string> g = {
      "ErpOfdmRate6Mbps",  "ErpOfdmRate9Mbps",  "ErpOfdmRate12Mbps", "ErpOfdmRate18Mbps", "ErpOfdmRate24Mbps",
      "ErpOfdmRate36Mbps", "ErpOfdmRate48Mbps", "ErpOfdmRate54Mbps", "DsssRate1Mbps",     "DsssRate11Mbps"};
  static const std::vector<std::string> n = {"HtMcs0", "HtMcs1", "HtMcs2", "HtMcs3",
                                             "HtMcs4", "HtMcs5", "HtMcs6", "HtMcs7"};
  static const std::vector<std::string> none;
  if (standard == "802.11a") return a;
  if (standard == "802.11b") return b;
  if (standard == "802.11g") return g;
  if (standard == "802.11n") return n;
  return none;
}

std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const std::string& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  std::string where(const toml::node& n) const { return fmt::format("{}:{}", file_, n.source().begin.line); }
  [[noreturn]] void fail(const toml::node& n, const std::string& what) const {
    throw Error(fmt::format("{}: {}", where(n), what));
  }
  std::string text(const toml::node& n, const std::string& key) const {
    if (!n.is_string()) fail(n, fmt::format("{}: expected a string", key));
    return *n.value<std::string>();
  }
  double number(const toml::node& n, const std::string& key, double lo, bool open_lo) const {
    const std::optional<double> v = n.value<double>();
    if (!v || !std::isfinite(*v) || *v < lo || (open_lo && *v == lo))
      fail(n, fmt::format("{}: expected a number {} {}", key, open_lo ? ">" : ">=", lo));
    return *v;
  }
  std::size_t count(const toml::node& n, const std::string& key, std::size_t lo, std::size_t hi) const {
    const std::optional<std::int64_t> v = n.value<std::int64_t>();
    if (!n.is_integer() || !v || *v < static_cast<std::int64_t>(lo) || *v > static_cast<std::int64_t>(hi))
      fail(n, fmt::format("{}: expected an integer in [{}, {}]", key, lo, hi));
    return static_cast<std::size_t>(*v);
  }
  std::string rate(const toml::node& n, const std::string& key) const {
    const std::string r = text(n, key);
    const std::optional<double> bps = bits_per_second(r);
    if (!bps) fail(n, fmt::format("{} '{}': expected a data rate such as 10Mbps or 250kbps", key, r));
    if (*bps < 1000 || *bps > 1e11) fail(n, fmt::format("{} '{}': expected a data rate from 1kbps to 100Gbps", key, r));
    return r;
  }

 private:
  std::string file_;
};

ChannelConfig parse(const std::string& text, const std::string& file) {
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw Error(fmt::format("{}:{}:{}: {}", file, e.source().begin.line, e.source().begin.column, e.description()));
  }
  const Reader r(file);
  ChannelConfig c;
  const toml::node* type = root.get("type");
  if (!type) throw Error(fmt::format("{}: no channel type (type = \"csma\" or \"wifi\")", file));
  const std::string kind = r.text(*type, "type");
  if (kind != "csma" && kind != "wifi") r.fail(*type, fmt::format("type '{}': expected csma or wifi", kind));
  c.kind = kind == "csma" ? ChannelConfig::Kind::csma : ChannelConfig::Kind::wifi;
  const bool csma = c.kind == ChannelConfig::Kind::csma;
  for (const auto& [key, node] : root) {
    const std::string k(key.str());
    if (k == "type") continue;
    if (k == "queue") {
      c.queue_packets = r.count(node, k, 1, 1000000);
    } else if (csma && k == "data_rate") {
      c.data_rate = r.rate(node, k);
    } else if (csma && k == "propagation_delay") {
      c.propagation_delay = r.number(node, k, 0, false);
    } else if (!csma && k == "standard") {
      c.standard = r.text(node, k);
      if (modes_of(c.standard).empty())
        r.fail(node, fmt::format("standard '{}': expected 802.11a, 802.11b, 802.11g or 802.11n", c.standard));
    } else if (!csma && k == "mode") {
      c.wifi_mode = r.text(node, k);
    } else if (!csma && k == "distance") {
      c.distance = r.number(node, k, 0, true);
      if (c.distance > 1000) r.fail(node, "distance: expected at most 1000 metres (one cell)");
    } else if (k == "bottleneck") {
      const toml::table* t = node.as_table();
      if (!t) r.fail(node, "bottleneck: expected a table");
      ChannelConfig::Bottleneck b;
      for (const auto& [bk, bn] : *t) {
        const std::string x(bk.str());
        if (x == "data_rate")
          b.data_rate = r.rate(bn, "bottleneck.data_rate");
        else if (x == "delay")
          b.delay = r.number(bn, "bottleneck.delay", 0, false);
        else if (x == "queue")
          b.queue_packets = r.count(bn, "bottleneck.queue", 1, 1000000);
        else
          r.fail(bn, fmt::format("unknown key 'bottleneck.{}' (data_rate, delay, queue)", x));
      }
      c.bottleneck = b;
    } else if (k == "cross_traffic") {
      const toml::table* t = node.as_table();
      if (!t) r.fail(node, "cross_traffic: expected a table");
      for (const auto& [ck, cn] : *t) {
        const std::string x(ck.str());
        if (x == "stations")
          c.cross_stations = r.count(cn, "cross_traffic.stations", 0, 200);
        else if (x == "rate")
          c.cross_rate = r.rate(cn, "cross_traffic.rate");
        else if (x == "packet_bytes")
          c.cross_packet_bytes = r.count(cn, "cross_traffic.packet_bytes", 12, 1472);
        else if (x == "on")
          c.cross_on = r.number(cn, "cross_traffic.on", 0, true);
        else if (x == "off")
          c.cross_off = r.number(cn, "cross_traffic.off", 0, false);
        else
          r.fail(cn, fmt::format("unknown key 'cross_traffic.{}' (stations, rate, packet_bytes, on, off)", x));
      }
    } else {
      r.fail(node,
             fmt::format("unknown key '{}' for a {} channel ({})", k, kind,
                         csma ? "data_rate, propagation_delay, queue, bottleneck, cross_traffic"
                              : "standard, mode, distance, queue, bottleneck, cross_traffic"));
    }
  }
  if (!csma && !c.wifi_mode.empty()) {
    const auto& modes = modes_of(c.standard);
    if (std::find(modes.begin(), modes.end(), c.wifi_mode) == modes.end()) {
      throw Error(
          fmt::format("{}: mode '{}' is not a data mode of {} ({})", file, c.wifi_mode, c.standard, joined(modes)));
    }
  }
  return c;
}

}  // namespace

ns3net::ChannelConfig read_channel(const std::string& name) {
  if (name == "csma") return ChannelConfig{};
  if (name == "wifi") {
    ChannelConfig c;
    c.kind = ChannelConfig::Kind::wifi;
    return c;
  }
  const std::filesystem::path file(name);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw Error(fmt::format("--channel '{}': expected csma, wifi or a channel file (.toml)", name),
                ErrorCategory::usage);
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw Error(fmt::format("cannot read {}", name));
  return parse(text.str(), name);
}

nlohmann::json to_json(const ns3net::ChannelConfig& c) {
  nlohmann::json j;
  const bool csma = c.kind == ChannelConfig::Kind::csma;
  j["type"] = csma ? "csma" : "wifi";
  if (csma) {
    j["data_rate"] = c.data_rate;
    j["propagation_delay"] = c.propagation_delay;
  } else {
    j["standard"] = c.standard;
    j["mode"] = c.wifi_mode.empty() ? nlohmann::json() : nlohmann::json(c.wifi_mode);
    j["distance"] = c.distance;
  }
  j["queue"] = c.queue_packets;
  if (c.bottleneck) {
    j["bottleneck"] = {
        {"data_rate", c.bottleneck->data_rate}, {"delay", c.bottleneck->delay}, {"queue", c.bottleneck->queue_packets}};
  } else {
    j["bottleneck"] = nullptr;
  }
  j["cross_traffic"] = {{"stations", c.cross_stations},
                        {"rate", c.cross_rate},
                        {"packet_bytes", c.cross_packet_bytes},
                        {"on", c.cross_on},
                        {"off", c.cross_off}};
  return j;
}

}  // namespace sense::ns3cosim
