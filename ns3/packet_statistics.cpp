#include "packet_statistics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace sense::ns3cosim {

namespace {
// The first integer not below x (times are whole nanoseconds in ns-3: a tolerance absorbs the
// rounding of k·tau).
int ceil_periods(double x) { return static_cast<int>(std::ceil(x - 1e-9)); }
}  // namespace

int measurement_periods(double time, double tau, double phase, std::size_t step) {
  return std::max(0, ceil_periods(time / tau - phase)) - static_cast<int>(step);
}

int action_periods(double time, double tau, std::size_t step) {
  return ceil_periods(time / tau) - static_cast<int>(step);
}

double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

ChannelReport report_of(const std::vector<PacketRecord>& packets, const std::optional<ChannelBounds>& bounds) {
  ChannelReport r;
  r.bounds = bounds;
  std::size_t run = 0, in_a_row = 0;
  auto end_loss_run = [&] {
    if (bounds && bounds->losses >= 0 && in_a_row > static_cast<std::size_t>(bounds->losses)) ++r.loss_runs_beyond;
    in_a_row = 0;
  };
  for (const PacketRecord& p : packets) {
    if (p.run != run) {
      end_loss_run();
      run = p.run;
    }
    ++r.sent;
    bool missing = !p.arrived;
    if (p.arrived) {
      ++r.delivered;
      r.delays.push_back(*p.arrived - p.sent);
      ++r.periods[*p.periods];
      if (bounds && *p.periods > bounds->max) {
        ++r.late;
        missing = true;
      }
    } else {
      ++r.lost;
    }
    if (missing) {
      ++in_a_row;
      r.longest_loss_run = std::max(r.longest_loss_run, in_a_row);
    } else {
      end_loss_run();
    }
  }
  end_loss_run();
  std::sort(r.delays.begin(), r.delays.end());
  return r;
}

nlohmann::json ChannelReport::to_json() const {
  using nlohmann::json;
  json histogram = json::object();
  for (const auto& [p, n] : periods) histogram[std::to_string(p)] = n;
  json j = {{"sent", sent},
            {"delivered", delivered},
            {"lost", lost},
            {"late", late},
            {"longest_loss_run", longest_loss_run},
            {"periods", histogram}};
  if (delays.empty()) {
    j["delay_seconds"] = nullptr;
  } else {
    const double mean = std::accumulate(delays.begin(), delays.end(), 0.0) / static_cast<double>(delays.size());
    j["delay_seconds"] = {{"min", delays.front()},         {"mean", mean},
                          {"p50", quantile(delays, 0.5)},  {"p90", quantile(delays, 0.9)},
                          {"p99", quantile(delays, 0.99)}, {"p999", quantile(delays, 0.999)},
                          {"max", delays.back()}};
  }
  if (bounds) {
    j["bound"] = {{"periods", {{"min", bounds->min}, {"max", bounds->max}}},
                  {"losses", bounds->losses < 0 ? json() : json(bounds->losses)}};
    j["loss_runs_beyond_bound"] = loss_runs_beyond;
    j["within_bounds"] = within_bounds();
  }
  return j;
}

}  // namespace sense::ns3cosim
