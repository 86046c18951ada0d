// The SENSE paper's Table 1 reproduced: for each case study and delay pair,
// the plant |F|, the NCS transitions (ours and the SENSE-compatible count),
// construction seconds, BDD nodes and peak RSS; one process per case.
// Writes bench/results/table1.md and table1.csv.
//   sense_bench_table1 [EXAMPLES_DIR] [RESULTS_DIR] [--cases a,b,...] [--monolithic] [--limit SECONDS]
//                      [--order interleaved|inputs-below]
#include <sense/pipeline.hpp>
#include <sense/huge_pages.hpp>
#include <sense/abstraction.hpp>
#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/plant_model.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>

#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "bench_options.hpp"
#include "child.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string variable_order = "inputs-below";  // --order
const std::vector<std::pair<int, int>> pairs = {{2, 2}, {2, 3}, {2, 4}, {2, 5}, {3, 2},
                                                {3, 3}, {3, 4}, {3, 5}, {4, 2}, {4, 3}};

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Cell mode (`--cell plant.sense N M ours|sense [--monolithic]`): one
// expansion in a fresh process, from the plant file as `sense-engine expand`
// reads it (the boxes still encoded), nothing cached and no inherited BDD
// tables. Times the construction with its exact count, not the file read.
// Prints "count,seconds,nodes,mono nodes,mono seconds,peak RSS".
int run_cell(const fs::path& file, int n, int m, const std::string& variant, bool monolithic) {
  sense::Context::init({});
  const sense::PluginRegistry registry;
  const sense::Archive archive = sense::read_archive(file, sense::Context::get());
  const sense::PlantModel pm = sense::plant_model_from(archive);
  const std::map<std::string, sense::OptionValue> options = variant == "sense"
      ? std::map<std::string, sense::OptionValue>{{"compat", std::string("sense")}}
      : std::map<std::string, sense::OptionValue>{{"order", variable_order}};
  auto t = Clock::now();
  const sense::NcsModel model = sense::expand_model(registry, pm, "prolonged", {n, n, m, m}, std::nullopt, options);
  const sense::Count count = model.transitions();
  const double seconds = since(t);
  std::string mono_nodes, mono_seconds;
  if (monolithic) {
    t = Clock::now();
    const bdd r = model.monolithic();
    mono_seconds = fmt::format("{:.3f}", since(t));
    mono_nodes = std::to_string(bdd_nodecount(r));
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::cout << fmt::format("{},{:.3f},{},{},{},{:.0f}\n", count.str(), seconds, model.nodes(), mono_nodes, mono_seconds,
                           static_cast<double>(usage.ru_maxrss) / 1024)
            << std::flush;
  return 0;
}

// One cell in a fresh process (this program in cell mode); nothing when it
// fails or runs out of time.
std::optional<std::vector<std::string>> measure(const fs::path& plant_file, int n, int m, const std::string& variant,
                                                bool monolithic, double limit) {
  const sense::bench::ChildOutput child = sense::bench::run_in_child(
      [&](int fd) {
        dup2(fd, STDOUT_FILENO);
        std::vector<std::string> args = {"sense_bench_table1", "--cell", plant_file.string(), std::to_string(n),
                                         std::to_string(m),    variant,  "--order",           variable_order};
        if (monolithic) args.push_back("--monolithic");
        std::vector<char*> argv;
        for (std::string& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        execv("/proc/self/exe", argv.data());
        _exit(127);
      },
      limit, limit);
  if (child.timed_out || child.lines.empty() || child.lines.find(',') == std::string::npos) return std::nullopt;
  std::vector<std::string> f;
  std::stringstream fields(child.lines.substr(0, child.lines.find('\n')));
  for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
  f.resize(6);
  return f;
}

// One line per delay pair: case,N,M,|F|,abstraction s,ours,ours s,ours nodes,sense,sense s,sense nodes,monolithic nodes,monolithic s,rss
// Writes one line per delay pair to `fd` as soon as it is measured.
void run_case(const std::string& name, const fs::path& file, bool monolithic, double limit, int fd) {
  sense::Context::init({});
  const sense::Problem p = sense::load_problem(file);
  const sense::PluginRegistry registry;
  const auto plant = sense::make_plant(p, registry);
  const auto start = Clock::now();
  const auto a = sense::abstract_plant(*plant, p.states, p.inputs, sense::removed_cells(p), {}, sense::Context::get());
  const double abstraction_seconds = since(start);
  // The plant file every cell reads, as `sense-engine abstract` writes it.
  char dir_template[] = "/tmp/sense-table1-XXXXXX";
  const char* dir = mkdtemp(dir_template);
  if (!dir) throw std::runtime_error("cannot create a temporary directory");
  const fs::path plant_file = fs::path(dir) / (name + ".sense");
  sense::write_archive(plant_file, sense::plant_archive(p, *plant, a));
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup{dir};
  for (const auto& [n, m] : pairs) {
    const auto ours = measure(plant_file, n, m, "ours", false, limit);
    const auto compat = ours ? measure(plant_file, n, m, "sense", false, limit) : std::nullopt;
    // The monolithic relation in a process of its own: over the limit it voids only its columns.
    std::string mono_nodes, mono_seconds;
    if (ours && monolithic && n == 2 && m == 2) {
      const auto mono = measure(plant_file, n, m, "ours", true, limit);
      mono_nodes = mono ? (*mono)[3] : fmt::format("over the {:.0f} s limit", limit);
      mono_seconds = mono ? (*mono)[4] : "";
    }
    std::string line;
    if (!ours || !compat) {
      line = fmt::format("{},{},{},over the {:.0f} s limit\n", name, n, m, limit);
    } else {
      const double rss = std::max(std::stod((*ours)[5]), std::stod((*compat)[5]));
      line = fmt::format("{},{},{},{},{:.3f},{},{},{},{},{},{},{},{},{:.0f}\n", name, n, m, a.stats.transitions.str(),
                         abstraction_seconds, (*ours)[0], (*ours)[1], (*ours)[2], (*compat)[0], (*compat)[1],
                         (*compat)[2], mono_nodes, mono_seconds, rss);
    }
    (void)!write(fd, line.data(), line.size());
  }
}

// Runs one case in a child process; a pair that takes longer than the limit
// ends the case (the remaining pairs are reported as over the limit).
std::string in_child(const std::string& name, const fs::path& file, bool monolithic, double first_limit,
                     double pair_limit) {
  const sense::bench::ChildOutput child = sense::bench::run_in_child(
      [&](int fd) { run_case(name, file, monolithic, pair_limit, fd); }, first_limit, 3 * pair_limit);
  std::string out = child.lines;
  if (child.timed_out) {
    const std::size_t done = static_cast<std::size_t>(std::count(out.begin(), out.end(), '\n'));
    for (std::size_t i = done; i < pairs.size(); ++i) {
      out += fmt::format("{},{},{},over the {:.0f} s limit\n", name, pairs[i].first, pairs[i].second, pair_limit);
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  sense::use_huge_pages(argv);  // as sense-engine runs
  if (argc >= 6 && std::string(argv[1]) == "--cell") {
    for (int i = 6; i + 1 < argc; ++i) {
      if (std::string(argv[i]) == "--order") variable_order = argv[i + 1];
    }
    const bool mono = std::string(argv[argc - 1]) == "--monolithic";
    try {
      return run_cell(argv[2], std::stoi(argv[3]), std::stoi(argv[4]), argv[5], mono);
    } catch (const std::exception& e) {
      std::cerr << "cell: " << e.what() << "\n";
      return 1;
    }
  }
  namespace po = sense::bench::po;
  po::options_description options("Options");
  options.add_options()("monolithic", "also the monolithic relation at (2,2)")(
      "order", po::value<std::string>(), "the rules' variable order (e.g. interleaved)")(
      "limit", po::value<double>()->default_value(60), "seconds a delay pair may take");
  const auto parsed = sense::bench::parse_case_bench_options(
      argc, argv, "sense_bench_table1",
      "The SENSE paper's Table 1: every case's plant abstracted once, then every delay pair expanded in\n"
      "a fresh process, into RESULTS/table1.md and .csv.",
      options, {"di", "robot16", "robot64", "jet", "dcdc", "vehi", "inver"});
  if (parsed.parsed.exit_code) return *parsed.parsed.exit_code;
  const po::variables_map& vm = parsed.parsed.values;
  const fs::path examples = parsed.examples, results = parsed.results;
  const std::vector<std::string>& cases = parsed.cases;
  const bool monolithic = vm.count("monolithic") > 0;
  if (vm.count("order")) variable_order = vm["order"].as<std::string>();
  const double pair_limit = vm["limit"].as<double>();
  fs::create_directories(results);
  std::ofstream csv(results / "table1.csv");
  csv << "case,N,M,plant_transitions,abstraction_seconds,ncs_transitions,ncs_seconds,ncs_bdd_nodes,"
         "sense_transitions,sense_seconds,sense_bdd_nodes,monolithic_nodes,monolithic_seconds,peak_rss_mib\n";
  std::ofstream md(results / "table1.md");
  md << "# The SENSE paper's Table 1, reproduced\n\n"
     << "`build/release/bin/sense_bench_table1`: one process per case abstracts the plant and writes its plant file;\n"
     << "then every cell and count runs in a fresh process that reads that file, as `sense-engine expand` does, so\n"
     << "nothing is cached from the cells before it. *ours*: rule `prolonged`, transitions over\n"
     << "valid codes with channel initialisation (DESIGN.md 4.1); *SENSE*: `compat = \"sense\"`, minterms over all of\n"
     << "SENSE's variables, the number its tool prints. Seconds: construction of the partitioned model and its exact\n"
     << "count (no monolithic relation).\n\n"
     << "| case | (N,M) | plant \\|F\\| | NCS transitions (ours) | s | BDD nodes | SENSE count | s | monolithic nodes | s | peak RSS (MiB) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& c : cases) {
    std::cerr << "table 1: " << c << "...\n";
    const std::string out = in_child(c, examples / (c + ".toml"), monolithic, 300, pair_limit);
    std::cerr << out;
    csv << out;
    std::stringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
      std::vector<std::string> f;
      std::stringstream fields(line);
      for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
      if (f.size() < 14) {
        f.resize(4);
        md << fmt::format("| {} | ({},{}) | {} |\n", f[0], f[1], f[2], f[3]);
        continue;
      }
      md << fmt::format("| {} | ({},{}) | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", f[0], f[1], f[2], f[3], f[5],
                        f[6], f[7], f[8], f[9], f[11], f[12], f[13]);
    }
  }
  std::cerr << "wrote " << (results / "table1.md").string() << "\n";
  return 0;
}
