// sense-engine dump FILE: what a .sense file holds, for people and scripts.
#include "cli.hpp"
#include "text.hpp"

#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/ncs_state.hpp>

#include <fmt/format.h>

#include <iostream>
#include <limits>
#include <optional>

namespace sense::cli {
namespace {

using nlohmann::json;

// An element in user units, slot by slot: {"x": [10, 10], "u": [1, 1]}.
json element_json(const Set& set, const Element& e) {
  json out = json::object();
  std::size_t offset = 0;
  for (const SlotRef& r : set.space()) {
    const Slot& slot = set.layout()->slot(r.slot);
    json values = json::array();
    for (std::size_t a = 0; a < slot.grid.dimension(); ++a) values.push_back(slot.grid.axis(a).value(e[offset + a]));
    out[set.layout()->describe(r)] = values;
    offset += slot.grid.dimension();
  }
  return out;
}

std::string element_text(const Set& set, const Element& e, bool indices) {
  std::string out;
  std::size_t offset = 0;
  for (const SlotRef& r : set.space()) {
    const Slot& slot = set.layout()->slot(r.slot);
    std::string values;
    for (std::size_t a = 0; a < slot.grid.dimension(); ++a) {
      const std::uint64_t k = e[offset + a];
      values += (a ? ", " : "") + (indices ? std::to_string(k) : format_value(slot.grid.axis(a).value(k)));
    }
    out += (out.empty() ? "" : "  ") + (set.space().size() > 1 ? set.layout()->describe(r) + " = " : "") + "(" +
        values + ")";
    offset += slot.grid.dimension();
  }
  return out;
}

class DumpCommand final : public Command {
 public:
  std::string_view name() const override { return "dump"; }
  std::string_view summary() const override { return "show the metadata, grids, layout and payloads of a .sense file"; }
  std::string_view usage() const override { return "FILE [options]"; }
  std::string_view description() const override {
    return "Prints what a .sense file holds: its kind and provenance, the grids in user units, the\n"
           "layout (slots and BDD variable order), and for each payload its BDD size, its number of\n"
           "elements (valid grid codes only) and its first elements in lexicographic order.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("limit,k", po::value<std::size_t>()->default_value(10)->value_name("K"), "show the first K elements of each payload")
        ("payload", po::value<std::string>()->value_name("NAME"), "show only this payload")
        ("indices", "show grid indices instead of values in user units");
    // clang-format on
    hidden.add_options()("file", po::value<std::string>()->required(), "the .sense file");
    positional.add("file", 1);
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const std::string file = vm["file"].as<std::string>();
    const std::size_t limit = vm["limit"].as<std::size_t>();
    const bool indices = vm.count("indices") > 0;
    const Archive archive = read_archive(file, Context::get());
    std::vector<const Payload*> shown;
    if (vm.count("payload")) {
      shown.push_back(&archive.at(vm["payload"].as<std::string>()));
    } else {
      for (const Payload& p : archive.payloads) shown.push_back(&p);
    }
    const Metadata& m = archive.metadata;
    std::optional<NcsStateCodec> codec;
    if (m.extra.contains("ncs")) {
      try {
        codec.emplace(archive.layout, NcsStructure::from_json(m.extra["ncs"], *archive.layout, m.delays, m.rule));
      } catch (const Error& e) {
        if (e.category() != ErrorCategory::input) throw;
        throw Error(fmt::format("'{}' is corrupted: its NCS description is invalid: {}", file, e.what()));
      }
    }
    const Layout& layout = *archive.layout;

    if (globals.json) {
      json j;
      j["file"] = file;
      j["format_version"] = archive.format_version;
      j["kind"] = to_string(m.kind);
      j["tool"] = m.tool_version;
      j["created"] = m.created;
      j["tau"] = m.tau ? json(*m.tau) : json(nullptr);
      j["delays"] = m.delays ? to_json(*m.delays) : json(nullptr);
      j["rule"] = m.rule;
      j["spec"] = m.spec;
      j["extra"] = m.extra;
      const json lj = layout_to_json(layout);
      json grids = json::object();
      for (const json& g : lj["grids"]) grids[g["name"].get<std::string>()] = {{"axes", g["axes"]}};
      j["grids"] = grids;
      j["layout"] = {{"slots", lj["slots"]}, {"variables", lj["variables"]}};
      json payloads = json::array();
      for (const Payload* p : shown) {
        json first = json::array();
        for (const Element& e : p->set.elements(limit)) {
          first.push_back(codec && p->set.space() == codec->space() ? codec->to_json(e) : element_json(p->set, e));
        }
        json space = json::array();
        for (const SlotRef& r : p->set.space()) space.push_back(layout.describe(r));
        payloads.push_back({{"name", p->name},
                            {"space", space},
                            {"nodes", p->set.nodes()},
                            {"elements", count_to_json<nlohmann::json>(p->set.count())},
                            {"first", first}});
      }
      j["payloads"] = payloads;
      std::cout << j.dump(2) << '\n';
      return exit_ok;
    }

    std::string out = fmt::format("{}\n", file);
    std::vector<std::vector<std::string>> info = {{"kind", std::string(to_string(m.kind))},
                                                  {"format", std::to_string(archive.format_version)},
                                                  {"tool", m.tool_version},
                                                  {"created", m.created}};
    if (m.tau) info.push_back({"tau", format_value(*m.tau)});
    if (m.delays) info.push_back({"delays", to_string(*m.delays)});
    if (!m.rule.empty()) info.push_back({"rule", m.rule});
    if (!m.spec.empty()) info.push_back({"spec", m.spec});
    for (const auto& [key, value] : m.extra.items()) {
      if (value.is_object()) {
        std::string fields;
        for (const auto& [k, v] : value.items())
          fields += (fields.empty() ? "" : ", ") + k + " " + (v.is_string() ? v.get<std::string>() : v.dump());
        info.push_back({key, fields});
      } else {
        info.push_back({key, value.is_string() ? value.get<std::string>() : value.dump()});
      }
    }
    out += table(info);
    out += "\ngrids\n";
    for (const auto& [gname, grid] : layout.grids()) {
      out += fmt::format("  {} ({} axes, {} points)\n", gname, grid.dimension(),
                         fmt::format("{:.0f}", grid.points_approx()));
      std::vector<std::vector<std::string>> rows = {{"axis", "first", "last", "eta", "points", "bits", "z"}};
      for (std::size_t a = 0; a < grid.dimension(); ++a) {
        const Axis& ax = grid.axis(a);
        rows.push_back({std::to_string(a), format_value(ax.first), format_value(ax.last()), format_value(ax.eta),
                        std::to_string(ax.points), std::to_string(ax.bits), format_value(ax.z)});
      }
      out += table(rows, "    ");
    }
    out += fmt::format("\nlayout ({} BDD variables)\n", layout.variables().size());
    std::vector<std::vector<std::string>> slots = {{"slot", "grid", "group", "copies"}};
    for (const Slot& s : layout.slots()) {
      slots.push_back({s.name, s.grid_name, s.group, s.primed ? s.name + ", " + s.name + "'" : s.name});
    }
    out += table(slots);
    std::string order;
    const std::size_t shown_vars = std::min<std::size_t>(layout.variables().size(), 48);
    for (std::size_t i = 0; i < shown_vars; ++i) order += (i ? " " : "") + layout.variable_name(i);
    if (shown_vars < layout.variables().size())
      order += fmt::format(" ... ({} more)", layout.variables().size() - shown_vars);
    out += fmt::format("  order (top to bottom): {}\n", order);

    out += "\npayloads\n";
    for (const Payload* p : shown) {
      const Count count = p->set.count();
      out += fmt::format("  {} over ({}): {} elements, {} BDD nodes\n", p->name, layout.describe(p->set.space()),
                         count.str(), p->set.nodes());
      const auto elements = p->set.elements(limit);
      for (const Element& e : elements) {
        // NCS states read slot by slot with q for a slot without a packet (unless --indices).
        const bool as_state = codec && !indices && p->set.space() == codec->space();
        out += "    " + (as_state ? codec->format(e) : element_text(p->set, e, indices)) + "\n";
      }
      if (Count(elements.size()) < count) out += fmt::format("    ... and {} more\n", (count - elements.size()).str());
    }
    std::cout << out;
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_dump_command() { return std::make_unique<DumpCommand>(); }

}  // namespace sense::cli
