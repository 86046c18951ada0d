#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/progress.hpp>
#include <sense/synthesis.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <optional>

namespace sense {
namespace {

using Clock = std::chrono::steady_clock;

// Times a solver and fills in the pre counters on the way out. The outermost solver of a
// synthesis owns its progress line (a reach inside a recurrence reports to the recurrence's).
class Run {
 public:
  Run(const Game& game, SynthesisStatistics& s, const char* what)
      : game_(game), s_(s), calls_(game.pre_calls()), pre_(game.pre_seconds()), start_(Clock::now()) {
    if (!outermost_) {
      outermost_ = this;
      stage_.emplace(fmt::format("synthesis ({})", what));
    }
  }
  ~Run() { finish(); }
  Run(const Run&) = delete;
  Run& operator=(const Run&) = delete;
  void finish() {
    if (done_) return;
    done_ = true;
    s_.seconds += std::chrono::duration<double>(Clock::now() - start_).count();
    s_.pre_calls += game_.pre_calls() - calls_;
    s_.pre_seconds += game_.pre_seconds() - pre_;
    if (outermost_ == this) {
      stage_.reset();
      outermost_ = nullptr;
    }
  }
  Clock::time_point started() const { return start_; }
  // Once per iteration of every fixed point: the peak size, and the progress line.
  void track(const bdd& f) {
    const auto nodes = static_cast<std::size_t>(bdd_nodecount(f));
    s_.peak_nodes = std::max(s_.peak_nodes, nodes);
    Run& top = outermost_ ? *outermost_ : *this;
    ++top.tracked_;
    if (top.stage_ && top.stage_->due())
      top.stage_->update(top.tracked_,
                         fmt::format("{} iteration{}, {} nodes in the current set", top.tracked_,
                                     top.tracked_ == 1 ? "" : "s", nodes));
  }

 private:
  static thread_local Run* outermost_;
  const Game& game_;
  SynthesisStatistics& s_;
  std::size_t calls_;
  double pre_;
  Clock::time_point start_;
  std::uint64_t tracked_ = 0;
  std::optional<ProgressStage> stage_;
  bool done_ = false;
};
thread_local Run* Run::outermost_ = nullptr;

// The union of disjoint layers, as a balanced tree of disjunctions: each
// operand takes part in log(n) disjunctions instead of n.
bdd disjoin(std::vector<bdd> parts) {
  if (parts.empty()) return bddfalse;
  while (parts.size() > 1) {
    std::vector<bdd> next;
    for (std::size_t i = 0; i + 1 < parts.size(); i += 2) next.push_back(parts[i] | parts[i + 1]);
    if (parts.size() % 2) next.push_back(parts.back());
    parts = std::move(next);
  }
  return parts[0];
}

ControllerMode static_mode(bdd pairs) { return {"", std::move(pairs), bddfalse}; }

// Results over the model's full state (the game may iterate on a reduced arena).
SynthesisResult on_full_state(const Game& game, SynthesisResult& r, Run& run) {
  // Only the domain gets C: pairs and advance sets mean something on the domain
  // only (controller.hpp), and without C they stay as small as the game's.
  r.winning = game.expand(r.winning);
  run.finish();
  return r;
}

}  // namespace

nlohmann::json SynthesisStatistics::to_json() const {
  return {{"iterations", iterations}, {"inner_iterations", inner_iterations},
          {"pre_calls", pre_calls},   {"pre_seconds", pre_seconds},
          {"seconds", seconds},       {"peak_nodes", peak_nodes}};
}

LayeredReach layered_reach(const Game& game, const bdd& base, const bdd& base_pairs, const bdd& within,
                           SynthesisStatistics& statistics, std::size_t max_layers) {
  Run run(game, statistics, "reach");
  LayeredReach out{base, base_pairs, 0};
  while (out.layers < max_layers) {
    const bdd fresh = within & !out.states;
    if (fresh == bddfalse) break;
    const bdd step = game.pre_within(out.states, fresh);  // pairs of states not reached yet
    if (step == bddfalse) break;
    out.pairs |= step;
    out.states |= game.states_of(step);
    ++out.layers;
    run.track(out.states);
    if (log::level() >= log::Level::verbose) {
      log::detail(fmt::format("  layer {}: {} nodes (states), {} nodes (pairs), {} pre calls, {:.2f} s in pre",
                              out.layers, bdd_nodecount(out.states), bdd_nodecount(out.pairs), game.pre_calls(),
                              game.pre_seconds()));
    }
  }
  return out;
}

SynthesisResult solve_safety(const Game& game, const bdd& allowed_given) {
  const bdd allowed = game.on_arena(allowed_given, "the allowed set");
  SynthesisResult r;
  Run run(game, r.statistics, "safety");
  bdd z = allowed & game.valid();
  for (;;) {
    ++r.statistics.iterations;
    const bdd next = z & game.pre_states(z);  // states only; the pairs once at the end
    run.track(next);
    log::detail(fmt::format("safety: iteration {}, {} nodes", r.statistics.iterations, bdd_nodecount(next)));
    if (next == z) break;
    z = next;
  }
  const bdd pairs = game.pre(z) & z;
  run.track(pairs);
  r.winning = z;
  r.modes.push_back(static_mode(pairs));
  return on_full_state(game, r, run);
}

SynthesisResult solve_reach(const Game& game, const bdd& target_given, const bdd& allowed_given,
                            std::size_t max_steps) {
  const bdd target = game.on_arena(target_given, "the target");
  const bdd allowed = game.on_arena(allowed_given, "the allowed set");
  SynthesisResult r;
  Run run(game, r.statistics, "reach");
  const bdd inside = allowed & game.valid();
  const bdd base = target & inside;
  // At the target the task is done: keep every action that stays in the model.
  const bdd base_pairs = game.pre_within(game.valid(), base);
  SynthesisStatistics layers;
  const LayeredReach reach = layered_reach(game, base, base_pairs, inside, layers, max_steps);
  r.statistics.peak_nodes = layers.peak_nodes;
  r.statistics.iterations = reach.layers;
  log::detail(fmt::format("reach: {} layers", reach.layers));
  r.winning = reach.states;
  r.modes.push_back(static_mode(reach.pairs));
  return on_full_state(game, r, run);
}

SynthesisResult solve_persistence(const Game& game, const bdd& target_given, const bdd& allowed_given) {
  const bdd target = game.on_arena(target_given, "the target");
  const bdd allowed = game.on_arena(allowed_given, "the allowed set");
  SynthesisResult r;
  Run run(game, r.statistics, "persistence");
  const bdd inside = allowed & game.valid();
  const bdd t = target & inside;
  bdd x = bddfalse, pairs = bddfalse;
  for (;;) {
    ++r.statistics.iterations;
    const bdd down = game.pre_states(x);  // states with an action into the lower layers
    bdd y = inside;
    for (;;) {
      ++r.statistics.inner_iterations;
      const bdd next = inside & ((t & game.pre_states(y)) | down);
      run.track(next);
      if (next == y) break;
      y = next;
    }
    const bdd fresh = y & !x;
    log::detail(fmt::format("persistence: outer iteration {}, {} nodes", r.statistics.iterations, bdd_nodecount(y)));
    if (fresh == bddfalse) break;
    // States of this layer keep its pairs: target states that stay in it, others that go down a layer.
    pairs |= ((game.pre(y) & t) | game.pre(x)) & fresh;
    run.track(pairs);
    x = y;
  }
  r.winning = x;
  r.modes.push_back(static_mode(pairs));
  return on_full_state(game, r, run);
}

SynthesisResult solve_recurrence(const Game& game, const std::vector<bdd>& targets_given,
                                 const std::vector<std::string>& names, const bdd& allowed_given) {
  if (targets_given.empty()) throw Error("recurrence needs at least one target");
  std::vector<bdd> targets;
  for (const bdd& t : targets_given) targets.push_back(game.on_arena(t, "a target"));
  const bdd allowed = game.on_arena(allowed_given, "the allowed set");
  SynthesisResult r;
  Run run(game, r.statistics, "recurrence");
  const std::size_t k_count = targets.size();
  bdd x = allowed & game.valid();
  // rings[k]: the attractor of mode k layer by layer (cumulative), of the last outer iteration.
  std::vector<std::vector<bdd>> rings(k_count);
  for (;;) {
    ++r.statistics.iterations;
    const bdd stay = game.pre_states_within(x, x);
    bdd next = x;
    for (std::size_t k = 0; k < k_count; ++k) {
      // μY. X ∧ ((Tk ∧ pre(X)) ∨ pre(Y)), on states only; the pairs once X is final.
      rings[k].assign(1, targets[k] & stay);
      for (;;) {
        const bdd& reached = rings[k].back();
        const bdd fresh = x & !reached;
        if (fresh == bddfalse) break;
        const bdd added = game.pre_states_within(reached, fresh);
        if (added == bddfalse) break;
        rings[k].push_back(reached | added);
        run.track(rings[k].back());
      }
      r.statistics.inner_iterations += rings[k].size();
      next &= rings[k].back();
      if (next == bddfalse) break;
    }
    log::detail(fmt::format("recurrence: outer iteration {}, {} nodes, {:.2f} s, {:.2f} s in pre",
                            r.statistics.iterations, bdd_nodecount(next),
                            std::chrono::duration<double>(Clock::now() - run.started()).count(), game.pre_seconds()));
    if (next == x) break;
    x = next;
  }
  r.winning = x;
  if (x != bddfalse) {
    // Mode k: at Tk the pairs that stay in X; elsewhere the pairs of the ring that first reached the state.
    for (std::size_t k = 0; k < k_count; ++k) {
      std::vector<bdd> layers{game.pre_within(x, rings[k][0])};
      for (std::size_t i = 0; i + 1 < rings[k].size(); ++i) {
        layers.push_back(game.pre_within(rings[k][i], rings[k][i + 1] & !rings[k][i]));
      }
      const bdd pairs = disjoin(std::move(layers));
      run.track(pairs);
      r.modes.push_back({names.at(k), pairs, targets[k] & x});
      log::detail(fmt::format("recurrence: mode {} extracted, {} nodes, {:.2f} s, {:.2f} s in pre", k,
                              bdd_nodecount(pairs), std::chrono::duration<double>(Clock::now() - run.started()).count(),
                              game.pre_seconds()));
    }
  } else {
    for (std::size_t k = 0; k < k_count; ++k) r.modes.push_back({names.at(k), bddfalse, bddfalse});
  }
  return on_full_state(game, r, run);
}

Controller controller_of(const NcsModel& model, const SynthesisResult& result, std::string spec,
                         Acceptance acceptance) {
  Controller c;
  c.layout = model.layout;
  c.state = model.state_space();
  c.input = model.input;
  c.modes = result.modes;
  c.domain = result.winning;
  c.spec = std::move(spec);
  c.acceptance = std::move(acceptance);
  c.ncs = model;  // the structure part
  return c;
}

}  // namespace sense
