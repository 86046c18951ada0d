#pragma once
// The simulate stage (sense-engine simulate, the Python module's simulate): a
// controller file's closed loop set up as the CLI documents it (docs/cli.md,
// docs/simulation.md) and run a number of seeded times. The model, the problem
// file with the plant's ODE, the initial state and input, the network's bounds
// and the run lengths default to what the files record; the result is the runs
// and the summary object of `simulate --json`, with no file written.
#include <sense/artifact_files.hpp>
#include <sense/controller.hpp>
#include <sense/export.hpp>
#include <sense/plugin/plant.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>
#include <sense/simulation.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sense {

struct SimulateStage {
  std::string controller_file;
  std::optional<std::string> model_file;  // default: the NCS model the controller names
  std::optional<std::string> problem_file;  // default: the one plant_file names, else the controller's
  std::optional<std::string> plant_file;
  std::optional<std::vector<double>> initial;  // x0; default: the controller's, else the problem's
  std::optional<std::size_t> steps;  // per run (with until_visits: at most)
  std::optional<std::size_t> until_visits;
  std::size_t runs = 1;
  std::uint64_t seed = 1;  // run r uses seed + r
  std::string delays = "uniform";  // max | uniform | trace
  std::optional<std::string> trace_file;  // delays = trace
  double sensor_dropout = 0, actuator_dropout = 0;
  // The most consecutive lost (sensor, actuator) packets; absent: what the model covers; -1: no limit.
  std::optional<std::pair<int, int>> loss_bound;
  std::string policy = "random";  // determinisation_policy_from
  std::optional<int> substeps;  // RK4 steps per period of the simulated plant
  std::optional<std::string> disturbance;  // none | uniform | extreme (default: uniform when the problem bounds one)
  std::optional<std::vector<double>> disturbance_bound;
  bool force = false;  // simulate from an initial state outside the domain
  std::size_t kept_runs = 20;  // runs that keep their steps (the first violating one keeps them too)
  // Called once everything is set up and checked, before the first run (e.g. to create an output folder).
  std::function<void(const Controller&)> before_runs;
  std::function<void(std::size_t done)> after_run;  // progress
};

// The closed loop of a stage, set up and checked (everything run_simulate does before the
// runs): what RemoteSession steps and run_simulate runs.
struct SENSE_API PreparedLoop {
  PreparedLoop();
  ~PreparedLoop();
  PreparedLoop(const PreparedLoop&) = delete;
  PreparedLoop& operator=(const PreparedLoop&) = delete;

  NcsFile model;
  Controller controller;  // on the model's layout
  Problem problem;  // the plant's ODE
  std::shared_ptr<Plant> plant;
  PlantEvaluatorPtr evaluator;
  std::unique_ptr<ClosedLoop> loop;
  std::vector<double> initial;  // x0
  std::vector<double> initial_input;  // u0
};

// The stage's files read and checked and the closed loop built (the runs' options are not).
SENSE_API std::unique_ptr<PreparedLoop> prepare_closed_loop(const SimulateStage& stage, const PluginRegistry& registry);

// The runs' options of a stage (x0, lengths, policy, disturbance) for its prepared loop: what
// run_simulate runs with, and what any other driver of the closed loop (sense-ns3) should use.
SENSE_API SimulationOptions simulation_options(const SimulateStage& stage, const PreparedLoop& loop);

// What the runs did, as every summary of closed-loop runs reports it: runs, steps (with the
// shortest and longest run), violations, visits per target (fewest and most), the smallest
// obstacle distance, reconstruction mismatches, lost packets, the first violation, and the
// options' initial state and disturbance.
SENSE_API nlohmann::json runs_summary(const std::vector<SimulationRun>& runs,
                                      const std::vector<std::string>& target_names, const SimulationOptions& options);

struct SimulationBatch {
  Controller controller;  // on the model's layout
  std::vector<double> initial;
  SimulationOptions options;
  std::vector<SimulationRun> runs;
  std::optional<std::size_t> first_violation;
  std::vector<std::string> target_names;
  nlohmann::json summary;  // simulate --json, but for the files the CLI writes
};

// Throws sense::Error for a bad file or option (usage where the option itself is wrong).
SENSE_API SimulationBatch run_simulate(const SimulateStage& stage, const PluginRegistry& registry);

}  // namespace sense
