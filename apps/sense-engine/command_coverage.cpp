// sense-engine coverage controller.sense [--svg FILE]: where the controller wins,
// drawn over two axes of the current plant state x1.
#include "cli.hpp"
#include "projection.hpp"
#include "stages.hpp"
#include "text.hpp"

#include <sense/archive.hpp>
#include <sense/atomic_file.hpp>
#include <sense/context.hpp>
#include <sense/controller.hpp>
#include <sense/error.hpp>

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <ostream>

namespace sense::cli {
namespace {

using nlohmann::json;

std::size_t plant_slot(const Controller& c) { return c.ncs.plant_state; }

// x1 values of the states in f (∃ of every other state slot).
bdd on_x1(const Controller& c, const bdd& f) {
  const std::size_t x1 = plant_slot(c);
  Space others;
  for (const SlotRef& r : c.state) {
    if (r.slot != x1) others.push_back(r);
  }
  return bdd_exist(f, c.layout->cube(others));
}

// The model's initial NCS states for every x0 (for the prolonged family (x0, q, ..., q, u0, ...,
// u0)), when u0 is known.
std::optional<bdd> initial_states(const Controller& c) {
  if (!c.provenance.contains("initial_input")) return std::nullopt;
  const Grid& ug = c.layout->slot(c.input).grid;
  const auto u0 = ug.indices_of(c.provenance["initial_input"].get<std::vector<double>>());
  if (!u0) return std::nullopt;
  return initial_values(c.ncs, *c.layout, bddtrue, *u0);
}

std::string svg_picture(const Raster& obstacles, const Raster& win,
                        const std::vector<std::pair<std::string, Raster>>& targets, const Grid& g, std::size_t ax,
                        std::size_t ay, const std::optional<std::pair<double, double>>& start,
                        const std::string& title) {
  const double cell = std::max(2.0, std::min(12.0, 720.0 / static_cast<double>(std::max(win.w, win.h))));
  const double margin = 40, width = cell * static_cast<double>(win.w), height = cell * static_cast<double>(win.h);
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<title>{}</title>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      width + 2 * margin, height + 2 * margin + 40, title);
  auto rect = [&](std::uint64_t x, std::uint64_t y, const char* fill, const char* extra = "") {
    out += fmt::format("<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"{}\"{}/>\n",
                       margin + cell * static_cast<double>(x), margin + cell * static_cast<double>(win.h - 1 - y), cell,
                       cell, fill, extra);
  };
  for (std::uint64_t y = 0; y < win.h; ++y) {
    for (std::uint64_t x = 0; x < win.w; ++x) {
      if (obstacles.at(x, y))
        rect(x, y, "#444444");
      else if (win.at(x, y))
        rect(x, y, "#b7e4c7");
      else
        rect(x, y, "#f4c7c3");
    }
  }
  for (std::size_t t = 0; t < targets.size(); ++t) {
    for (std::uint64_t y = 0; y < win.h; ++y) {
      for (std::uint64_t x = 0; x < win.w; ++x) {
        if (targets[t].second.at(x, y)) rect(x, y, target_colour(t).hex, " fill-opacity=\"0.55\"");
      }
    }
  }
  const Axis& X = g.axis(ax);
  const Axis& Y = g.axis(ay);
  if (start) {
    const double px = margin + cell * ((start->first - X.first) / X.eta + 0.5);
    const double row = ax == ay ? 0 : (start->second - Y.first) / Y.eta;  // 1-D: the one row
    const double py = margin + cell * (static_cast<double>(win.h) - 0.5 - row);
    out += fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"red\" stroke=\"black\"/>\n", px, py,
                       std::max(3.0, cell * 0.6));
  }
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"none\" stroke=\"black\"/>\n",
                     margin, margin, width, height);
  out += fmt::format("<text x=\"{}\" y=\"{:.2f}\">{}</text>\n", margin, margin + height + 16, format_value(X.first));
  out += fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" text-anchor=\"end\">{} (axis {})</text>\n", margin + width,
                     margin + height + 16, format_value(X.last()), ax);
  if (ax != ay) {
    out += fmt::format("<text x=\"{}\" y=\"{:.2f}\" text-anchor=\"end\">{}</text>\n", margin - 4, margin + height,
                       format_value(Y.first));
    out += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>\n", margin - 4, margin + 10,
                       format_value(Y.last()));
    out += vertical_axis_title(margin, height, ay);
  }
  out += fmt::format("<text x=\"{}\" y=\"24\" font-size=\"14\">{}</text>\n", margin, title);
  std::string legend = "green: winning  red: not winning  dark: obstacle";
  for (std::size_t t = 0; t < targets.size(); ++t)
    legend += fmt::format("  {}: {}", target_colour(t).name, targets[t].first);
  if (start) legend += "  dot: initial state";
  out += fmt::format("<text x=\"{}\" y=\"{:.2f}\">{}</text>\n</svg>\n", margin, margin + height + 34, legend);
  return out;
}

}  // namespace

CoveragePicture coverage_picture(const Controller& c, std::size_t ax, std::size_t ay, std::optional<std::size_t> mode) {
  const std::size_t x1 = plant_slot(c);
  const Grid& g = c.layout->slot(x1).grid;
  // A 1-D plant state is drawn as one row (both axes 0).
  if (g.dimension() == 1 && ax == 0 && ay == 1) ay = 0;
  if ((ax == ay && g.dimension() > 1) || ax >= g.dimension() || ay >= g.dimension()) {
    throw Error(fmt::format("--project: two different axes of the plant state, each below {}", g.dimension()),
                ErrorCategory::usage);
  }
  bdd domain = c.domain;
  if (mode) {
    if (*mode >= c.modes.size())
      throw Error(fmt::format("--mode {}: the controller has {} modes", *mode, c.modes.size()), ErrorCategory::usage);
    domain = bdd_exist(c.pairs_on_domain(*mode), c.layout->cube({{c.input, Copy::current}}));
  }
  const std::optional<bdd> init = initial_states(c);
  const bdd win_x1 = on_x1(c, init ? domain & *init : domain);
  const Projector proj(c, x1, ax, ay);
  bdd obstacles = bddfalse;
  for (const auto& [name, set] : c.sets) {
    if (name == "obstacles") obstacles = set.function();
  }
  // A projected cell is an obstacle only if every x1 over it is one.
  Raster obstacle_raster = proj.raster(Set(c.layout, {{x1, Copy::current}}, !obstacles).function());
  for (auto& v : obstacle_raster.cells) v = !v;
  const Raster win = proj.raster(win_x1);
  std::vector<std::pair<std::string, Raster>> targets;
  for (const auto& [name, set] : c.acceptance.pictured_targets())
    targets.emplace_back(name, proj.raster(set.function()));
  std::optional<std::pair<double, double>> start;
  if (c.provenance.contains("initial_state")) {
    const auto x0 = c.provenance["initial_state"].get<std::vector<double>>();
    if (x0.size() == g.dimension()) start = std::make_pair(x0[ax], x0[ay]);
  }
  CoveragePicture out;
  for (std::uint64_t i = 0; i < win.cells.size(); ++i) {
    ++out.cells;
    if (!obstacle_raster.cells[i]) ++out.free_cells;
    if (win.cells[i]) ++out.winning_cells;
  }
  out.from_initial = init.has_value();
  const std::string basis = init ? "from the model's initial state for each x0" : "some winning state with this x1";
  out.svg = svg_picture(
      obstacle_raster, win, targets, g, ax, ay, start,
      fmt::format("{}: {} of {} free cells winning ({})", c.spec, out.winning_cells, out.free_cells, basis));
  // Row y = last on top.
  for (std::uint64_t row = win.h; row-- > 0;) {
    for (std::uint64_t x = 0; x < win.w; ++x) {
      char ch = obstacle_raster.at(x, row) ? '#' : (win.at(x, row) ? '+' : '.');
      for (std::size_t t = 0; t < targets.size() && ch != '#'; ++t) {
        if (targets[t].second.at(x, row)) ch = static_cast<char>(t < 9 ? '1' + t : 'T');
      }
      if (start) {
        const auto sx = g.axis(ax).index_of(start->first), sy = g.axis(ay).index_of(start->second);
        if (sx && sy && *sx == x && (ax == ay ? 0 : *sy) == row) ch = 'S';
      }
      out.terminal += ch;
    }
    out.terminal += '\n';
  }
  out.legend = fmt::format(
      "{} of {} free cells winning ({}); '+' winning, '.' not, '#' obstacle, digits: targets, S: initial state",
      out.winning_cells, out.free_cells, basis);
  return out;
}

namespace {

class CoverageCommand final : public Command {
 public:
  std::string_view name() const override { return "coverage"; }
  std::string_view summary() const override { return "picture of where a controller wins, over two plant-state axes"; }
  std::string_view usage() const override { return "controller.sense [--svg FILE] [--project I,J] [--mode K]"; }
  std::string_view description() const override {
    return "Draws the controller's domain over axes I and J of the current plant state x1. When the model\n"
           "has an initial input u0, a cell is winning if the controller wins from the initial NCS state\n"
           "(x0, q, ..., q, u0, ..., u0) with x0 in that cell; otherwise if some winning state has x1 there.\n"
           "Terminal: '+' winning, '.' not winning, '#' obstacle, digits the targets (mode k+1), 'S' the\n"
           "initial state. --svg writes the same picture with colours.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("svg", po::value<std::string>()->value_name("FILE"), "also write an SVG picture")
        ("project", po::value<std::string>()->default_value("0,1")->value_name("I,J"), "the two axes of x1 to draw")
        ("mode", po::value<std::size_t>()->value_name("K"), "draw the domain of mode K only")
        ("no-terminal", "do not print the terminal picture");
    // clang-format on
    hidden.add_options()("controller", po::value<std::string>()->required(), "the controller");
    positional.add("controller", 1);
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const std::string file = vm["controller"].as<std::string>();
    const Archive a = read_archive(file, Context::get());
    const Controller c = controller_from(a);
    const auto axes = parse_numbers(vm["project"].as<std::string>(), "--project");
    if (axes.size() != 2 || axes[0] < 0 || axes[1] < 0 || axes[0] != std::floor(axes[0]) ||
        axes[1] != std::floor(axes[1])) {
      throw Error("--project: two axis numbers I,J", ErrorCategory::usage);
    }
    std::optional<std::size_t> mode;
    if (vm.count("mode")) mode = vm["mode"].as<std::size_t>();
    const CoveragePicture pic =
        coverage_picture(c, static_cast<std::size_t>(axes[0]), static_cast<std::size_t>(axes[1]), mode);
    if (vm.count("svg")) write_file_atomically(vm["svg"].as<std::string>(), [&](std::ostream& o) { o << pic.svg; });
    if (globals.json) {
      std::cout << json{{"cells", pic.cells},
                        {"free_cells", pic.free_cells},
                        {"winning_cells", pic.winning_cells},
                        {"basis", pic.from_initial ? "initial" : "projection"},
                        {"svg", vm.count("svg") ? json(vm["svg"].as<std::string>()) : json()}}
                       .dump(2)
                << '\n';
      return exit_ok;
    }
    if (!vm.count("no-terminal")) std::cout << pic.terminal;
    std::cout << pic.legend << '\n';
    if (vm.count("svg")) std::cout << fmt::format("picture: {}\n", vm["svg"].as<std::string>());
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_coverage_command() { return std::make_unique<CoverageCommand>(); }

}  // namespace sense::cli
