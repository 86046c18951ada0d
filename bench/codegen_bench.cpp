// Code-generation benchmark (DESIGN.md 7, 9): for each given controller,
// every backend's time (determinisation + netlist, then the backend) and the
// generated size in lines and bytes; for the Verilog module also the cells of
// a quick Yosys synthesis when yosys is on the PATH. Writes codegen.md and
// codegen.csv. Usage:
//   sense_bench_codegen RESULTS_DIR NAME=controller.sense [NAME=controller.sense ...]
// (controllers from `sense-engine run examples/robot.toml -o out/robot`, etc.;
// the two-robots synthesis takes about 70 s, so it is reused from its file).
#include <sense/huge_pages.hpp>
#include <sense/archive.hpp>
#include <sense/codegen_model.hpp>
#include <sense/context.hpp>
#include <sense/controller.hpp>
#include <sense/plugin/backend.hpp>
#include <sense/plugin_registry.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <string>
#include <unistd.h>

#include "bench_options.hpp"

namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// "Number of cells: N" of `yosys -p 'read_verilog F; synth -top T; stat'`, or -1.
long yosys_cells(const fs::path& file, const std::string& top, double& seconds) {
  if (std::system("command -v yosys >/dev/null 2>&1") != 0) return -1;
  const auto start = std::chrono::steady_clock::now();
  const std::string cmd =
      fmt::format("yosys -q -p 'read_verilog {}; synth -top {}; tee -o {}.stat stat' >/dev/null 2>&1", file.string(),
                  top, file.string());
  const int rc = std::system(cmd.c_str());
  seconds = seconds_since(start);
  if (rc != 0) return -1;
  std::ifstream in(file.string() + ".stat");
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::smatch m;
  long cells = -1;
  // The last count is the top module's (with its submodules).
  for (auto it = text.cbegin(); std::regex_search(it, text.cend(), m, std::regex("Number of cells:\\s+(\\d+)"));
       it = m.suffix().first) {
    cells = std::stol(m[1]);
  }
  return cells;
}

}  // namespace

constexpr std::size_t max_yosys_nodes = 200'000;

int main(int argc, char** argv) {
  sense::use_huge_pages(argv);  // as sense-engine runs
  namespace po = sense::bench::po;
  po::options_description hidden;
  hidden.add_options()("results", po::value<std::string>()->required())(
      "controllers", po::value<std::vector<std::string>>()->required());
  po::positional_options_description positional;
  positional.add("results", 1).add("controllers", -1);
  const auto parsed = sense::bench::parse_bench_options(
      argc, argv, "sense_bench_codegen RESULTS NAME=controller.sense ...",
      "Every backend's time and generated size for each controller (determinisation and netlist, then\n"
      "emission; Yosys cells of the Verilog module when yosys is installed), into RESULTS/codegen.md\n"
      "and .csv.",
      po::options_description("Options"), positional, hidden);
  if (parsed.exit_code) return *parsed.exit_code;
  const std::vector<std::string> controllers = parsed.values["controllers"].as<std::vector<std::string>>();
  for (const std::string& arg : controllers) {
    if (arg.find('=') == std::string::npos || arg.front() == '=') {
      std::cerr << argv[0] << ": '" << arg << "': give NAME=controller.sense (see --help)\n";
      return 2;
    }
  }
  const fs::path results = parsed.values["results"].as<std::string>();
  fs::create_directories(results);
  const sense::PluginRegistry registry;
  sense::Context& context = sense::Context::get();
  const fs::path scratch = fs::temp_directory_path() / fmt::format("sense-bench-codegen-{}", ::getpid());
  fs::create_directories(scratch);
  std::string md =
      "# Code generation\n\n"
      "`build/release/bin/sense_bench_codegen bench/results robot=... tworobots=...` (policy first). Model: "
      "determinisation, per-output-bit BDDs and the shared netlist; backend: emitting the files (HDL: with "
      "the test-bench vectors, 20,000 + 2,000 outside the domain, and a 1,000-step mode run). Cells: Yosys "
      "`synth; stat` of the Verilog module (combinational core, top `ctrl`; netlists of up to 200,000 nodes).\n\n"
      "| controller | domain states | modes | state bits | netlist nodes | backend | model s | backend s | lines | bytes | Yosys cells | Yosys s |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::string csv =
      "controller,domain_states,modes,state_bits,netlist_nodes,backend,model_seconds,backend_seconds,lines,bytes,yosys_cells,yosys_seconds\n";
  for (const std::string& arg : controllers) {
    const std::size_t eq = arg.find('=');
    const std::string name = arg.substr(0, eq), file = arg.substr(eq + 1);
    const sense::Controller c = sense::controller_from(sense::read_archive(file, context));
    auto start = std::chrono::steady_clock::now();
    const sense::CodegenModel model = sense::make_codegen_model(c, sense::DeterminizationPolicy::first, 1);
    const double model_s = seconds_since(start);  // once per controller: every backend reads the same model
    for (const std::string backend_name : {"c", "cpp", "c-lut", "vhdl", "verilog"}) {
      const auto backend = registry.create_as<sense::Backend>(sense::PluginKind::backend, backend_name);
      const sense::Options options = sense::Options::validate(backend->options(), {}, backend_name);
      sense::BackendRequest request{model, "ctrl", fs::path(file).filename().string()};
      std::vector<sense::GeneratedFile> files;
      std::string note;
      start = std::chrono::steady_clock::now();
      try {
        files = backend->generate(request, options);
      } catch (const std::exception& e) {
        note = e.what();
      }
      const double backend_s = seconds_since(start);
      std::size_t lines = 0, bytes = 0;
      long cells = -1;
      double yosys_s = 0;
      for (const sense::GeneratedFile& f : files) {
        lines += static_cast<std::size_t>(std::count(f.contents.begin(), f.contents.end(), '\n'));
        bytes += f.contents.size();
        // A quick synthesis is quick only for small netlists (Yosys on millions of nodes takes hours).
        if (f.name == "ctrl.v" && model.netlist.nodes().size() <= max_yosys_nodes) {
          const fs::path p = scratch / f.name;
          std::ofstream(p) << f.contents;
          cells = yosys_cells(p, "ctrl", yosys_s);
        }
      }
      const std::string row_note = note.empty() ? "" : " (refused: " + note.substr(0, note.find(';')) + ")";
      md += fmt::format("| {} | {} | {} | {} | {} | {}{} | {:.3f} | {:.3f} | {} | {} | {} | {} |\n", name,
                        model.domain_states.str(), model.modes, model.state_bits, model.netlist.nodes().size(),
                        backend_name, row_note, model_s, backend_s, lines, bytes,
                        cells < 0 ? "—" : std::to_string(cells), cells < 0 ? "—" : fmt::format("{:.1f}", yosys_s));
      csv += fmt::format("{},{},{},{},{},{},{:.4f},{:.4f},{},{},{},{:.2f}\n", name, model.domain_states.str(),
                         model.modes, model.state_bits, model.netlist.nodes().size(), backend_name, model_s, backend_s,
                         lines, bytes, cells, yosys_s);
      std::cout << name << " " << backend_name << ": " << lines << " lines, " << backend_s << " s" << row_note
                << std::endl;
    }
  }
  fs::remove_all(scratch);
  std::ofstream(results / "codegen.md") << md;
  std::ofstream(results / "codegen.csv") << csv;
  return 0;
}
