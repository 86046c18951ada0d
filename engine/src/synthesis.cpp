#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/synthesis.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

namespace sense {
namespace {

using Clock = std::chrono::steady_clock;

// Times a solver and fills in the pre counters on the way out.
class Run {
 public:
  Run(const Game& game, SynthesisStatistics& s)
      : game_(game), s_(s), calls_(game.pre_calls()), pre_(game.pre_seconds()), start_(Clock::now()) {}
  ~Run() { finish(); }
  void finish() {
    if (done_) return;
    done_ = true;
    s_.seconds += std::chrono::duration<double>(Clock::now() - start_).count();
    s_.pre_calls += game_.pre_calls() - calls_;
    s_.pre_seconds += game_.pre_seconds() - pre_;
  }
  void track(const bdd& f) { s_.peak_nodes = std::max(s_.peak_nodes, static_cast<std::size_t>(bdd_nodecount(f))); }

 private:
  const Game& game_;
  SynthesisStatistics& s_;
  std::size_t calls_;
  double pre_;
  Clock::time_point start_;
  bool done_ = false;
};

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
  return {{"iterations", iterations}, {"inner_iterations", inner_iterations}, {"pre_calls", pre_calls},
          {"pre_seconds", pre_seconds}, {"seconds", seconds}, {"peak_nodes", peak_nodes}};
}

LayeredReach layered_reach(const Game& game, const bdd& base, const bdd& base_pairs, const bdd& within,
                           SynthesisStatistics& statistics, std::size_t max_layers) {
  Run run(game, statistics);
  LayeredReach out{base, base_pairs, 0};
  while (out.layers < max_layers) {
    const bdd fresh = within & !out.states;
    if (fresh == bddfalse) break;
    const bdd step = game.pre(out.states) & fresh;  // pairs of states not reached yet
    if (step == bddfalse) break;
    out.pairs |= step;
    out.states |= game.states_of(step);
    ++out.layers;
    run.track(out.pairs);
    if (log::level() >= log::Level::verbose) {
      log::detail(fmt::format("  layer {}: {} nodes (states), {} nodes (pairs), {} pre calls, {:.2f} s in pre", out.layers,
                              bdd_nodecount(out.states), bdd_nodecount(out.pairs), game.pre_calls(), game.pre_seconds()));
    }
  }
  return out;
}

SynthesisResult solve_safety(const Game& game, const bdd& allowed) {
  game.require_on_arena(allowed, "the allowed set");
  SynthesisResult r;
  Run run(game, r.statistics);
  bdd z = allowed & game.valid();
  bdd pairs;
  for (;;) {
    ++r.statistics.iterations;
    pairs = game.pre(z) & z;
    const bdd next = game.states_of(pairs);
    run.track(pairs);
    log::detail(fmt::format("safety: iteration {}, {} nodes", r.statistics.iterations, bdd_nodecount(next)));
    if (next == z) break;
    z = next;
  }
  r.winning = z;
  r.modes.push_back(static_mode(pairs));
  return on_full_state(game, r, run);
}

SynthesisResult solve_reach(const Game& game, const bdd& target, const bdd& allowed, std::size_t max_steps) {
  game.require_on_arena(target, "the target");
  game.require_on_arena(allowed, "the allowed set");
  SynthesisResult r;
  Run run(game, r.statistics);
  const bdd inside = allowed & game.valid();
  const bdd base = target & inside;
  // At the target the task is done: keep every action that stays in the model.
  const bdd base_pairs = game.pre(game.valid()) & base;
  SynthesisStatistics layers;
  const LayeredReach reach = layered_reach(game, base, base_pairs, inside, layers, max_steps);
  r.statistics.peak_nodes = layers.peak_nodes;
  r.statistics.iterations = reach.layers;
  log::detail(fmt::format("reach: {} layers", reach.layers));
  r.winning = reach.states;
  r.modes.push_back(static_mode(reach.pairs));
  return on_full_state(game, r, run);
}

SynthesisResult solve_persistence(const Game& game, const bdd& target, const bdd& allowed) {
  game.require_on_arena(target, "the target");
  game.require_on_arena(allowed, "the allowed set");
  SynthesisResult r;
  Run run(game, r.statistics);
  const bdd inside = allowed & game.valid();
  const bdd t = target & inside;
  bdd x = bddfalse, pairs = bddfalse;
  for (;;) {
    ++r.statistics.iterations;
    const bdd pre_x = game.pre(x);
    bdd y = inside, step;
    for (;;) {
      ++r.statistics.inner_iterations;
      step = ((game.pre(y) & t) | pre_x) & inside;
      const bdd next = game.states_of(step);
      run.track(step);
      if (next == y) break;
      y = next;
    }
    const bdd fresh = y & !x;
    log::detail(fmt::format("persistence: outer iteration {}, {} nodes", r.statistics.iterations, bdd_nodecount(y)));
    if (fresh == bddfalse) break;
    // States of this layer keep its pairs: T-states that stay in it, others that go down a layer.
    pairs |= step & fresh;
    x = y;
  }
  r.winning = x;
  r.modes.push_back(static_mode(pairs));
  return on_full_state(game, r, run);
}

SynthesisResult solve_recurrence(const Game& game, const std::vector<bdd>& targets, const std::vector<std::string>& names,
                                 const bdd& allowed) {
  if (targets.empty()) throw Error("recurrence needs at least one target");
  for (const bdd& t : targets) game.require_on_arena(t, "a target");
  game.require_on_arena(allowed, "the allowed set");
  SynthesisResult r;
  Run run(game, r.statistics);
  const std::size_t k_count = targets.size();
  bdd x = allowed & game.valid();
  std::vector<bdd> pairs(k_count), bases(k_count);
  for (;;) {
    ++r.statistics.iterations;
    const bdd pre_x = game.pre(x);
    bdd next = x;
    for (std::size_t k = 0; k < k_count && next != bddfalse; ++k) {
      // μY. X ∧ ((Tk ∧ pre(X)) ∨ pre(Y)), layer by layer: the pairs of the last
      // outer iteration are the controller of mode k.
      bases[k] = targets[k] & x;
      const bdd base_pairs = pre_x & bases[k];
      const bdd base = game.states_of(base_pairs);
      SynthesisStatistics inner;
      const LayeredReach reach = layered_reach(game, base, base_pairs, x, inner);
      r.statistics.inner_iterations += reach.layers + 1;
      r.statistics.peak_nodes = std::max(r.statistics.peak_nodes, inner.peak_nodes);
      pairs[k] = reach.pairs;
      next &= reach.states;
    }
    log::detail(fmt::format("recurrence: outer iteration {}, {} nodes", r.statistics.iterations, bdd_nodecount(next)));
    if (next == x) break;
    x = next;
  }
  r.winning = x;
  for (std::size_t k = 0; k < k_count; ++k) {
    // pairs[k] was computed inside the final X: restricted to it already.
    r.modes.push_back({names.at(k), pairs[k], targets[k] & x});
  }
  return on_full_state(game, r, run);
}

}  // namespace sense
