#pragma once
// The command lines of the case-study benchmarks (bench/README.md), as program_options reads
// them: `--help` prints the usage and the options and runs nothing; an unknown option or a bad
// value is one line and exit code 2, before any case runs (a bench takes minutes, and used to
// take `--help` for a folder and run anyway).
#include <boost/program_options.hpp>

#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace sense::bench {

namespace po = boost::program_options;

// The parsed options, or the exit code when the program should stop (0 after --help).
struct ParsedOptions {
  po::variables_map values;
  std::optional<int> exit_code;
};

inline ParsedOptions parse_bench_options(int argc, char** argv, const std::string& usage,
                                         const std::string& description, po::options_description options,
                                         const po::positional_options_description& positional = {},
                                         const po::options_description& hidden = po::options_description()) {
  options.add_options()("help,h", "show this help and exit");
  po::options_description all;
  all.add(options).add(hidden);
  ParsedOptions out;
  try {
    po::store(po::command_line_parser(argc, argv).options(all).positional(positional).run(), out.values);
    if (out.values.count("help")) {
      std::cout << "Usage: " << usage << "\n\n" << description << "\n\n" << options << "\n";
      out.exit_code = 0;
      return out;
    }
    po::notify(out.values);
  } catch (const po::error& e) {
    std::cerr << argv[0] << ": " << e.what() << " (see --help)\n";
    out.exit_code = 2;
  }
  return out;
}

// The benches over the case studies: `[EXAMPLES] [RESULTS]` (the problem files, default
// examples/; the results' folder, default bench/results) and `--cases a,b` besides `options`.
struct CaseBenchOptions {
  ParsedOptions parsed;
  std::filesystem::path examples, results;
  std::vector<std::string> cases;  // --cases, or the bench's own list
};

inline CaseBenchOptions parse_case_bench_options(int argc, char** argv, const std::string& name,
                                                 const std::string& description, po::options_description options,
                                                 std::vector<std::string> default_cases) {
  options.add_options()("cases", po::value<std::string>(), "only these cases, comma-separated (e.g. jet,vehi)");
  po::options_description hidden;
  hidden.add_options()("examples", po::value<std::string>()->default_value("examples"))(
      "results", po::value<std::string>()->default_value("bench/results"));
  po::positional_options_description positional;
  positional.add("examples", 1).add("results", 1);
  CaseBenchOptions out;
  out.parsed = parse_bench_options(argc, argv, name + " [EXAMPLES] [RESULTS] [options]",
                                   description +
                                       "\nEXAMPLES: the folder of the problem files (default examples);\n"
                                       "RESULTS: where the results go (default bench/results).",
                                   options, positional, hidden);
  if (out.parsed.exit_code) return out;
  const po::variables_map& vm = out.parsed.values;
  out.examples = vm["examples"].as<std::string>();
  out.results = vm["results"].as<std::string>();
  out.cases = std::move(default_cases);
  if (vm.count("cases")) {
    out.cases.clear();
    std::stringstream list(vm["cases"].as<std::string>());
    for (std::string c; std::getline(list, c, ',');) out.cases.push_back(c);
  }
  return out;
}

}  // namespace sense::bench
