// sense-engine run PROBLEM.toml [-o DIR]: the whole pipeline as the problem file says.
#include "cli.hpp"
#include "stages.hpp"
#include "text.hpp"

#include <sense/artifact_files.hpp>
#include <sense/automaton_product.hpp>
#include <sense/atomic_file.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/staged_folder.hpp>
#include <sense/verification.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <ostream>

namespace sense::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// The largest coverage picture the summary prints (characters a line, lines).
constexpr std::size_t max_picture_columns = 200, max_picture_lines = 120;

class RunCommand final : public Command {
 public:
  std::string_view name() const override { return "run"; }
  std::string_view summary() const override { return "run the whole pipeline of a problem file"; }
  std::string_view usage() const override { return "PROBLEM.toml [-o DIR] [options]"; }
  std::string_view description() const override {
    return "Runs the stages the problem file asks for and writes each artifact into DIR (default\n"
           "out/<problem name>): abstract (plant.sense), expand with 'delays' and 'rule' (ncs.sense; the\n"
           "initial state from 'initial'), synthesize with 'spec' (controller.sense), verify, and for 2-D\n"
           "plants a coverage picture (coverage.svg). Prints one summary table; --json prints one object with\n"
           "a member per stage. Exit 4: every stage worked but the problem's initial state is not winning;\n"
           "exit 5: the verification found the controller wrong.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    // clang-format off
    visible.add_options()
        ("output,o", po::value<std::string>()->value_name("DIR"), "the output folder (default out/<problem name>)")
        ("threads,j", po::value<unsigned>()->default_value(0)->value_name("N"), "abstraction threads (0: all cores)")
        ("no-verify", "skip the verification of the controller");
    // clang-format on
    hidden.add_options()("problem", po::value<std::string>()->required(), "the problem file");
    positional.add("problem", 1);
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const auto start = std::chrono::steady_clock::now();
    const Problem problem = load_problem(vm["problem"].as<std::string>());
    for (const std::string& w : problem.warnings) log::warning(w);
    const PipelineSpec& p = problem.pipeline;
    const fs::path dir = vm.count("output") ? fs::path(vm["output"].as<std::string>()) : fs::path("out") / problem.name;
    const PluginRegistry registry(globals.plugin_search);
    check_pipeline(problem, registry);
    // Every artifact goes into a stage that replaces the folder whole at the end: a kill or a
    // failed stage leaves the folder of the last complete run, and a second run into the same
    // folder is refused while this one writes (docs/cli.md, "Output folders").
    StagedFolder folder(dir, {"plant.sense", "ncs.sense", "controller.sense", "coverage.svg", "coverage.txt"});
    auto staged = [&](const char* name) { return folder.staged(name).string(); };
    auto shown = [&](const char* name) { return (dir / name).string(); };
    json summary = json::object();
    std::vector<std::vector<std::string>> rows{{"stage", "result", "seconds", "file"}};
    auto progress = [&](const std::string& stage) { log::info(fmt::format("{}: {} ...", program, stage)); };
    std::string terminal_picture;
    auto seconds = [](const json& j) { return fmt::format("{:.3f}", j.at("seconds").get<double>()); };

    progress("abstract");
    AbstractStage a{problem, staged("plant.sense"), {}};
    a.options.threads = vm["threads"].as<unsigned>();
    a.options.progress = globals.progress;
    summary["abstract"] = run_abstract(a, registry);
    rows.push_back({"abstract",
                    fmt::format("{} states, {} transitions", summary["abstract"]["states"].get<std::uint64_t>(),
                                summary["abstract"]["transitions"].dump()),
                    seconds(summary["abstract"]), shown("plant.sense")});
    if (p.delays) {
      progress("expand");
      ExpandStage e;
      e.plant_file = a.output;
      e.recorded_plant_file = shown("plant.sense");
      e.rule = p.rule;
      e.delays = *p.delays;
      e.rule_options = p.rule_options;
      e.initial_input = p.initial_input;
      if (p.initial_input) e.initial_state = p.initial_state;
      e.output = staged("ncs.sense");
      summary["expand"] = run_expand(e, registry);
      rows.push_back({"expand",
                      fmt::format("{} ({}), {} transitions", p.rule, to_string(*p.delays),
                                  summary["expand"]["transitions"].dump()),
                      seconds(summary["expand"]), shown("ncs.sense")});
      if (!p.spec.empty()) {
        progress("synthesize");
        SynthesizeStage s;
        s.ncs_file = e.output;
        s.recorded_ncs_file = shown("ncs.sense");
        s.spec = p.spec;
        s.formula = p.formula;
        s.hoa_file = p.hoa_file.string();
        s.targets = p.targets;
        s.avoid = p.avoid;
        s.safe = p.safe;
        s.spec_options = p.spec_options;
        s.output = staged("controller.sense");
        summary["synthesize"] = run_synthesize(s, registry);
        const json& sj = summary["synthesize"];
        std::string init = sj["initial_winning"].is_null()
            ? ""
            : (sj["initial_winning"].get<bool>() ? ", initial state winning" : ", initial state NOT winning");
        rows.push_back({"synthesize",
                        fmt::format("{}: {} winning states, {} mode(s){}", p.spec, sj["winning_states"].dump(),
                                    sj["modes"].get<std::size_t>(), init),
                        seconds(sj), shown("controller.sense")});
        // The controller as written (verify and the picture read the file, as a user would).
        const ControllerFile cf = read_controller(s.output);
        if (!vm.count("no-verify")) {
          progress("verify");
          const NcsFile nf = read_ncs(e.output);
          const ControlledModel cm = controlled_model(cf.controller, nf.model, Context::get());
          const VerificationReport r = verify_controller(cm.controller, cm.model);
          summary["verify"] = {{"passed", r.passed},         {"property", r.property},
                               {"failure", r.failure},       {"reachable", count_to_json<json>(r.reachable)},
                               {"iterations", r.iterations}, {"seconds", r.seconds}};
          rows.push_back(
              {"verify", r.passed ? "passed: " + r.property : "FAILED: " + r.failure, seconds(summary["verify"]), ""});
          if (!r.passed)
            log::warning(fmt::format("verify failed: {} (run sense-engine verify {} for the counterexample)", r.failure,
                                     shown("controller.sense")));
        }
        if (problem.states.dimension() >= 2) {
          // The picture by the coverage command itself: one code path for both.
          progress("coverage");
          const auto t0 = std::chrono::steady_clock::now();
          const fs::path svg = staged("coverage.svg");
          const fs::path txt = staged("coverage.txt");
          const CoveragePicture pic = coverage_picture(cf.controller, 0, 1, std::nullopt);
          write_file_atomically(svg, [&](std::ostream& o) { o << pic.svg; });
          write_file_atomically(txt, [&](std::ostream& o) { o << pic.terminal << pic.legend << '\n'; });
          summary["coverage"] = {
              {"cells", pic.cells},
              {"free_cells", pic.free_cells},
              {"winning_cells", pic.winning_cells},
              {"svg", shown("coverage.svg")},
              {"text", shown("coverage.txt")},
              {"result", fmt::format("{} of {} free cells winning", pic.winning_cells, pic.free_cells)}};
          // A picture wider or taller than a terminal (SCOTS's DC-DC grid: 801 x 800 cells) is
          // left to the files: the summary says where it is instead of scrolling it past.
          std::size_t lines = 0, widest = 0;
          for (std::size_t at = 0; at < pic.terminal.size();) {
            const std::size_t end = std::min(pic.terminal.find('\n', at), pic.terminal.size());
            widest = std::max(widest, end - at);
            ++lines;
            at = end + 1;
          }
          terminal_picture = lines <= max_picture_lines && widest <= max_picture_columns
              ? pic.terminal + pic.legend + "\n"
              : fmt::format("The coverage picture ({} columns, {} lines) is in {} and {}.\n", widest, lines,
                            shown("coverage.txt"), shown("coverage.svg"));
          summary["coverage"]["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          rows.push_back({"coverage", summary["coverage"]["result"].get<std::string>(), seconds(summary["coverage"]),
                          shown("coverage.svg")});
        }
      }
    }
    folder.publish();
    const std::pair<const char*, const char*> files[] = {
        {"abstract", "plant.sense"}, {"expand", "ncs.sense"}, {"synthesize", "controller.sense"}};
    for (const auto& [stage, file] : files)
      if (summary.contains(stage)) summary[stage]["file"] = shown(file);  // where it is now, not the stage
    summary["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    summary["output"] = dir.string();
    print_summary(globals, summary, [&] {
      return fmt::format("{}: {} ({}), artifacts in {}\n", program, problem.name, problem.file.string(), dir.string()) +
          table(rows) + fmt::format("  total {:.3f} s\n", summary["seconds"].get<double>()) +
          (summary.contains("coverage") ? "\n" + terminal_picture : std::string());
    });
    if (summary.contains("verify") && !summary["verify"]["passed"].get<bool>()) return exit_verify_failed;
    const bool losing = summary.contains("synthesize") && summary["synthesize"]["initial_winning"].is_boolean() &&
        !summary["synthesize"]["initial_winning"].get<bool>();
    if (losing) log::warning("the specification cannot be enforced from the problem's initial state (exit 4)");
    return losing ? exit_not_winning : exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_run_command() { return std::make_unique<RunCommand>(); }

}  // namespace sense::cli
