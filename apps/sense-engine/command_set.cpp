// sense-engine set: a set of grid cells (union of boxes and points, minus
// boxes) written as a .sense file of kind "set".
#include "cli.hpp"
#include "text.hpp"

#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>

#include <fmt/format.h>

#include <iostream>

namespace sense::cli {
namespace {

// "5:15,45:55" -> per-axis intervals.
std::vector<std::pair<double, double>> parse_box(const std::string& text, std::size_t dims) {
  std::vector<std::pair<double, double>> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t colon = item.find(':');
    if (colon == std::string::npos) {
      throw Error(fmt::format("--box '{}': each axis is written lo:hi, e.g. 5:15,45:55", text), ErrorCategory::usage);
    }
    const double lo = parse_numbers(item.substr(0, colon), "--box").at(0);
    const double hi = parse_numbers(item.substr(colon + 1), "--box").at(0);
    if (hi < lo) throw Error(fmt::format("--box '{}': {} is below {}", text, hi, lo), ErrorCategory::usage);
    out.emplace_back(lo, hi);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (out.size() != dims) {
    throw Error(fmt::format("--box '{}' has {} axes, the grid has {}", text, out.size(), dims), ErrorCategory::usage);
  }
  return out;
}

class SetCommand final : public Command {
 public:
  std::string_view name() const override { return "set"; }
  std::string_view summary() const override { return "write a set of grid cells (boxes, points) to a .sense file"; }
  std::string_view usage() const override { return "--lb L --ub U --eta E [--box B]... [--point P]... -o FILE"; }
  std::string_view description() const override {
    return "Builds a set on a SCOTS grid (DESIGN.md 3.1) from boxes and points in user units and writes it\n"
           "as a .sense file of kind 'set'. Boxes add the cells that touch them (SCOTS OUTER), or with\n"
           "--inner the cells inside them (INNER); --remove boxes are taken away afterwards.\n"
           "Vectors are comma-separated (--lb 0,0), boxes lo:hi per axis (--box 5:15,45:55).";
  }
  void add_options(po::options_description& visible, po::options_description&,
                   po::positional_options_description&) override {
    // clang-format off
    visible.add_options()
        ("lb", po::value<std::string>()->required()->value_name("L"), "grid lower bounds, one per axis")
        ("ub", po::value<std::string>()->required()->value_name("U"), "grid upper bounds")
        ("eta", po::value<std::string>()->required()->value_name("E"), "grid spacing per axis")
        ("z", po::value<std::string>()->value_name("Z"), "measurement-error bound per axis (default 0)")
        ("box", po::value<std::vector<std::string>>()->composing()->value_name("B"), "add the cells of a box")
        ("point", po::value<std::vector<std::string>>()->composing()->value_name("P"), "add the cell of a point")
        ("remove", po::value<std::vector<std::string>>()->composing()->value_name("B"), "remove the cells of a box")
        ("inner", "boxes take the cells inside them (SCOTS INNER) instead of those touching them")
        ("name", po::value<std::string>()->default_value("set")->value_name("NAME"), "payload name")
        ("output,o", po::value<std::string>()->required()->value_name("FILE"), "the .sense file to write");
    // clang-format on
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const auto lb = parse_numbers(vm["lb"].as<std::string>(), "--lb");
    const auto ub = parse_numbers(vm["ub"].as<std::string>(), "--ub");
    const auto eta = parse_numbers(vm["eta"].as<std::string>(), "--eta");
    const auto z = vm.count("z") ? parse_numbers(vm["z"].as<std::string>(), "--z") : std::vector<double>{};
    const Grid grid = Grid::from_bounds(lb, ub, eta, z);
    const BoxMode mode = vm.count("inner") ? BoxMode::inner : BoxMode::outer;

    LayoutBuilder builder;
    builder.grid("X", grid).slot("x", "X");
    const auto layout = builder.build(Context::get());
    const Space space{layout->ref("x")};

    auto box_set = [&](const std::string& text) {
      const auto box = parse_box(text, grid.dimension());
      std::vector<std::uint64_t> lo(grid.dimension()), hi(grid.dimension());
      for (std::size_t a = 0; a < grid.dimension(); ++a) {
        const auto range = grid.cell_range(a, box[a].first, box[a].second, mode);
        if (!range) return Set::empty(layout, space);
        lo[a] = range->first;
        hi[a] = range->second;
      }
      return Set::box(layout, space, lo, hi);
    };
    auto strings = [&](const char* key) {
      return vm.count(key) ? vm[key].as<std::vector<std::string>>() : std::vector<std::string>{};
    };

    Set set = Set::empty(layout, space);
    for (const std::string& b : strings("box")) set = set | box_set(b);
    for (const std::string& p : strings("point")) {
      const auto values = parse_numbers(p, "--point");
      if (values.size() != grid.dimension()) {
        throw Error(fmt::format("--point '{}' has {} coordinates, the grid has {}", p, values.size(), grid.dimension()),
                    ErrorCategory::usage);
      }
      const auto indices = grid.indices_of(values);
      if (!indices) throw Error(fmt::format("--point '{}' lies outside the grid", p));
      set = set | Set::point(layout, space, *indices);
    }
    for (const std::string& b : strings("remove")) set = set - box_set(b);

    Archive archive;
    archive.metadata.kind = ArtifactKind::set;
    archive.layout = layout;
    const std::string name = vm["name"].as<std::string>();
    archive.payloads.push_back({name, set});
    const std::string output = vm["output"].as<std::string>();
    write_archive(output, archive);

    const Count count = set.count();
    if (globals.json) {
      std::cout << nlohmann::json{{"file", output},
                                  {"name", name},
                                  {"elements", count.convert_to<std::uint64_t>()},
                                  {"nodes", set.nodes()},
                                  {"grid_points", grid.points_approx()}}
                       .dump(2)
                << '\n';
    } else {
      log::info(fmt::format("wrote {}: set '{}' of {} cells ({} BDD nodes) on a grid of {:.0f} points", output, name,
                            count.str(), set.nodes(), grid.points_approx()));
    }
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_set_command() { return std::make_unique<SetCommand>(); }

}  // namespace sense::cli
