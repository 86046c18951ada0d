// The abstraction benchmark: every case study's problem file, abstracted with
// 1 and 2 threads, each run in its own process (so that peak RSS is per run).
// Writes bench/results/abstraction.md and abstraction.csv.
//   sense_bench_abstraction [EXAMPLES_DIR] [RESULTS_DIR] [--cases a,b,...]
#include <sense/huge_pages.hpp>
#include <sense/abstraction.hpp>
#include <sense/context.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>

#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "bench_options.hpp"

namespace {

namespace fs = std::filesystem;

struct Row {
  std::string name;
  unsigned threads = 0;
  std::string line;  // cells,pairs,transitions,bdd_nodes,seconds,explicit,bdd,rss_mib or an error
  bool ok = false;
};

std::string run_case(const fs::path& file, unsigned threads) {
  sense::Context::init({});
  const sense::Problem p = sense::load_problem(file);
  const sense::PluginRegistry registry;
  const auto plant = sense::make_plant(p, registry);
  sense::AbstractionOptions o;
  o.threads = threads;
  const auto a = sense::abstract_plant(*plant, p.states, p.inputs, sense::removed_cells(p), o, sense::Context::get());
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto& s = a.stats;
  return fmt::format("{},{},{},{},{:.3f},{:.3f},{:.3f},{:.0f}", s.states, s.pairs, s.transitions.str(), s.bdd_nodes,
                     s.seconds, s.seconds_explicit, s.seconds_bdd, static_cast<double>(usage.ru_maxrss) / 1024);
}

Row in_child(const std::string& name, const fs::path& file, unsigned threads) {
  int fds[2];
  if (pipe(fds) != 0) return {name, threads, "pipe failed", false};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    std::string out;
    int code = 0;
    try {
      out = run_case(file, threads);
    } catch (const std::exception& e) {
      out = std::string("error: ") + e.what();
      code = 1;
    }
    (void)!write(fds[1], out.data(), out.size());
    close(fds[1]);
    _exit(code);
  }
  close(fds[1]);
  std::string out;
  char buffer[4096];
  ssize_t n;
  while ((n = read(fds[0], buffer, sizeof buffer)) > 0) out.append(buffer, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return {name, threads, out, WIFEXITED(status) && WEXITSTATUS(status) == 0};
}

}  // namespace

int main(int argc, char** argv) {
  sense::use_huge_pages(argv);  // as sense-engine runs
  const auto parsed = sense::bench::parse_case_bench_options(
      argc, argv, "sense_bench_abstraction",
      "Every case study's plant abstraction with 1 and 2 threads, each in its own process, into\n"
      "RESULTS/abstraction.md and .csv.",
      sense::bench::po::options_description("Options"),
      {"di", "robot16", "robot64", "tworobots", "jet", "dcdc", "scots-dcdc", "vehi", "scots-vehicle", "inver"});
  if (parsed.parsed.exit_code) return *parsed.parsed.exit_code;
  const fs::path examples = parsed.examples, results = parsed.results;
  const std::vector<std::string>& cases = parsed.cases;
  std::vector<Row> rows;
  for (const std::string& c : cases) {
    for (unsigned threads : {1u, 2u}) {
      std::cerr << fmt::format("abstraction: {} with {} thread{}...\n", c, threads, threads > 1 ? "s" : "");
      rows.push_back(in_child(c, examples / (c + ".toml"), threads));
      std::cerr << "  " << rows.back().line << "\n";
    }
  }
  fs::create_directories(results);
  std::ofstream csv(results / "abstraction.csv");
  csv << "case,threads,cells,pairs,transitions,bdd_nodes,seconds,seconds_boxes,seconds_bdd,peak_rss_mib\n";
  std::ofstream md(results / "abstraction.md");
  md << "# Plant abstraction benchmark\n\n"
     << "`build/release/bin/sense_bench_abstraction` (one process per run; seconds are wall clock of the whole\n"
     << "abstraction: successor boxes, then the relation BDD).\n\n"
     << "| case | threads | cells | pairs | transitions \\|F\\| | BDD nodes | seconds | boxes | BDD | peak RSS (MiB) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    if (!r.ok) {
      md << "| " << r.name << " | " << r.threads << " | " << r.line << " |\n";
      continue;
    }
    csv << r.name << "," << r.threads << "," << r.line << "\n";
    std::string cells = r.line;
    std::string spaced;
    for (char ch : cells) spaced += ch == ',' ? std::string(" | ") : std::string(1, ch);
    cells = spaced;
    md << "| " << r.name << " | " << r.threads << " | " << cells << " |\n";
  }
  std::cerr << "wrote " << (results / "abstraction.md").string() << "\n";
  return 0;
}
