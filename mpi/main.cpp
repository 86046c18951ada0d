// sense-engine-mpi abstract PROBLEM.toml -o plant.sense, run as `mpirun -np K ...`: the
// plant abstraction split over K ranks, each the shard of its rank (abstract --shard r/K:
// a contiguous range of states holding 1/K of the kept states), sent to rank 0 as the
// bytes of a shard file and merged there into the plant file that `sense-engine abstract`
// writes, byte for byte in its payloads (docs/cluster.md).
#include <sense/abstraction.hpp>
#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/plant_model.hpp>
#include <sense/plant_shards.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>
#include <sense/version.hpp>

#include <boost/program_options.hpp>
#include <fmt/format.h>
#include <mpi.h>
#include <sched.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace po = boost::program_options;
using nlohmann::json;

constexpr int exit_ok = 0, exit_failed = 1, exit_usage = 2, exit_internal = 3;
constexpr const char* program = "sense-engine-mpi";

constexpr const char* overview =
    "Usage: mpirun -np K sense-engine-mpi abstract PROBLEM.toml -o plant.sense [options]\n"
    "\n"
    "The plant abstraction of `sense-engine abstract`, split over the K ranks of an MPI job:\n"
    "rank r computes the successor boxes and the relation of shard r/K (a contiguous range of\n"
    "states holding 1/K of the kept ones), rank 0 gathers the shards one at a time and writes\n"
    "the plant file a single process writes (the same payloads and boxes, byte for byte).\n"
    "A rank's threads default to the cores it is bound to (mpirun binds ranks to cores unless\n"
    "given --bind-to none; unbound ranks share the node's cores).\n";

// The status word before a rank's shard: its size, or this for a failure (then the message).
constexpr std::uint64_t failed_status = std::numeric_limits<std::uint64_t>::max();
// MPI counts are ints: bytes travel in pieces of at most 1 GiB.
constexpr std::uint64_t piece = std::uint64_t{1} << 30;

void send_bytes(const std::string& bytes, std::uint64_t status, int to) {
  MPI_Send(&status, 1, MPI_UINT64_T, to, 0, MPI_COMM_WORLD);
  for (std::uint64_t at = 0; at < bytes.size(); at += piece) {
    MPI_Send(bytes.data() + at, static_cast<int>(std::min<std::uint64_t>(piece, bytes.size() - at)), MPI_BYTE, to, 1,
             MPI_COMM_WORLD);
  }
}

// A rank's shard bytes; its failure as sense::Error naming the rank.
std::string receive_shard(int from) {
  std::uint64_t status = 0;
  MPI_Recv(&status, 1, MPI_UINT64_T, from, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  MPI_Status probe;
  MPI_Probe(from, 1, MPI_COMM_WORLD, &probe);
  std::string bytes;
  std::uint64_t size = status;
  if (status == failed_status) {
    int n = 0;
    MPI_Get_count(&probe, MPI_BYTE, &n);
    size = static_cast<std::uint64_t>(n);
  }
  bytes.resize(size);
  for (std::uint64_t at = 0; at < size; at += piece) {
    MPI_Recv(bytes.data() + at, static_cast<int>(std::min<std::uint64_t>(piece, size - at)), MPI_BYTE, from, 1,
             MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  }
  if (status == failed_status) throw sense::Error(fmt::format("rank {}: {}", from, bytes));
  return bytes;
}

// Ranks on this node, for the default thread count.
int ranks_on_node() {
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int n = 1;
  MPI_Comm_size(node, &n);
  MPI_Comm_free(&node);
  return n;
}

// The cores this rank may run on: those of its affinity mask (mpirun binds ranks to cores
// unless told --bind-to none); unbound ranks share the node's cores.
unsigned default_threads() {
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const unsigned shared = std::max(1u, cores / static_cast<unsigned>(ranks_on_node()));
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return shared;
  const auto allowed = static_cast<unsigned>(std::max(1, CPU_COUNT(&set)));
  return allowed >= cores ? shared : allowed;
}

struct Arguments {
  std::string problem, output;
  unsigned threads = 0;
  bool json = false, quiet = false;
  sense::PluginSearch plugins;
};

// Parses the command line; nullopt after --help or --version (printed by rank 0).
std::optional<Arguments> parse(int argc, char** argv, int rank) {
  if (argc < 2) throw po::error("no command (abstract; sense-engine-mpi --help)");
  const std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help" || command == "--version") {
    if (rank == 0)
      std::cout << (command == "--version" ? fmt::format("{} {}\n", program, sense::version_string) : overview);
    return std::nullopt;
  }
  if (command != "abstract") throw po::error("unknown command '" + command + "' (abstract; sense-engine-mpi --help)");
  po::options_description visible("sense-engine-mpi abstract options");
  // clang-format off
  visible.add_options()
      ("output,o", po::value<std::string>()->value_name("FILE"), "the plant model to write (rank 0)")
      ("threads,j", po::value<unsigned>()->default_value(0)->value_name("N"),
       "worker threads per rank (0: the cores the rank is bound to)")
      ("plugin-path", po::value<std::vector<std::string>>()->composing()->value_name("DIR"), "also load plugins from DIR")
      ("json", "print the summary as JSON")
      ("quiet,q", "print nothing but errors")
      ("help,h", "this help");
  // clang-format on
  po::options_description hidden;
  hidden.add_options()("problem", po::value<std::string>(), "the problem file");
  po::positional_options_description positional;
  positional.add("problem", 1);
  po::options_description all;
  all.add(visible).add(hidden);
  po::variables_map vm;
  po::store(po::command_line_parser(argc - 1, argv + 1).options(all).positional(positional).run(), vm);
  if (vm.count("help")) {
    if (rank == 0) std::cout << overview << '\n' << visible;
    return std::nullopt;
  }
  if (!vm.count("problem")) throw po::error("a problem file is required");
  if (!vm.count("output")) throw po::error("the option '--output' is required");
  Arguments a;
  a.problem = vm["problem"].as<std::string>();
  a.output = vm["output"].as<std::string>();
  a.threads = vm["threads"].as<unsigned>();
  a.json = vm.count("json") > 0;
  a.quiet = vm.count("quiet") > 0;
  if (vm.count("plugin-path")) {
    for (const std::string& p : vm["plugin-path"].as<std::vector<std::string>>()) a.plugins.paths.emplace_back(p);
  }
  return a;
}

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// This rank's shard as the bytes of a plant-shard file.
std::string abstract_shard(const Arguments& a, int rank, int ranks) {
  const sense::Problem problem = sense::load_problem(a.problem);
  const sense::PluginRegistry registry(a.plugins);
  const auto plant = sense::make_plant(problem, registry);
  sense::AbstractionOptions options;
  options.threads = a.threads ? a.threads : default_threads();
  options.shard = sense::AbstractionShard{static_cast<unsigned>(rank), static_cast<unsigned>(ranks)};
  const sense::PlantAbstraction abstraction = sense::abstract_plant(
      *plant, problem.states, problem.inputs, sense::removed_cells(problem), options, sense::Context::get());
  return sense::encode_archive(sense::plant_archive(problem, *plant, abstraction));
}

int run(const Arguments& a, int rank, int ranks) {
  const auto start = std::chrono::steady_clock::now();
  if (rank != 0) {
    try {
      const std::string bytes = abstract_shard(a, rank, ranks);
      send_bytes(bytes, bytes.size(), 0);
    } catch (const std::exception& e) {
      send_bytes(e.what(), failed_status, 0);
    }
    return exit_ok;  // rank 0 reports
  }
  // Rank 0 takes the shards in rank order; when anything fails it still takes the messages of
  // the ranks after (each sends one, and may be blocked sending it), then reports.
  int taken = 1;
  auto drain = [&] {
    for (; taken < ranks; ++taken) {
      try {
        receive_shard(taken);
      } catch (const sense::Error&) {
      }
    }
  };
  double own_seconds = 0;
  std::vector<double> received_after(static_cast<std::size_t>(ranks), 0.0);
  sense::Archive merged;
  try {
    const std::string own = abstract_shard(a, 0, ranks);
    own_seconds = since(start);
    received_after[0] = own_seconds;
    merged = sense::merge_plant_shards(sense::ShardSource{
        static_cast<std::size_t>(ranks),
        [&](std::size_t i, const std::shared_ptr<const sense::Layout>& onto) {
          std::string bytes;
          if (i == 0) {
            bytes = own;
          } else {
            ++taken;  // its message is consumed, whatever it holds
            bytes = receive_shard(static_cast<int>(i));
          }
          received_after[i] = since(start);
          return sense::decode_archive(bytes, fmt::format("the shard of rank {}", i), sense::Context::get(), onto);
        },
        [](std::size_t i) { return fmt::format("rank {}", i); }});
  } catch (...) {
    drain();
    throw;
  }
  sense::write_archive(a.output, merged);
  json j = merged.metadata.extra.at("abstraction");
  j["file"] = a.output;
  j["problem"] = merged.metadata.extra.value("problem", "");
  j["ranks"] = ranks;
  j["seconds_rank0"] = own_seconds;
  j["seconds_gathered"] = received_after;
  j["seconds_wall"] = since(start);
  if (a.json) {
    std::cout << j.dump(2) << '\n';
  } else if (!a.quiet) {
    std::cout << fmt::format(
        "{}: plant abstraction of '{}' on {} ranks written to {}\n"
        "  states       {}\n  pairs        {}\n  transitions  {}\n  BDD nodes    {}\n"
        "  seconds      {:.3f} (rank 0's shard {:.3f}, the last shard in {:.3f}, merge {:.3f})\n",
        program, j["problem"].get<std::string>(), ranks, a.output, j["states"].dump(), j["pairs"].dump(),
        j["transitions"].dump(), j["bdd_nodes"].dump(), j["seconds_wall"].get<double>(), own_seconds,
        received_after.back(), j["seconds_merge"].get<double>());
  }
  return exit_ok;
}

int failure(const std::string& what, int code) {
  std::cerr << program << " abstract: " << what << '\n';
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int code = exit_ok;
  try {
    // Every rank parses the same command line: a usage error is every rank's, rank 0 says it.
    std::optional<Arguments> a;
    try {
      a = parse(argc, argv, rank);
    } catch (const po::error& e) {
      if (rank == 0) std::cerr << program << ": " << e.what() << "\nTry 'sense-engine-mpi --help'\n";
      code = exit_usage;
    }
    if (a) code = run(*a, rank, ranks);
  } catch (const sense::Error& e) {
    code = failure(e.what(),
                   e.category() == sense::ErrorCategory::usage          ? exit_usage
                       : e.category() == sense::ErrorCategory::internal ? exit_internal
                                                                        : exit_failed);
  } catch (const std::bad_alloc&) {
    code = failure("out of memory", exit_failed);
  } catch (const std::exception& e) {
    code = failure(std::string("internal error: ") + e.what(), exit_internal);
  }
  MPI_Finalize();
  // Every rank exits with rank 0's code (mpirun reports the first non-zero one).
  return rank == 0 ? code : (code == exit_usage ? exit_usage : exit_ok);
}
