// sense-engine plugins: what was found, loaded and refused, and why.
#include "cli.hpp"
#include "text.hpp"

#include <sense/plugin_registry.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <iostream>

namespace sense::cli {
namespace {

class PluginsCommand final : public Command {
 public:
  std::string_view name() const override { return "plugins"; }
  std::string_view summary() const override { return "list the plugins found, loaded and refused"; }
  std::string_view usage() const override { return "[options]"; }
  std::string_view description() const override {
    return "Searches --plugin-path, SENSE_PLUGIN_PATH and the directory of the installation (in this\n"
           "order; the first plugin of a kind and name wins) and lists every libsense-<kind>-<name>.so\n"
           "with its status: loaded, refused (with the reason), shadowed or not selected.";
  }
  void add_options(po::options_description& visible, po::options_description&,
                   po::positional_options_description&) override {
    visible.add_options()("options", "also list each loaded plugin's options");
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const PluginRegistry registry(globals.plugin_search);
    const bool with_options = vm.count("options") > 0;
    auto options_of = [&](const PluginRecord& r) {
      std::vector<OptionSpec> specs;
      if (r.status != PluginRecord::Status::loaded) return specs;
      for (PluginKind k : {PluginKind::rule, PluginKind::spec, PluginKind::backend, PluginKind::plant}) {
        if (r.kind == plugin_kind_name(k)) specs = registry.create(k, r.name)->options();
      }
      return specs;
    };
    if (globals.json) {
      nlohmann::json dirs = nlohmann::json::array();
      for (const auto& d : registry.directories()) dirs.push_back(d.string());
      nlohmann::json list = nlohmann::json::array();
      for (const PluginRecord& r : registry.records()) {
        nlohmann::json j = {{"kind", r.kind},          {"name", r.name},
                            {"path", r.path.string()}, {"status", std::string(to_string(r.status))},
                            {"version", r.version},    {"summary", r.summary},
                            {"reason", r.reason}};
        if (with_options) {
          nlohmann::json opts = nlohmann::json::array();
          for (const OptionSpec& o : options_of(r)) {
            opts.push_back({{"name", o.name},
                            {"type", std::string(to_string(o.type))},
                            {"default", to_string(o.default_value)},
                            {"help", o.help},
                            {"choices", o.choices}});
          }
          j["options"] = opts;
        }
        list.push_back(j);
      }
      std::cout << nlohmann::json{{"directories", dirs}, {"plugins", list}}.dump(2) << '\n';
      return exit_ok;
    }
    std::string out = "search path:\n";
    for (const auto& d : registry.directories()) out += "  " + d.string() + "\n";
    std::vector<std::vector<std::string>> rows = {{"kind", "name", "status", "version", "summary / reason"}};
    for (const PluginRecord& r : registry.records()) {
      rows.push_back({r.kind, r.name, std::string(to_string(r.status)), r.version,
                      r.status == PluginRecord::Status::loaded ? r.summary : r.reason + " (" + r.path.string() + ")"});
      if (with_options) {
        for (const OptionSpec& o : options_of(r)) {
          rows.push_back({"", "", "", "",
                          fmt::format("  {} ({}, default {}): {}", o.name, to_string(o.type),
                                      to_string(o.default_value), o.help)});
        }
      }
    }
    out += "\n" + table(rows, "");
    std::cout << out;
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_plugins_command() { return std::make_unique<PluginsCommand>(); }

}  // namespace sense::cli
