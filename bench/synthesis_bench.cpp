// Synthesis benchmarks (issue: specification plugins and controller synthesis):
// the robot and two-robots examples with their own specifications, and for
// every Table 1 case safety and reachability on delays (2,2). Each case runs in
// its own process (fresh BDD package, own peak RSS, time limit). Writes
// bench/results/synthesis.md and synthesis.csv.
//
//   sense_bench_synthesis [EXAMPLES_DIR] [RESULTS_DIR] [--cases a,b,...] [--limit SECONDS]
//                         [--rule NAME] [--delays N,M] [--engine auto|bdd|explicit] [--out STEM]
// --rule and --delays (default prolonged, 2,2; the examples keep their own delays) write
// RESULTS_DIR/STEM.md and .csv (default stem: synthesis, or synthesis-RULE-N-M); --engine
// (default auto, as synthesize) adds -ENGINE to the default stem when it is not auto.
#include <sense/pipeline.hpp>
#include <sense/huge_pages.hpp>
#include <sense/abstraction.hpp>
#include <sense/context.hpp>
#include <sense/delay_bounds.hpp>
#include <sense/error.hpp>
#include <sense/game.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>
#include <sense/synthesis.hpp>

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "bench_options.hpp"
#include "child.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Case {
  std::string name;  // example file stem
  std::string spec;  // "problem" (the file's own), "safety", "reach"
};

// A box over the middle `fraction` of every axis of the state grid.
sense::NamedSet central_box(const sense::Grid& g, double fraction, const std::string& name) {
  sense::Box b;
  for (const sense::Axis& a : g.axes()) {
    const double span = a.last() - a.first, margin = span * (1 - fraction) / 2;
    b.intervals.emplace_back(a.first + margin, a.last() - margin);
  }
  return {name, {b}, sense::BoxMode::outer, ""};
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024;
}

// case,spec,N,M,ncs states,winning states,iterations,inner,pre calls,expand s,synthesis s,peak nodes,controller nodes,rss
struct Setting {
  std::string rule = "prolonged";
  int n = 2, m = 2;
  sense::GameEngine engine = sense::GameEngine::automatic;
};

void run_case(const Case& c, const fs::path& file, const Setting& setting, int fd) {
  sense::Context::init({});
  const sense::Problem p = sense::load_problem(file);
  const sense::PluginRegistry registry;
  const auto plant = sense::make_plant(p, registry);
  const auto a = sense::abstract_plant(*plant, p.states, p.inputs, sense::removed_cells(p), {}, sense::Context::get());
  const sense::PlantModel pm = sense::plant_model_of(a, p.sampling.tau);
  const bool own = c.spec == "problem";
  const sense::DelayBounds d =
      own && p.pipeline.delays ? *p.pipeline.delays : sense::DelayBounds{setting.n, setting.n, setting.m, setting.m};
  std::optional<std::vector<std::uint64_t>> u0;
  if (own && p.pipeline.initial_input) u0 = p.inputs.indices_of(*p.pipeline.initial_input);
  auto t = Clock::now();
  const sense::NcsModel model = sense::expand_model(registry, pm, setting.rule, d, u0, p.pipeline.rule_options);
  const double expand_seconds = since(t);
  t = Clock::now();
  const sense::Game game(model, true, setting.engine);
  auto lifted = [&](const sense::NamedSet& s) {
    return game.lift(model.lift(sense::cells_of(s, pm.layout, {0, sense::Copy::current})));
  };
  sense::SynthesisResult r;
  std::string spec = c.spec;
  if (own) {
    std::vector<bdd> targets;
    for (const std::string& name : p.pipeline.targets) targets.push_back(lifted(*p.find_set(name)));
    spec = p.pipeline.spec;
    r = sense::solve_recurrence(game, targets, p.pipeline.targets, game.valid());
  } else if (c.spec == "safety") {
    r = sense::solve_safety(game, lifted(central_box(p.states, 0.8, "safe")));
  } else {
    const sense::NamedSet* named = p.find_set("target");
    r = sense::solve_reach(game, lifted(named ? *named : central_box(p.states, 0.2, "target")), game.valid());
  }
  const double synthesis_seconds = since(t);
  std::vector<bdd> pairs;
  for (const auto& m : r.modes) pairs.push_back(m.pairs);
  const std::string line =
      fmt::format("{},{},{},{},{},{},{},{},{},{},{:.3f},{:.3f},{},{},{:.0f}\n", c.name, spec,
                  game.arena_built() ? "explicit" : "bdd", d.sc_max, d.ca_max, model.states().str(),
                  sense::Set(model.layout, model.state_space(), r.winning).count().str(), r.statistics.iterations,
                  r.statistics.inner_iterations, r.statistics.pre_calls, expand_seconds, synthesis_seconds,
                  r.statistics.peak_nodes, bdd_anodecount(pairs.data(), static_cast<int>(pairs.size())), peak_rss_mb());
  (void)!write(fd, line.data(), line.size());
}

}  // namespace

int main(int argc, char** argv) {
  sense::use_huge_pages(argv);  // as sense-engine runs
  namespace po = sense::bench::po;
  po::options_description options("Options");
  options.add_options()("limit", po::value<double>()->default_value(600), "seconds a case may take")(
      "rule", po::value<std::string>()->default_value("prolonged"), "the construction rule")(
      "delays", po::value<std::string>()->default_value("2,2"), "constant delays N,M")(
      "engine", po::value<std::string>()->default_value("auto"), "auto, bdd or explicit")(
      "out", po::value<std::string>(), "the results' file stem (default: synthesis[-RULE-N-M[-ENGINE]])");
  const auto parsed = sense::bench::parse_case_bench_options(
      argc, argv, "sense_bench_synthesis",
      "Synthesis of the robot and two-robots examples (their specifications) and safety and reach of every\n"
      "Table 1 case, each in its own process, into RESULTS/synthesis*.md and .csv.",
      options, {});
  if (parsed.parsed.exit_code) return *parsed.parsed.exit_code;
  const po::variables_map& vm = parsed.parsed.values;
  const fs::path examples = parsed.examples, results = parsed.results;
  const double limit = vm["limit"].as<double>();
  const std::vector<std::string> only = parsed.cases;  // empty: every case
  Setting setting;
  setting.rule = vm["rule"].as<std::string>();
  std::string stem = vm.count("out") ? vm["out"].as<std::string>() : "";
  try {
    setting.engine = sense::parse_game_engine(vm["engine"].as<std::string>());
    const sense::DelayBounds d = sense::parse_delay_bounds(vm["delays"].as<std::string>(), "--delays");
    if (!d.constant()) throw sense::Error("--delays: give constant delays N,M");
    setting.n = d.sc_max;
    setting.m = d.ca_max;
  } catch (const sense::Error& e) {
    std::cerr << argv[0] << ": " << e.what() << "\n";
    return 2;
  }
  if (stem.empty()) {
    stem = setting.rule == "prolonged" && setting.n == 2 && setting.m == 2
        ? "synthesis"
        : fmt::format("synthesis-{}-{}-{}", setting.rule, setting.n, setting.m);
    if (setting.engine != sense::GameEngine::automatic) stem += fmt::format("-{}", sense::to_string(setting.engine));
  }
  std::vector<Case> cases = {{"robot", "problem"}, {"tworobots", "problem"}};
  for (const char* name : {"di", "robot16", "robot64", "jet", "dcdc", "vehi", "inver"}) {
    cases.push_back({name, "safety"});
    cases.push_back({name, "reach"});
  }
  std::string csv =
      "case,spec,engine,N,M,ncs_states,winning_states,iterations,inner_iterations,pre_calls,expand_s,synthesis_s,"
      "peak_nodes,controller_nodes,peak_rss_mb\n";
  std::string md =
      "# Synthesis\n\n"
      "`build/release/bin/sense_bench_synthesis` (one process per case; " +
      fmt::format("{:.0f}", limit) +
      " s limit). *robot*, *tworobots*: the examples' own specifications (generalized recurrence over their "
      "targets, their delays and initial input). Table 1 cases, delays (" +
      fmt::format("{},{}", setting.n, setting.m) +
      "): *safety* of the box over the middle "
      "80% of every state axis; *reach* of the problem's set `target`, or the box over the middle 20%. Rule `" +
      setting.rule +
      "` (the examples' order: interleaved for the robots, inputs below the states otherwise), the reduced arena "
      "(docs/specs.md). *engine*: where the fixed point ran (`--engine " +
      std::string(sense::to_string(setting.engine)) +
      "`: the explicit arena where the game fits it, docs/specs.md). *synthesis s*: the fixed point and "
      "the controller extraction; *expand s*: the NCS construction.\n\n"
      "| case | spec | engine | N,M | NCS states | winning | iterations (inner) | pre calls | expand s | synthesis s | peak nodes | controller nodes | peak RSS MiB |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Case& c : cases) {
    if (!only.empty() && std::find(only.begin(), only.end(), c.name) == only.end()) continue;
    std::cerr << "synthesis: " << c.name << " " << c.spec << "..." << std::endl;
    const auto child = sense::bench::run_in_child(
        [&](int fd) { run_case(c, examples / (c.name + ".toml"), setting, fd); }, limit, limit);
    std::string line = child.lines;
    if (child.timed_out || line.empty()) line = fmt::format("{},{},,,over the {:.0f} s limit\n", c.name, c.spec, limit);
    csv += line;
    std::vector<std::string> f;
    std::stringstream ss(line.substr(0, line.find('\n')));
    for (std::string s; std::getline(ss, s, ',');) f.push_back(s);
    if (f.size() < 15) {
      md += fmt::format("| {} | {} | | | {} | | | | | | | | |\n", c.name, c.spec, line.substr(0, line.find('\n')));
      continue;
    }
    md += fmt::format("| {} | {} | {} | {},{} | {} | {} | {} ({}) | {} | {} | {} | {} | {} | {} |\n", f[0], f[1], f[2],
                      f[3], f[4], f[5], f[6], f[7], f[8], f[9], f[10], f[11], f[12], f[13], f[14]);
  }
  fs::create_directories(results);
  std::ofstream(results / (stem + ".csv")) << csv;
  std::ofstream(results / (stem + ".md")) << md;
  std::cerr << "wrote " << (results / (stem + ".md")).string() << "\n";
  return 0;
}
