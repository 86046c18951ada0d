// sense-engine codegen controller.sense --backend B -o DIR: source code of a
// determinised controller (docs/codegen.md), written by a backend plugin.
#include "cli.hpp"
#include "stages.hpp"
#include "text.hpp"

#include <sense/automaton_product.hpp>
#include <sense/context.hpp>
#include <sense/artifact_files.hpp>
#include <sense/atomic_file.hpp>
#include <sense/codegen_model.hpp>
#include <sense/codegen_vectors.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/plugin/backend.hpp>
#include <sense/remote_controller.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <array>
#include <chrono>
#include <filesystem>
#include <iostream>

namespace sense::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Words that are reserved in C, C++, VHDL or Verilog and so cannot name the
// generated entity, module, namespace or functions (the lowercase ones; VHDL
// is case-insensitive, so the check ignores case).
// clang-format off
constexpr std::array reserved = {
    "abs", "access", "after", "alias", "all", "alignas", "alignof", "always", "and", "architecture", "array", "asm",
    "assert", "assign", "attribute", "auto", "begin", "block", "body", "bool", "break", "buffer", "bus", "case",
    "catch", "char", "class", "component", "configuration", "const", "constant", "constexpr", "context", "continue",
    "default", "delete", "disconnect", "do", "double", "downto", "else", "elsif", "end", "endmodule", "entity",
    "enum", "exit", "explicit", "export", "extern", "false", "file", "float", "for", "force", "friend", "function",
    "generate", "generic", "goto", "group", "guarded", "if", "impure", "in", "inertial", "initial", "inline", "inout",
    "input", "int", "integer", "is", "label", "library", "linkage", "literal", "long", "loop", "main", "map", "mod",
    "module", "mutable", "namespace", "nand", "new", "next", "nor", "not", "null", "of", "on", "open", "operator", "or",
    "others", "out", "output", "package", "parameter", "port", "postponed", "private", "procedure", "process",
    "protected", "public", "pure", "range", "real", "record", "reg", "register", "reject", "rem", "report", "return",
    "rol", "ror", "select", "sequence", "severity", "shared", "short", "signal", "signed", "sizeof", "sla", "sll",
    "sra", "srl", "static", "std", "struct", "subtype", "switch", "template", "then", "this", "throw", "time", "to",
    "transport", "true", "try", "type", "typedef", "typename", "union", "units", "unsigned", "until", "use", "using",
    "variable", "virtual", "void", "volatile", "wait", "when", "while", "wire", "with", "work", "xnor", "xor"};
// clang-format on

// An identifier every target language accepts: a letter, then letters and
// digits, single underscores between them (VHDL's rule, the strictest).
void check_name(const std::string& name) {
  bool ok = !name.empty() && name.size() <= 64 && std::isalpha(static_cast<unsigned char>(name[0]));
  for (std::size_t i = 0; ok && i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    ok = std::isalnum(c) || (c == '_' && i + 1 < name.size() && name[i + 1] != '_');
  }
  std::string lower = name;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ok && std::find(reserved.begin(), reserved.end(), lower) != reserved.end()) {
    throw Error(fmt::format("--name '{}' is a reserved word of C, C++, VHDL or Verilog; choose another", name),
                ErrorCategory::usage);
  }
  if (!ok) {
    throw Error(fmt::format("--name '{}' is not a valid identifier: it must start with a letter and hold letters, "
                            "digits and single underscores (not at the end), at most 64 characters",
                            name),
                ErrorCategory::usage);
  }
}

void check_output(const fs::path& dir, bool force) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) throw Error(fmt::format("output {} exists and is not a folder", dir.string()));
  if (!fs::is_empty(dir, ec) && !force) {
    throw Error(
        fmt::format("output folder {} exists and is not empty; give --force to write into it anyway", dir.string()));
  }
}

std::size_t count_lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

class CodegenCommand final : public Command {
 public:
  std::string_view name() const override { return "codegen"; }
  std::string_view summary() const override {
    return "generate C, C++, VHDL, Verilog or a lookup table from a controller";
  }
  std::string_view usage() const override { return "controller.sense --backend B -o DIR [options]"; }
  std::string_view description() const override {
    return "Determinises the controller by a policy and hands it to a backend plugin, which writes source files\n"
           "and a README into DIR: boolean functions of the encoded state (c, cpp, vhdl, verilog; HDL with a\n"
           "test bench and, for dynamic controllers, a clocked wrapper with the mode register) or a lookup\n"
           "table (c-lut). --expected FILE also writes the expected-actions file that the test programs of\n"
           "docs/codegen.md read.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("backend", po::value<std::string>()->required()->value_name("B"), "c, cpp, vhdl, verilog, c-lut (sense-engine plugins)")
        ("output,o", po::value<std::string>()->required()->value_name("DIR"), "the folder to write")
        ("determinize", po::value<std::string>()->default_value("first")->value_name("P"), "first, last, min, max or random")
        ("seed", po::value<std::uint64_t>()->default_value(1)->value_name("S"), "seed of the random policy and of samples")
        ("name", po::value<std::string>()->default_value("controller")->value_name("PREFIX"), "prefix of generated identifiers and files")
        ("vectors", po::value<std::size_t>()->default_value(20000)->value_name("N"), "test-bench vectors: every domain state up to N, else a sample of N")
        ("expected", po::value<std::string>()->value_name("FILE"), "also write the expected-actions file (every domain state and mode)")
        ("backend-option", po::value<std::vector<std::string>>()->composing()->value_name("KEY=VALUE"), "an option of the backend (repeatable)")
        ("model", po::value<std::string>()->value_name("FILE"), "the NCS model, for the remote controller (default: the one the controller names)")
        ("no-remote", "write the state-to-action functions only, not the remote controller")
        ("force", "write into a non-empty folder; accept outputs beyond a backend's size limit");
    // clang-format on
    hidden.add_options()("controller", po::value<std::string>()->required(), "the controller");
    positional.add("controller", 1);
  }
  std::string extra_help() const override {
    return plugin_options_help(PluginKind::backend,
                               "Backends (--backend) and their options (--backend-option KEY=VALUE)");
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const auto start = std::chrono::steady_clock::now();
    const std::string prefix = vm["name"].as<std::string>();
    check_name(prefix);
    const DeterminizationPolicy policy = determinization_policy_from(vm["determinize"].as<std::string>());
    const bool force = vm.count("force") > 0;
    const fs::path dir = vm["output"].as<std::string>();
    const std::string backend_name = vm["backend"].as<std::string>();
    const PluginRegistry registry(globals.plugin_search);
    const auto backend = registry.create_as<Backend>(PluginKind::backend, backend_name);
    std::map<std::string, OptionValue> given;
    if (vm.count("backend-option"))
      given = key_values(vm["backend-option"].as<std::vector<std::string>>(), "--backend-option");
    const Options options = Options::validate(backend->options(), given, backend_name);
    check_output(dir, force);

    const std::string cfile = vm["controller"].as<std::string>();
    const ControllerFile cf = read_controller(cfile);
    if (cf.controller.domain == bddfalse) {
      throw Error("the controller's domain is empty: there is no state to generate code for (did synthesis fail?)");
    }
    // The remote controller needs the model (its step G and how its closed loop runs).
    std::optional<NcsFile> nf;
    std::optional<Controller> on_model;
    if (backend->emits_remote_controller() && !vm.count("no-remote")) {
      const auto named = ncs_file_for(vm, "model", cf.controller.provenance, cfile);
      if (!named) {
        throw Error(
            "the controller does not name its NCS model: give it (--model) for the remote controller, or --no-remote");
      }
      const std::string& mfile = *named;
      if (!std::filesystem::exists(mfile)) {
        throw Error(fmt::format(
            "the NCS model {} is missing: give it (--model) for the remote controller, or --no-remote", mfile));
      }
      nf = read_ncs(mfile);
      if (nf->model.execution) {
        // With an automaton specification the remote controller tracks the product's states.
        ControlledModel cm = controlled_model(cf.controller, nf->model, Context::get());
        nf->model = std::move(cm.model);
        on_model = std::move(cm.controller);
      } else {
        log::warning(
            fmt::format("rule '{}' declares no execution semantics: no remote controller, only the state-to-action "
                        "functions",
                        nf->model.rule));
      }
    }
    const Controller& controller = on_model ? *on_model : cf.controller;
    const CodegenModel model = make_codegen_model(controller, policy, vm["seed"].as<std::uint64_t>());
    std::optional<RemoteController> remote;
    if (on_model)
      remote = make_remote_controller(*on_model, nf->model, policy, vm["seed"].as<std::uint64_t>(),
                                      backend->remote_tracking());
    const double model_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    std::vector<std::string> reports;
    BackendRequest request{model,
                           prefix,
                           fs::path(cfile).filename().string(),
                           force,
                           vm["vectors"].as<std::size_t>(),
                           vm["seed"].as<std::uint64_t>(),
                           [&](const std::string& line) {
                             if (!globals.json && !globals.quiet)
                               std::cout << fmt::format("{}: {}\n", program, line) << std::flush;
                             reports.push_back(line);
                           },
                           remote ? &*remote : nullptr};
    const std::vector<GeneratedFile> files = backend->generate(request, options);
    make_output_folder(dir);
    json listed = json::array();
    std::size_t total_lines = 0, total_bytes = 0;
    for (const GeneratedFile& f : files) {
      write_file_atomically(dir / f.name, [&](std::ostream& out) { out << f.contents; });
      listed.push_back({{"name", f.name}, {"lines", count_lines(f.contents)}, {"bytes", f.contents.size()}});
      total_lines += count_lines(f.contents);
      total_bytes += f.contents.size();
    }
    std::optional<std::size_t> expected_records;
    if (vm.count("expected")) {
      write_file_atomically(vm["expected"].as<std::string>(), [&](std::ostream& out) {
        expected_records = write_expected_actions(model, out, 1000, vm["seed"].as<std::uint64_t>());
      });
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    json j = {{"backend", backend_name},
              {"name", prefix},
              {"policy", model.policy},
              {"modes", model.modes},
              {"state_bits", model.state_bits},
              {"mode_bits", model.mode_bits},
              {"action_bits", model.action_bits},
              {"netlist_nodes", model.netlist.nodes().size()},
              {"remote_controller", remote.has_value()},
              {"remote_netlist_nodes", remote ? remote->netlist.nodes().size() : 0},
              {"domain_states", count_to_json<json>(model.domain_states)},
              {"files", listed},
              {"lines", total_lines},
              {"bytes", total_bytes},
              {"reports", reports},
              {"model_seconds", model_seconds},
              {"seconds", seconds},
              {"output", dir.string()}};
    if (expected_records) j["expected_records"] = *expected_records;
    if (globals.json) {
      std::cout << j.dump(2) << '\n';
    } else if (!globals.quiet) {
      std::cout << fmt::format("{}: {} code written to {}\n", program, backend_name, dir.string())
                << table({{"policy", model.policy},
                          {"modes", std::to_string(model.modes)},
                          {"inputs", fmt::format("{} state bits + {} mode bits", model.state_bits, model.mode_bits)},
                          {"outputs",
                           fmt::format("{} action bits + valid{}", model.action_bits,
                                       model.dynamic() ? " + advance" : "")},
                          {"netlist", fmt::format("{} nodes", model.netlist.nodes().size())},
                          {"files", fmt::format("{} ({} lines, {} bytes)", files.size(), total_lines, total_bytes)},
                          {"seconds", fmt::format("{:.3f}", seconds)}});
    }
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_codegen_command() { return std::make_unique<CodegenCommand>(); }

}  // namespace sense::cli
