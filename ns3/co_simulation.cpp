#include "co_simulation.hpp"

#include <sense/actuator.hpp>
#include <sense/error.hpp>
#include <sense/network.hpp>
#include <sense/progress.hpp>

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <random>

namespace sense::ns3cosim {
namespace {

using nlohmann::json;
using Payload = std::vector<std::uint8_t>;

// Packets: a header (magic, kind, acknowledgement flag, step) and the values, little-endian as
// the host is (both ends run in this process). Fixed sizes, so the control content cannot
// change what the network does to them.
constexpr std::uint32_t magic = 0x53454e53;  // "SENS"
constexpr std::uint8_t kind_measurement = 1, kind_action = 2;
constexpr std::size_t header_bytes = 16;

class PayloadWriter {
 public:
  PayloadWriter(std::uint8_t kind, std::size_t step, bool flag) {
    put(magic);
    bytes_.push_back(kind);
    bytes_.push_back(flag ? 1 : 0);
    bytes_.push_back(0);
    bytes_.push_back(0);
    put(static_cast<std::uint64_t>(step));
  }
  template <class T>
  void put(T v) {
    const auto at = bytes_.size();
    bytes_.resize(at + sizeof v);
    std::memcpy(bytes_.data() + at, &v, sizeof v);
  }
  Payload done() { return std::move(bytes_); }

 private:
  Payload bytes_;
};

class PayloadReader {
 public:
  PayloadReader(const Payload& p, std::uint8_t kind) : p_(p) {
    if (p.size() < header_bytes || get<std::uint32_t>() != magic || p[4] != kind)
      throw Error("internal: a packet of the co-simulation is malformed", ErrorCategory::internal);
    flag_ = p[5] != 0;
    at_ = 8;
    step_ = static_cast<std::size_t>(get<std::uint64_t>());
  }
  template <class T>
  T get() {
    T v{};
    if (at_ + sizeof v > p_.size())
      throw Error("internal: a packet of the co-simulation is truncated", ErrorCategory::internal);
    std::memcpy(&v, p_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  bool flag() const noexcept { return flag_; }
  std::size_t step() const noexcept { return step_; }

 private:
  const Payload& p_;
  std::size_t at_ = 0;
  bool flag_ = false;
  std::size_t step_ = 0;
};

// One run of the closed loop over the network.
class LoopRun {
 public:
  LoopRun(const PreparedLoop& p, const SimulationOptions& o, const NetworkBounds& bounds, double tau, double phase,
          std::size_t run, std::uint64_t seed)
      : p_(p),
        o_(o),
        bounds_(bounds),
        tau_(tau),
        phase_(phase),
        run_index_(run),
        xgrid_(p.controller.layout->slot(p.controller.ncs.plant_state).grid),
        ugrid_(p.controller.layout->slot(p.controller.input).grid),
        acks_(p.loop->semantics().acknowledgements),
        session_(*p.loop, o.initial, o.policy, seed),
        monitor_(*p.loop),
        actuator_(p.controller.ncs.delays, *ugrid_.indices_of(p.initial_input)),
        rng_(seed ^ 0xD1B54A32D192ED03ull),
        x_(o.initial),
        u_(p.initial_input) {}

  ns3net::LoopCallbacks callbacks() {
    ns3net::LoopCallbacks cb;
    cb.sample = [this](std::size_t k) { return sample(k); };
    cb.control = [this](std::size_t k) { return control(k); };
    cb.measurement_arrived = [this](const Payload& m, double t) { measurement_arrived(m, t); };
    cb.action_arrived = [this](const Payload& a, double t) { action_arrived(a, t); };
    return cb;
  }

  SimulationRun finish(std::vector<PacketRecord>& sensor, std::vector<PacketRecord>& actuator) {
    monitor_.finish(run_.length, o_.until_visits);
    run_.visits = monitor_.visits();
    run_.min_obstacle_distance = monitor_.min_obstacle_distance();
    run_.violation = monitor_.violation();
    for (const PacketRecord& r : sensor_) {
      if (!r.arrived) ++run_.lost_sensor;
      if (r.step < run_.steps.size() && r.arrived) run_.steps[r.step].sensor_delay = (*r.arrived - r.sent) / tau_;
    }
    for (const PacketRecord& r : actuator_packets_) {
      if (!r.arrived) ++run_.lost_actuator;
      if (r.step < run_.steps.size() && r.arrived) run_.steps[r.step].actuator_delay = (*r.arrived - r.sent) / tau_;
    }
    sensor.insert(sensor.end(), sensor_.begin(), sensor_.end());
    actuator.insert(actuator.end(), actuator_packets_.begin(), actuator_packets_.end());
    return std::move(run_);
  }

 private:
  // At k·tau: the plant reaches instant k under the input held since k-1; the specification is
  // checked; the actuator picks the input from k on; the sensor sends x(k).
  std::optional<Payload> sample(std::size_t k) {
    if (over_) return std::nullopt;
    if (k > 0) {
      std::vector<double> next(x_.size());
      if (o_.disturbance == DisturbanceMode::none) {
        p_.evaluator->post(x_.data(), u_.data(), next.data());
      } else {
        const std::vector<double> w = draw_disturbance(o_, x_.size(), rng_);
        p_.evaluator->post_disturbed(x_.data(), u_.data(), w.data(), next.data());
      }
      x_ = next;
    }
    SimulationStep s;
    s.step = k;
    s.time = static_cast<double>(k) * tau_;
    s.state = x_;
    monitor_.observe(k, x_);
    run_.length = k;
    const bool enough = o_.until_visits > 0 && monitor_.visited(o_.until_visits);
    if (monitor_.violation() || enough || k == o_.max_steps) {
      over_ = true;
      run_.steps.push_back(std::move(s));
      return std::nullopt;
    }
    const Element& applied = actuator_.apply(k);
    const std::vector<double> before = u_;
    u_ = ugrid_.values_of(applied);
    s.applied = u_;
    run_.steps.push_back(std::move(s));
    sensor_.push_back({run_index_, k, static_cast<double>(k) * tau_, std::nullopt, std::nullopt});
    PayloadWriter w(kind_measurement, k, acks_ && k > 0);
    for (double v : x_) w.put(v);
    if (acks_) {
      for (std::size_t i = 0; i < u_.size(); ++i) w.put(k > 0 ? before[i] : 0.0);
    }
    return w.done();
  }

  // At k·tau + phase·tau: the remote controller's step on what has arrived.
  std::optional<Payload> control(std::size_t k) {
    if (over_) return std::nullopt;
    std::vector<ReceivedMeasurement> usable;
    for (auto it = inbox_.begin(); it != inbox_.end();) {
      const double age = static_cast<double>(k) - static_cast<double>(it->taken_at);
      if (age > bounds_.sensor_max + 1e-9) {
        it = inbox_.erase(it);  // older than the model allows: as if lost
      } else if (age + 1e-9 >= bounds_.sensor_min) {
        usable.push_back(std::move(*it));
        it = inbox_.erase(it);
      } else {
        ++it;  // younger than the model's minimum: it waits
      }
    }
    SimulationStep& s = run_.steps[k];
    RemoteDecision d = session_.step(usable);
    s.measurement_step = d.measurement_step;
    s.measurement = std::move(d.measurement);
    s.consistent_states = d.consistent_states;
    s.ncs_state = d.ncs_state;
    s.mode = d.mode;
    if (d.contradicted) ++run_.mismatches;
    if (!d.action) {
      monitor_.violate(k, d.why);
      over_ = true;
      return std::nullopt;
    }
    s.action = *d.action;
    actuator_packets_.push_back({run_index_, k, (static_cast<double>(k) + phase_) * tau_, std::nullopt, std::nullopt});
    PayloadWriter w(kind_action, k, false);
    for (std::uint64_t i : *d.action) w.put(i);
    return w.done();
  }

  void measurement_arrived(const Payload& bytes, double time) {
    PayloadReader r(bytes, kind_measurement);
    ReceivedMeasurement m;
    m.taken_at = r.step();
    for (std::size_t i = 0; i < xgrid_.dimension(); ++i) m.state.push_back(r.get<double>());
    if (acks_) {
      std::vector<double> u;
      for (std::size_t i = 0; i < ugrid_.dimension(); ++i) u.push_back(r.get<double>());
      if (r.flag()) m.applied_before = std::move(u);
    }
    PacketRecord& rec = sensor_.at(m.taken_at);
    rec.arrived = time;
    rec.periods = measurement_periods(time, tau_, phase_, m.taken_at);
    inbox_.push_back(std::move(m));
  }

  void action_arrived(const Payload& bytes, double time) {
    PayloadReader r(bytes, kind_action);
    Element action;
    for (std::size_t i = 0; i < ugrid_.dimension(); ++i) action.push_back(r.get<std::uint64_t>());
    PacketRecord& rec = actuator_packets_.at(r.step());
    rec.arrived = time;
    rec.periods = action_periods(time, tau_, r.step());
    if (rec.periods <= static_cast<int>(bounds_.actuator_max)) actuator_.arrived(r.step(), std::move(action));
  }

  const PreparedLoop& p_;
  const SimulationOptions& o_;
  NetworkBounds bounds_;
  double tau_, phase_;
  std::size_t run_index_;
  const Grid& xgrid_;
  const Grid& ugrid_;
  bool acks_;
  RemoteSession session_;
  RunMonitor monitor_;
  Actuator actuator_;
  std::mt19937_64 rng_;
  std::vector<double> x_, u_;
  SimulationRun run_;
  bool over_ = false;
  std::vector<ReceivedMeasurement> inbox_;  // arrived, not yet usable
  std::vector<PacketRecord> sensor_, actuator_packets_;  // by step
};

// One run in the summary: how long, whether and where it failed, and what the network did.
json run_record(std::size_t r, const SimulationRun& run, const ChannelReport& sensor, const ChannelReport& actuator) {
  auto channel = [](const ChannelReport& c) {
    return json{{"lost", c.lost},
                {"late", c.late},
                {"longest_loss_run", c.longest_loss_run},
                {"max_periods", c.periods.empty() ? json() : json(c.periods.rbegin()->first)}};
  };
  return {{"run", r},
          {"steps", run.length},
          {"violation", run.violation ? json{{"step", run.violation->step}, {"what", run.violation->what}} : json()},
          {"mismatches", run.mismatches},
          {"sensor", channel(sensor)},
          {"actuator", channel(actuator)},
          {"within_bounds", sensor.within_bounds() && actuator.within_bounds()}};
}

// The delays of run 0 as simulate's delay trace (one line per step, in periods), when no packet
// was lost or late: a measurement at its usable step (held to the minimum), an action at its
// first applicable instant.
std::optional<std::vector<std::pair<int, int>>> replay_trace(const CoSimulationResult& r, const ChannelBounds& sensor,
                                                             const ChannelBounds& actuator) {
  std::vector<std::pair<int, int>> lines;
  for (std::size_t i = 0; i < r.sensor_packets.size() && r.sensor_packets[i].run == 0; ++i) {
    if (i >= r.actuator_packets.size() || r.actuator_packets[i].run != 0) break;
    const std::optional<int> s = r.sensor_packets[i].periods, a = r.actuator_packets[i].periods;
    if (!s || !a || *s > sensor.max || *a > actuator.max) return std::nullopt;
    lines.emplace_back(std::max(*s, sensor.min), *a);
  }
  if (lines.empty()) return std::nullopt;
  return lines;
}

}  // namespace

std::size_t measurement_bytes(std::size_t n, std::size_t m, bool acks) {
  return header_bytes + 8 * n + (acks ? 8 * m : 0);
}
std::size_t action_bytes(std::size_t m) { return header_bytes + 8 * m; }

CoSimulationResult co_simulate(const CoSimulation& cosim, const PluginRegistry& registry) {
  const auto start = std::chrono::steady_clock::now();
  const SimulateStage& stage = cosim.stage;
  if (!(cosim.phase > 0 && cosim.phase < 1))
    throw Error(fmt::format("--phase {}: expected a fraction of the period in (0, 1)", cosim.phase),
                ErrorCategory::usage);
  if (stage.runs == 0) throw Error("--runs must be at least 1", ErrorCategory::usage);
  const std::unique_ptr<PreparedLoop> prepared = prepare_closed_loop(stage, registry);
  const Controller& c = prepared->controller;
  const SimulationOptions options = simulation_options(stage, *prepared);
  const NetworkBounds bounds = network_bounds(c.ncs.delays, prepared->loop->semantics());
  const double tau = prepared->problem.sampling.tau;
  if (stage.before_runs) stage.before_runs(c);

  CoSimulationResult result{c, prepared->initial, {}, {}, prepared->loop->target_names(), {}, {}, {}, {}, {}, {}};
  const double grace = (bounds.sensor_max + bounds.actuator_max + 2) * tau;
  const ChannelBounds sensor_bounds{static_cast<int>(bounds.sensor_min), static_cast<int>(bounds.sensor_max),
                                    bounds.sensor_losses};
  const ChannelBounds actuator_bounds{c.ncs.delays.ca_min, static_cast<int>(bounds.actuator_max),
                                      bounds.actuator_losses};
  json per_run = json::array();
  double simulated = 0;
  std::uint64_t cross = 0;
  ProgressStage progress("ns-3 runs", stage.runs);
  for (std::size_t r = 0; r < stage.runs; ++r) {
    // The seeds of the controller's choices and of the disturbance as simulate derives them: given
    // the same delays, a run here and simulate's run r are the same run.
    LoopRun run(*prepared, options, bounds, tau, cosim.phase, r, (stage.seed + r) * 0x9E3779B97F4A7C15ull + 1);
    ns3net::ChannelRunStats stats;
    try {
      stats = ns3net::run_channel(cosim.channel, tau, cosim.phase * tau, grace, stage.seed + r, run.callbacks());
    } catch (const std::invalid_argument& e) {
      throw Error(fmt::format("the channel: {}", e.what()));
    }
    simulated += stats.simulated_seconds;
    cross += stats.cross_packets_received;
    const std::size_t sensor_from = result.sensor_packets.size(), actuator_from = result.actuator_packets.size();
    SimulationRun one = run.finish(result.sensor_packets, result.actuator_packets);
    per_run.push_back(run_record(
        r, one,
        report_of(
            {result.sensor_packets.begin() + static_cast<std::ptrdiff_t>(sensor_from), result.sensor_packets.end()},
            sensor_bounds),
        report_of({result.actuator_packets.begin() + static_cast<std::ptrdiff_t>(actuator_from),
                   result.actuator_packets.end()},
                  actuator_bounds)));
    if (one.violation && !result.first_violation) result.first_violation = r;
    if (r >= stage.kept_runs && !(result.first_violation && *result.first_violation == r)) {
      one.steps.clear();
      one.steps.shrink_to_fit();
    }
    result.runs.push_back(std::move(one));
    progress.update(r + 1, fmt::format("run {} of {}", r + 1, stage.runs));
    if (stage.after_run) stage.after_run(r + 1);
  }
  result.sensor = report_of(result.sensor_packets, sensor_bounds);
  result.replay = replay_trace(result, sensor_bounds, actuator_bounds);
  result.actuator = report_of(result.actuator_packets, actuator_bounds);

  json& s = result.summary;
  s = runs_summary(result.runs, result.target_names, options);
  s["controller"] = stage.controller_file;
  s["policy"] = stage.policy;
  s["seed"] = stage.seed;
  s["delays"] = to_json(c.ncs.delays);
  s["rule"] = c.ncs.rule;
  s["phase"] = cosim.phase;
  s["network"] = {{"sensor", result.sensor.to_json()},
                  {"actuator", result.actuator.to_json()},
                  {"within_bounds", result.sensor.within_bounds() && result.actuator.within_bounds()},
                  {"cross_packets", cross},
                  {"per_run", per_run},
                  {"simulated_seconds", simulated}};
  s["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sense::ns3cosim
