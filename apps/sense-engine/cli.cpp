#include "cli.hpp"
#include "text.hpp"

#include <sense/artifact_files.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/progress.hpp>
#include <sense/version.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <iostream>
#include <sstream>

namespace sense::cli {
namespace {

// Options every command accepts, before or after its name.
po::options_description common_options() {
  po::options_description d("Common options");
  // clang-format off
  d.add_options()
      ("help,h", "show this help and exit")
      ("verbose,v", "report more (BDD garbage collections, statistics)")
      ("quiet,q", "report nothing but errors")
      ("json", "print a machine-readable JSON summary on stdout")
      ("plugin-path", po::value<std::vector<std::string>>()->composing()->value_name("DIR"),
       "search plugins in DIR first (repeatable, or colon-separated)")
      ("plugins", po::value<std::string>()->value_name("NAME,..."), "load only these plugins")
      ("bdd-nodes", po::value<std::size_t>()->value_name("N"), "initial BDD node table size (default 1048576)")
      ("bdd-limit", po::value<std::size_t>()->value_name("N"), "stop with an error beyond N BDD nodes (default: no limit)")
      ("bdd-gc-stress", "testing: keep the BDD node table nearly full, so that garbage is collected very often "
                        "(slower; every output stays the same)");
  // clang-format on
  return d;
}

// Common options that take a value: when looking for the command name, their
// value is skipped too.
bool takes_value(const std::string& arg) {
  return arg == "--bdd-nodes" || arg == "--bdd-limit" || arg == "--plugin-path" || arg == "--plugins";
}

std::string global_help(const std::vector<std::unique_ptr<Command>>& commands) {
  std::ostringstream out;
  out << fmt::format("Usage: {} [options] <command> [command options]\n\n", program)
      << "Correct-by-construction controller synthesis for networked control systems.\n\n"
      << "Commands:\n";
  std::size_t width = 4;
  for (const auto& c : commands) width = std::max(width, c->name().size());
  for (const auto& c : commands) out << fmt::format("  {:<{}}  {}\n", c->name(), width, c->summary());
  out << fmt::format("  {:<{}}  {}\n", "help", width, "show the help of a command");
  po::options_description shown = common_options();
  shown.add_options()("version", "show the version and exit");
  out << "\n"
      << shown << "\n"
      << fmt::format("Run '{} <command> --help' for the options of a command.\n", program)
      << "Exit codes: 0 success, 1 bad input, 2 usage error, 3 internal error.\n";
  return out.str();
}

std::string command_help(Command& command) {
  po::options_description visible(fmt::format("Options of '{}'", command.name()));
  po::options_description hidden;
  po::positional_options_description positional;
  command.add_options(visible, hidden, positional);
  std::ostringstream out;
  out << fmt::format("Usage: {} {} {}\n\n{}\n\n", program, command.name(), command.usage(), command.description())
      << visible << "\n"
      << common_options() << command.extra_help();
  return out.str();
}

struct Parsed {
  bool help = false;
  bool verbose = false;
  bool quiet = false;
  bool json = false;
  bool gc_stress = false;
  std::optional<std::size_t> bdd_nodes;
  std::optional<std::size_t> bdd_limit;
  std::vector<std::string> plugin_paths;
  std::optional<std::string> plugins;

  void merge(const Parsed& o) {
    plugin_paths.insert(plugin_paths.end(), o.plugin_paths.begin(), o.plugin_paths.end());
    if (o.plugins) plugins = o.plugins;
    help |= o.help;
    verbose |= o.verbose;
    quiet |= o.quiet;
    json |= o.json;
    gc_stress |= o.gc_stress;
    if (o.bdd_nodes) bdd_nodes = o.bdd_nodes;
    if (o.bdd_limit) bdd_limit = o.bdd_limit;
  }
};

Parsed read_common(const po::variables_map& vm) {
  Parsed p;
  p.help = vm.count("help") > 0;
  p.verbose = vm.count("verbose") > 0;
  p.quiet = vm.count("quiet") > 0;
  p.json = vm.count("json") > 0;
  p.gc_stress = vm.count("bdd-gc-stress") > 0;
  if (vm.count("bdd-nodes")) p.bdd_nodes = vm["bdd-nodes"].as<std::size_t>();
  if (vm.count("bdd-limit")) p.bdd_limit = vm["bdd-limit"].as<std::size_t>();
  if (vm.count("plugin-path")) p.plugin_paths = vm["plugin-path"].as<std::vector<std::string>>();
  if (vm.count("plugins")) p.plugins = vm["plugins"].as<std::string>();
  return p;
}

int usage_error(std::string_view command, const std::string& message) {
  const std::string where = command.empty() ? std::string(program) : fmt::format("{} {}", program, command);
  std::cerr << fmt::format("{}: {}\nTry '{} --help'.\n", where, message, where);
  return exit_usage;
}

// program_options reads "-3" into an unsigned option as 2^64 - 3 (`simulate --runs -3` ran
// forever): a count option takes no sign. Throws po::error for the usage message.
void refuse_negative_counts(const po::parsed_options& parsed, const po::options_description& all) {
  for (const po::option& o : parsed.options) {
    const po::option_description* d = all.find_nothrow(o.string_key, false);
    if (!d) continue;
    const po::value_semantic* v = d->semantic().get();
    const bool unsigned_count = dynamic_cast<const po::typed_value<unsigned long>*>(v) != nullptr ||
        dynamic_cast<const po::typed_value<unsigned long long>*>(v) != nullptr ||
        dynamic_cast<const po::typed_value<unsigned>*>(v) != nullptr;
    if (!unsigned_count) continue;
    for (const std::string& value : o.value) {
      const auto first = value.find_first_not_of(" \t");
      if (first != std::string::npos && (value[first] == '-' || value[first] == '+')) {
        throw po::error(fmt::format("--{}: expected a whole number >= 0, not '{}'", o.string_key, value));
      }
    }
  }
}

int run(int argc, char** argv) {
  auto commands = make_commands();
  std::vector<std::string> args(argv + 1, argv + argc);

  // Split at the first word that is not an option (program_options would
  // otherwise let global --help and -v swallow the command's own).
  std::size_t command_at = 0;
  while (command_at < args.size() && !args[command_at].empty() && args[command_at][0] == '-')
    command_at += takes_value(args[command_at]) ? 2 : 1;
  command_at = std::min(command_at, args.size());
  const std::vector<std::string> before(args.begin(), args.begin() + static_cast<long>(command_at));
  Parsed global;
  bool show_version = false;
  {
    po::options_description g = common_options();
    g.add_options()("version", "show the version");
    po::variables_map vm;
    try {
      const po::parsed_options parsed = po::command_line_parser(before).options(g).run();
      refuse_negative_counts(parsed, g);
      po::store(parsed, vm);
    } catch (const po::error& e) {
      return usage_error("", e.what());
    }
    global = read_common(vm);
    show_version = vm.count("version") > 0;
  }
  if (show_version) {
    std::cout << fmt::format("{} {}\n", program, version_string);
    return exit_ok;
  }
  if (command_at == args.size()) {
    if (global.help) {
      std::cout << global_help(commands);
      return exit_ok;
    }
    std::cerr << global_help(commands);
    return exit_usage;
  }

  std::string name = args[command_at];
  std::vector<std::string> rest(args.begin() + static_cast<long>(command_at) + 1, args.end());
  if (name == "help") {
    // `help`, `help --help` and `help -h`: the list of commands (issue 19, finding 13).
    if (rest.empty() || rest.front() == "--help" || rest.front() == "-h") {
      std::cout << global_help(commands);
      return exit_ok;
    }
    name = rest.front();
    rest = {"--help"};
  }
  Command* command = nullptr;
  for (auto& c : commands) {
    if (c->name() == name) command = c.get();
  }
  if (!command) return usage_error("", fmt::format("unknown command '{}'", name));

  po::options_description visible, hidden;
  po::positional_options_description positional;
  command->add_options(visible, hidden, positional);
  po::options_description all;
  all.add(visible).add(hidden).add(common_options());
  po::variables_map vm;
  try {
    const po::parsed_options parsed = po::command_line_parser(rest).options(all).positional(positional).run();
    refuse_negative_counts(parsed, all);
    po::store(parsed, vm);
    global.merge(read_common(vm));
    if (global.help) {
      std::cout << command_help(*command);
      return exit_ok;
    }
    po::notify(vm);
  } catch (const po::error& e) {
    return usage_error(command->name(), e.what());
  }

  log::set_level(global.quiet ? log::Level::quiet : global.verbose ? log::Level::verbose : log::Level::normal);
  try {
    ContextOptions options;
    options.verbose = global.verbose;
    options.gc_stress = global.gc_stress;
    if (global.bdd_nodes) options.initial_nodes = *global.bdd_nodes;
    if (global.bdd_limit) options.node_limit = *global.bdd_limit;
    Context::init(options);
    Globals globals;
    globals.json = global.json;
    globals.quiet = global.quiet;
    globals.progress = !global.quiet && !global.json;
    // Progress lines for long stages, on a terminal only (sense/progress.hpp).
    set_terminal_progress(globals.progress);
    for (const std::string& entry : global.plugin_paths) {
      for (const std::string& dir : split(entry, ':')) globals.plugin_search.paths.emplace_back(dir);
    }
    if (global.plugins) globals.plugin_search.selected = split(*global.plugins, ',');
    return command->run(vm, globals);
  } catch (const Error& e) {
    if (e.category() == ErrorCategory::usage) return usage_error(command->name(), e.what());
    std::cerr << fmt::format("{} {}: {}{}\n", program, command->name(),
                             e.category() == ErrorCategory::internal ? "internal error: " : "", e.what());
    return exit_code_for(e.category());
  }
}

}  // namespace

std::optional<std::string> ncs_file_for(const po::variables_map& vm, const char* option,
                                        const nlohmann::json& provenance, const std::string& controller_file) {
  if (vm.count(option)) return vm[option].as<std::string>();
  return recorded_file(provenance, "ncs_file", controller_file);
}

void print_summary(const Globals& globals, const nlohmann::json& summary, const std::function<std::string()>& text) {
  if (globals.json) {
    std::cout << summary.dump(2) << '\n';
  } else if (!globals.quiet) {
    std::cout << text();
  }
}

std::string plugin_options_help(PluginKind kind, const char* heading) {
  try {
    const PluginRegistry registry;
    std::string out = fmt::format("\n{}:\n", heading);
    for (const PluginRecord* r : registry.loaded(kind)) {
      out += fmt::format("  {}  {}\n", r->name, r->summary);
      for (const OptionSpec& o : registry.create(kind, r->name)->options()) {
        std::string type(to_string(o.type));
        if (!o.choices.empty()) {
          type.clear();
          for (const std::string& c : o.choices) type += (type.empty() ? "" : "|") + c;
        }
        out += fmt::format("      {} ({}, default {})  {}\n", o.name, type, to_string(o.default_value), o.help);
      }
    }
    return out;
  } catch (const std::exception&) {
    return {};  // help never fails because of a plugin
  }
}

std::vector<std::unique_ptr<Command>> make_commands() {
  std::vector<std::unique_ptr<Command>> out;
  out.push_back(make_run_command());
  out.push_back(make_abstract_command());
  out.push_back(make_merge_command());
  out.push_back(make_expand_command());
  out.push_back(make_synthesize_command());
  out.push_back(make_determinize_command());
  out.push_back(make_verify_command());
  out.push_back(make_explore_command());
  out.push_back(make_coverage_command());
  out.push_back(make_simulate_command());
  out.push_back(make_export_command());
  out.push_back(make_codegen_command());
  out.push_back(make_dump_command());
  out.push_back(make_set_command());
  out.push_back(make_plugins_command());
  return out;
}

namespace {

// Everything a command printed must have reached standard output: a full disk or a closed
// pipe (`dump ... > /dev/full`) is an error, not a truncated output and exit 0.
int with_stdout_checked(int code) {
  std::cout.flush();
  const bool failed = std::cout.fail() || std::fflush(stdout) != 0 || std::ferror(stdout);
  if (!failed) return code;
  std::cerr << fmt::format("{}: cannot write to standard output ({})\n", program,
                           errno ? std::strerror(errno) : "write error");
  return code == 0 ? exit_bad_input : code;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return with_stdout_checked(run(argc, argv));
  } catch (const po::error& e) {
    return usage_error("", e.what());
  } catch (const Error& e) {
    std::cerr << fmt::format("{}: {}\n", program, e.what());
    return exit_code_for(e.category());
  } catch (const std::bad_alloc&) {
    std::cerr << fmt::format("{}: out of memory\n", program);
    return exit_bad_input;
  } catch (const std::exception& e) {
    std::cerr << fmt::format("{}: internal error: {}\n", program, e.what());
    return exit_internal;
  }
}

}  // namespace sense::cli
