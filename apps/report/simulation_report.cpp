#include "simulation_report.hpp"

#include "projection.hpp"

#include <sense/atomic_file.hpp>
#include <sense/error.hpp>
#include <sense/text_values.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <ostream>

namespace sense::cli {

namespace fs = std::filesystem;

void write_trace(const fs::path& file, const SimulationRun& run, const NcsStateCodec& codec, const Grid& ugrid,
                 std::size_t dims) {
  write_file_atomically(file, [&](std::ostream& o) {
    o << "step,time";
    for (std::size_t i = 0; i < dims; ++i) o << ",x" << i;
    o << ",measured_at";
    for (std::size_t i = 0; i < dims; ++i) o << ",y" << i;
    o << ",ncs_state,mode";
    for (std::size_t i = 0; i < ugrid.dimension(); ++i) o << ",action" << i;
    for (std::size_t i = 0; i < ugrid.dimension(); ++i) o << ",applied" << i;
    o << ",sensor_delay,actuator_delay,consistent_states\n";
    for (const SimulationStep& s : run.steps) {
      o << s.step << ',' << format_value(s.time);
      for (double v : s.state) o << ',' << format_value(v);
      o << ',' << (s.measurement_step ? std::to_string(*s.measurement_step) : "");
      for (std::size_t i = 0; i < dims; ++i) o << ',' << (s.measurement.empty() ? "" : format_value(s.measurement[i]));
      o << ",\"" << (s.ncs_state.empty() ? "" : codec.text(s.ncs_state)) << "\"," << s.mode;
      const std::vector<double> a = s.action ? ugrid.values_of(*s.action) : std::vector<double>{};
      for (std::size_t i = 0; i < ugrid.dimension(); ++i) o << ',' << (a.empty() ? "" : format_value(a[i]));
      for (std::size_t i = 0; i < ugrid.dimension(); ++i)
        o << ',' << (s.applied.empty() ? "" : format_value(s.applied[i]));
      auto delay = [](const std::optional<double>& d) { return d ? fmt::format("{:.4f}", *d) : std::string("lost"); };
      const bool last = !s.action;
      o << ',' << (last && !s.sensor_delay ? "" : delay(s.sensor_delay)) << ','
        << (last && !s.actuator_delay ? "" : delay(s.actuator_delay)) << ',' << s.consistent_states << '\n';
    }
  });
}

std::string run_svg(const Controller& c, std::size_t ax, std::size_t ay, const std::vector<SimulationRun>& runs,
                    const std::string& title) {
  const std::size_t x1 = c.ncs.plant_state;
  const Grid& g = c.layout->slot(x1).grid;
  const Projector proj(c, x1, ax, ay);
  const bool planar = g.dimension() == 2;
  Raster obstacles{g.axis(ax).points, g.axis(ay).points,
                   std::vector<std::uint8_t>(g.axis(ax).points * g.axis(ay).points, 0)};
  for (const auto& [name, set] : c.sets) {
    if (name == "obstacles" && planar) obstacles = proj.raster(set.function());
  }
  std::vector<std::pair<std::string, Raster>> targets;
  for (const auto& [name, set] : c.acceptance.pictured_targets())
    targets.emplace_back(name, proj.raster(set.function()));
  std::vector<std::pair<std::string, Raster>> avoid;
  for (const auto& [name, set] : c.acceptance.avoid) {
    // An automaton's rejecting sink ranges over its state: not a set of the picture.
    if (set.space().size() == 1) avoid.emplace_back(name, proj.raster(set.function()));
  }

  const double cell = std::max(2.0, std::min(12.0, 720.0 / static_cast<double>(std::max(obstacles.w, obstacles.h))));
  const double margin = 40, width = cell * static_cast<double>(obstacles.w),
               height = cell * static_cast<double>(obstacles.h);
  const Axis& X = g.axis(ax);
  const Axis& Y = g.axis(ay);
  auto px = [&](double v) { return margin + cell * ((v - X.first) / X.eta + 0.5); };
  auto py = [&](double v) { return margin + cell * (static_cast<double>(obstacles.h) - 0.5 - (v - Y.first) / Y.eta); };
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<title>{}</title>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      width + 2 * margin, height + 2 * margin + 40, title);
  auto rect = [&](std::uint64_t x, std::uint64_t y, const char* fill, const char* extra) {
    out += fmt::format("<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"{}\"{}/>\n",
                       margin + cell * static_cast<double>(x), margin + cell * static_cast<double>(obstacles.h - 1 - y),
                       cell, cell, fill, extra);
  };
  for (std::uint64_t y = 0; y < obstacles.h; ++y) {
    for (std::uint64_t x = 0; x < obstacles.w; ++x) {
      if (obstacles.at(x, y)) rect(x, y, "#444444", "");
      for (const auto& [name, r] : avoid) {
        if (r.at(x, y)) rect(x, y, "#d62728", " fill-opacity=\"0.4\"");
      }
      for (std::size_t t = 0; t < targets.size(); ++t) {
        if (targets[t].second.at(x, y)) rect(x, y, target_colour(t).hex, " fill-opacity=\"0.45\"");
      }
    }
  }
  // Up to 20 runs: the first in black, the others light.
  for (std::size_t r = std::min<std::size_t>(runs.size(), 20); r-- > 0;) {
    std::string points;
    for (const SimulationStep& s : runs[r].steps)
      points += fmt::format("{:.2f},{:.2f} ", px(s.state[ax]), py(s.state[ay]));
    out +=
        fmt::format("<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-opacity=\"{}\"/>\n",
                    points, r == 0 ? "black" : "#555555", r == 0 ? 1.5 : 0.8, r == 0 ? 1.0 : 0.35);
  }
  if (!runs.empty() && !runs[0].steps.empty()) {
    const auto& s0 = runs[0].steps.front().state;
    out += fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"red\" stroke=\"black\"/>\n", px(s0[ax]),
                       py(s0[ay]), std::max(3.0, cell * 0.6));
    if (runs[0].violation) {
      const auto& v = runs[0].steps.back().state;
      out +=
          fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" fill=\"red\" font-size=\"16\">✗</text>\n", px(v[ax]), py(v[ay]));
    }
  }
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"none\" stroke=\"black\"/>\n",
                     margin, margin, width, height);
  out += fmt::format("<text x=\"{}\" y=\"{:.2f}\">{}</text>\n", margin, margin + height + 16, format_value(X.first));
  out += fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" text-anchor=\"end\">{} (axis {})</text>\n", margin + width,
                     margin + height + 16, format_value(X.last()), ax);
  out += fmt::format("<text x=\"{}\" y=\"{:.2f}\" text-anchor=\"end\">{}</text>\n", margin - 4, margin + height,
                     format_value(Y.first));
  out += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>\n", margin - 4, margin + 10,
                     format_value(Y.last()));
  out += vertical_axis_title(margin, height, ay);
  out += fmt::format("<text x=\"{}\" y=\"24\" font-size=\"14\">{}</text>\n", margin, title);
  std::string legend = planar ? "dark: obstacle" : "obstacles not drawn (projection)";
  for (std::size_t t = 0; t < targets.size(); ++t)
    legend += fmt::format("  {}: {}", target_colour(t).name, targets[t].first);
  legend += "  line: trajectory  dot: start";
  out += fmt::format("<text x=\"{}\" y=\"{:.2f}\">{}</text>\n</svg>\n", margin, margin + height + 34, legend);
  return out;
}

// The state axes the picture shows.
std::pair<std::size_t, std::size_t> picture_axes(const std::optional<std::string>& project, const Grid& xgrid) {
  std::size_t ax = 0, ay = 1;
  if (project) {
    const std::vector<double> p = parse_numbers(*project, "--project");
    if (p.size() != 2 || p[0] < 0 || p[1] < 0 || p[0] != std::floor(p[0]) || p[1] != std::floor(p[1]) || p[0] == p[1]) {
      throw Error("--project: expected two different axis indices I,J", ErrorCategory::usage);
    }
    ax = static_cast<std::size_t>(p[0]);
    ay = static_cast<std::size_t>(p[1]);
  }
  if (ax >= xgrid.dimension() || ay >= xgrid.dimension()) {
    if (project || xgrid.dimension() >= 2) {
      throw Error(fmt::format("--project {},{}: the plant has {} state axes (0..{})", ax, ay, xgrid.dimension(),
                              xgrid.dimension() - 1),
                  ErrorCategory::usage);
    }
    ay = ax;  // 1-D plants: a degenerate picture
  }
  return {ax, ay};
}
}  // namespace sense::cli
