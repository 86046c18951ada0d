#pragma once
// The command lines of the case-study benchmarks (bench/README.md), as program_options reads
// them: `--help` prints the usage and the options and runs nothing; an unknown option or a bad
// value is one line and exit code 2, before any case runs (a bench takes minutes, and used to
// take `--help` for a folder and run anyway).
#include <boost/program_options.hpp>

#include <iostream>
#include <optional>
#include <string>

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

}  // namespace sense::bench
