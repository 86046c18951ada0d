#pragma once
// Closed-loop simulation (DESIGN.md 7): the concrete plant sampled every tau
// under a held input, the delaying network (network.hpp), and the remote
// controller, with the specification checked along the run. Everything about
// the network and the controller comes from the model's execution semantics
// (ncs_structure.hpp); a model that declares none is refused.
//
// The network (docs/simulation.md): each step the sensor sends the plant state
// and the controller its action; a packet is delayed within the model's bounds
// (sensor: up to sc_max-1 periods, at least sc_min-1 when the controller uses
// the freshest measurement; actuator: applied at a sampling instant ca_min..
// ca_max periods after it was sent, the newest arrived one) or lost, at most as
// many in a row as the model covers unless the options say otherwise; the
// actuator holds its input when no new action arrives, and applies u0 until the
// first is due.
//
// The controller knows only what it received and sent. Its state is the set
// of NCS states consistent with that (its belief): the model's initial states
// met with the first observation, then each step the model's successors under
// the action it sent, met with what it observes (the slots the semantics
// names: a measurement, the actions it sent, acknowledgements). It acts only
// where every consistent state is in the domain, advances a dynamic
// controller's mode only where every one advances, and picks, by the policy,
// an action admissible in all of them; with none, the run fails (the
// controller needs state it cannot observe). For a deterministic abstraction
// and constant delays the belief is one state, the model's own reconstruction.
// A measurement the model cannot explain (the plant left the abstraction, or
// the network broke the model's bounds) is counted as a mismatch and the
// belief starts again from the valid states consistent with it.
#include <sense/controller.hpp>
#include <sense/export.hpp>
#include <sense/ncs_model.hpp>
#include <sense/network.hpp>
#include <sense/ncs_structure.hpp>
#include <sense/plugin/plant.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace sense {

struct SimulationStep {
  std::size_t step = 0;
  double time = 0;
  std::vector<double> state;  // the true plant state at the sampling instant
  std::optional<std::size_t> measurement_step;  // when the newest measurement the controller used was taken
  std::vector<double> measurement;  // its values (empty: none)
  Element ncs_state;  // one NCS state consistent with what the controller has seen
  std::size_t consistent_states = 0;  // how many are (0: none, the belief was given up)
  std::size_t mode = 0;  // the acting mode (after advancing)
  std::optional<Element> action;  // issued (input-grid indices); none when nothing is admissible
  std::vector<double> applied;  // the input the actuator applies from this instant (user units)
  std::optional<double> sensor_delay, actuator_delay;  // of the packets sent at this step (none: lost)
};

struct SimulationViolation {
  std::size_t step = 0;
  std::string what;
};

struct SimulationRun {
  std::vector<SimulationStep> steps;  // with SimulationOptions::keep_steps
  std::size_t length = 0;  // steps taken (the last state is step `length`)
  std::vector<std::size_t> visits;  // per target of the specification (entries into it)
  std::optional<double> min_obstacle_distance;  // Euclidean, from the true states to obstacle cells
  std::optional<SimulationViolation> violation;
  std::size_t mismatches = 0;  // observations the model could not explain
  std::size_t lost_sensor = 0, lost_actuator = 0;
};

// How simulate draws the plant's additive disturbance w (|w_i| <= bound_i), held
// over each sampling period: not at all, uniformly in the box, or at a random corner.
enum class DisturbanceMode { none, uniform, extreme };

struct SimulationOptions {
  std::vector<double> initial;  // x0, user units
  DisturbanceMode disturbance = DisturbanceMode::none;
  std::vector<double> disturbance_bound;  // per state axis
  std::size_t max_steps = 1000;
  std::size_t until_visits = 0;  // > 0: stop once every target has this many visits
  DeterminizationPolicy policy = DeterminizationPolicy::first;
  bool keep_steps = true;  // record every step (else only the summary)
};

// The disturbance w of one period for a plant with `dimension` state axes: uniform in
// [-bound, bound] per axis, or one of the box's corners (zeros when the options draw none).
SENSE_API std::vector<double> draw_disturbance(const SimulationOptions& options, std::size_t dimension,
                                               std::mt19937_64& rng);

namespace detail {
class RemoteCore;
}

// What the closed loop is made of: the controller (on the model's layout, see
// rebase), its NCS model (the controller's belief follows its images) and the
// concrete plant.
class SENSE_API ClosedLoop {
 public:
  // Throws sense::Error when the model declares no execution semantics, or the
  // controller is not on its layout.
  ClosedLoop(const Controller& controller, const NcsModel& model, PlantEvaluator& plant,
             std::vector<double> initial_input);
  ~ClosedLoop();
  ClosedLoop(const ClosedLoop&) = delete;
  ClosedLoop& operator=(const ClosedLoop&) = delete;

  const ExecutionSemantics& semantics() const noexcept;

  // The model's initial NCS states for x0 (its cell): for the prolonged family
  // the one state (x0, q, ..., q, u0, ..., u0, maximal delays).
  std::vector<Element> initial_states(const std::vector<double>& x0) const;
  Element initial_state(const std::vector<double>& x0) const;  // the first of them
  bool in_domain(const Element& state) const;

  // One run; `seed` drives the random choice among admissible actions.
  SimulationRun run(const SimulationOptions& options, Network& network, std::uint64_t seed);

  const std::vector<std::string>& target_names() const noexcept { return target_names_; }

  struct Impl;  // the engine's (simulation.cpp)

 private:
  friend class RemoteSession;
  friend class RunMonitor;
  const Controller& controller_;
  std::vector<std::string> target_names_;
  std::unique_ptr<Impl> impl_;
};

// The specification checked along a run on the true plant states, as simulate
// checks it: obstacles and avoid sets never entered, the safe set kept, the
// plant on the grid, entries into each target counted; at the end the
// liveness a finite run can show (reach: a visit; recurrence: `until_visits`
// visits of every target; persistence: inside at the end; parity: the greatest
// priority of the run's second half even). Anything that runs
// the closed loop (simulate, the ns-3 co-simulation) reports through it.
class SENSE_API RunMonitor {
 public:
  explicit RunMonitor(const ClosedLoop& loop);

  void observe(std::size_t step, const std::vector<double>& state);  // the state at a sampling instant
  void violate(std::size_t step, std::string what);  // the first one counts
  // Every target has at least `visits` entries (false when there are no targets).
  bool visited(std::size_t visits) const;
  // The liveness check at the end of a run whose last state is step `last`.
  void finish(std::size_t last, std::size_t until_visits);

  const std::vector<std::size_t>& visits() const noexcept { return visits_; }
  const std::optional<double>& min_obstacle_distance() const noexcept { return min_distance_; }
  const std::optional<SimulationViolation>& violation() const noexcept { return violation_; }

 private:
  ClosedLoop::Impl* s_;
  const Controller* controller_;
  std::vector<std::size_t> visits_;
  std::vector<std::size_t> last_in_;  // per target: the last step inside it (SIZE_MAX: never)
  std::size_t memory_ = 0;  // the specification automaton's state on the true run (if any)
  std::vector<bool> was_in_;
  std::optional<double> min_distance_;
  std::optional<SimulationViolation> violation_;
};

// A measurement packet as the remote controller receives it.
struct ReceivedMeasurement {
  std::size_t taken_at = 0;  // its time stamp: the sampling instant the state was measured at
  std::vector<double> state;  // the plant state, user units
  // With acknowledgements (ExecutionSemantics::acknowledgements): the input the actuator applied
  // over the period before the measurement.
  std::optional<std::vector<double>> applied_before;
};

struct RemoteDecision {
  std::optional<Element> action;  // input-grid indices; none: nothing is admissible (why)
  std::vector<Element> admissible;  // in every NCS state consistent with what it has seen
  std::size_t mode = 0;  // the acting mode
  std::size_t consistent_states = 0;
  Element ncs_state;  // one of them
  bool contradicted = false;  // what it received contradicted the model: the belief started afresh
  std::string why;  // when there is no action
  std::optional<std::size_t> measurement_step;  // when the newest measurement it used was taken
  std::vector<double> measurement;  // its values (empty: none yet)
};

// The remote controller step by step, as a deployment runs it (the step function codegen
// emits; simulate runs the same logic): it knows x0 and u0, what it received and what it sent.
// step() is called once per sampling instant with the packets that arrived since the last one;
// the action it returns is the one sent. After a step without an action the controller has
// lost: a further step is refused (sense::Error).
class SENSE_API RemoteSession {
 public:
  RemoteSession(const ClosedLoop& loop, const std::vector<double>& x0,
                DeterminizationPolicy policy = DeterminizationPolicy::first, std::uint64_t seed = 0);
  ~RemoteSession();
  RemoteSession(RemoteSession&&) noexcept;
  RemoteSession& operator=(RemoteSession&&) noexcept;

  RemoteDecision step(const std::vector<ReceivedMeasurement>& arrived);
  std::size_t steps() const noexcept { return steps_; }  // sampling instants so far

 private:
  const ClosedLoop* loop_ = nullptr;
  std::unique_ptr<detail::RemoteCore> core_;
  std::size_t steps_ = 0;
  bool stuck_ = false;
};

}  // namespace sense
