#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/progress.hpp>
#include <sense/synthesis.hpp>

#include "detail/explicit_arena.hpp"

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
    progress(fmt::format("{} nodes in the current set", nodes));
  }
  // The same for an iterate of the explicit engine (no BDD: its size in states).
  void track_states(std::uint64_t states) { progress(fmt::format("{} states in the current set", states)); }

 private:
  void progress(const std::string& size) {
    Run& top = outermost_ ? *outermost_ : *this;
    ++top.tracked_;
    if (top.stage_ && top.stage_->due())
      top.stage_->update(top.tracked_,
                         fmt::format("{} iteration{}, {}", top.tracked_, top.tracked_ == 1 ? "" : "s", size));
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

using Bits = detail::ExplicitArena::Bits;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// pre_states on the explicit arena, counted with the game's pre calls.
Bits explicit_pre(const Game& game, const detail::ExplicitArena& arena, const Bits& z, const Bits* care) {
  const auto start = Clock::now();
  Bits out = arena.pre_states(z, care);
  game.count_explicit_pre(since(start));
  return out;
}

// Keeps in care only the states with a successor where `changed` has states (the frontier:
// for a set that grew or shrank by `changed`, the only states whose pre can differ), when the
// arena indexes predecessors and the frontier is small enough to pay off.
void within_frontier(const detail::ExplicitArena& arena, const std::optional<Bits>& changed, Bits& care) {
  if (!changed) return;
  if (const std::optional<Bits> around = arena.predecessors_of(*changed)) {
    for (std::size_t w = 0; w < care.size(); ++w) care[w] &= (*around)[w];
  }
}

// Results over the model's full state (the game may iterate on a reduced arena).
SynthesisResult on_full_state(const Game& game, SynthesisResult& r, Run& run) {
  // Only the domain gets C: pairs and advance sets mean something on the domain
  // only (controller.hpp), and without C they stay as small as the game's.
  r.winning = game.expand(r.winning);
  run.finish();
  return r;
}

// The outer iterations of a recurrence on the arena, from x (an iterate of the BDD loop, or
// the allowed states): the same fixed point, sets as bits. The winning states X and pre(X) ∧ X.
struct ArenaRecurrence {
  Bits x, stay;
};
ArenaRecurrence arena_recurrence(const Game& game, const detail::ExplicitArena& arena, const std::vector<bdd>& targets,
                                 const bdd& x_given, SynthesisStatistics& statistics, Run& run) {
  Bits x = arena.from_bdd(x_given);
  std::vector<Bits> targets_bits;
  for (const bdd& t : targets) targets_bits.push_back(arena.from_bdd(t));
  for (;;) {
    ++statistics.iterations;
    Bits stay = explicit_pre(game, arena, x, &x);
    Bits next = x;
    for (const Bits& target : targets_bits) {
      Bits reached(x.size()), fresh(x.size());
      for (std::size_t w = 0; w < x.size(); ++w) reached[w] = target[w] & stay[w];
      std::size_t rings = 1;
      std::optional<Bits> added;  // the last ring's new states
      for (;;) {
        for (std::size_t w = 0; w < x.size(); ++w) fresh[w] = x[w] & ~reached[w];
        if (detail::none_of(fresh)) break;
        within_frontier(arena, added, fresh);
        added = explicit_pre(game, arena, reached, &fresh);
        if (detail::none_of(*added)) break;
        for (std::size_t w = 0; w < x.size(); ++w) reached[w] |= (*added)[w];
        ++rings;
        run.track_states(detail::count_of(reached));
      }
      statistics.inner_iterations += rings;
      for (std::size_t w = 0; w < x.size(); ++w) next[w] &= reached[w];
      if (detail::none_of(next)) break;
    }
    log::detail(fmt::format("recurrence: outer iteration {} on the explicit arena, {} states, {:.2f} s",
                            statistics.iterations, detail::count_of(next), since(run.started())));
    if (next == x) return {std::move(x), std::move(stay)};
    x = std::move(next);
  }
}

// The layers of an attractor on the arena: the states of `inside` with an action into `reached`,
// then into that, at most `max_layers` layers (counted in `layers`), each layer's pairs (pre of
// what was reached before it, on the layer) added to `pairs`. Returns what is reached. The
// pairs are made in one construction from the order in which states were reached when the
// arena can make them; else each layer's from one BDD pre restricted to exactly that layer
// (the same pairs as pre_within(states, fresh): its states are the layer).
Bits arena_attractor(const Game& game, const detail::ExplicitArena& arena, Bits reached_given, const Bits& inside,
                     std::size_t max_layers, bdd& pairs, std::size_t& layers_done, Run& run) {
  using Ranks = detail::ExplicitArena::Ranks;
  Bits reached = std::move(reached_given);
  // Two bytes a state; beyond 2 GiB of them, the layers' pairs on BDDs instead.
  const bool ranked = arena.pairs_in_chunks() && arena.states() <= (std::uint64_t{1} << 30);
  std::optional<Ranks> ranks;
  std::uint16_t next_rank = 2;
  auto restart_ranks = [&] {
    if (!ranks)
      ranks = arena.no_ranks();
    else
      std::fill(ranks->begin(), ranks->end(), 0);
    arena.set_ranks(*ranks, reached, 1);
    next_rank = 2;
  };
  auto flush = [&] {
    if (next_rank > 2) pairs |= *arena.attractor_pairs(*ranks);
  };
  if (ranked) restart_ranks();
  std::optional<Bits> last;  // the last layer
  Bits fresh(inside.size());
  for (std::size_t done = 0; done < max_layers; ++done) {
    for (std::size_t w = 0; w < fresh.size(); ++w) fresh[w] = inside[w] & ~reached[w];
    if (detail::none_of(fresh)) break;
    within_frontier(arena, last, fresh);
    Bits layer = explicit_pre(game, arena, reached, &fresh);
    if (detail::none_of(layer)) break;
    ++layers_done;
    if (!ranked) {
      pairs |= game.pre_within(arena.to_bdd(reached), arena.to_bdd(layer));
    } else {
      if (next_rank == detail::ExplicitArena::max_rank) {
        flush();
        restart_ranks();
      }
      arena.set_ranks(*ranks, layer, next_rank++);
    }
    for (std::size_t w = 0; w < reached.size(); ++w) reached[w] |= layer[w];
    last = std::move(layer);
    const std::uint64_t reached_states = detail::count_of(reached);
    run.track_states(reached_states);
    log::detail(fmt::format("  layer {}: {} states reached, {} pre calls, {:.2f} s in pre", layers_done, reached_states,
                            game.pre_calls(), game.pre_seconds()));
  }
  log::detail(fmt::format("reach: {} layers on the explicit arena", layers_done));
  if (ranked) flush();
  return reached;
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
  // On BDDs until a layer shows that the arena pays off (at once when it is asked for).
  const detail::ExplicitArena* arena = game.arena_in_use();
  bdd last = bddfalse;  // the last layer's states (false: none yet)
  while (!arena && out.layers < max_layers) {
    const bdd fresh = within & !out.states;
    if (fresh == bddfalse) return out;
    if ((arena = game.arena_pays_off_by_probe(out.states, fresh))) break;
    const double spent = game.pre_seconds();
    const bdd step = game.pre_within_grown(out.states, fresh, last, out.layers);  // pairs of states not reached yet
    if (step == bddfalse) return out;
    out.pairs |= step;
    last = game.states_of(step);
    out.states |= last;
    ++out.layers;
    run.track(out.states);
    if (log::level() >= log::Level::verbose) {
      log::detail(fmt::format("  layer {}: {} nodes (states), {} nodes (pairs), {} pre calls, {:.2f} s in pre",
                              out.layers, bdd_nodecount(out.states), bdd_nodecount(out.pairs), game.pre_calls(),
                              game.pre_seconds()));
    }
    arena = game.arena_pays_off(game.pre_seconds() - spent);
  }
  if (arena) {
    out.states |= arena->to_bdd(arena_attractor(game, *arena, arena->from_bdd(out.states), arena->from_bdd(within),
                                                max_layers - out.layers, out.pairs, out.layers, run));
    run.track(out.pairs);
    log::detail(fmt::format("reach: pairs and states as BDDs, {:.2f} s", since(run.started())));
  }
  return out;
}

SynthesisResult solve_safety(const Game& game, const bdd& allowed_given) {
  const bdd allowed = game.on_arena(allowed_given, "the allowed set");
  SynthesisResult r;
  Run run(game, r.statistics, "safety");
  bdd z = allowed & game.valid();
  std::optional<Bits> fixed_point;  // z on the explicit arena
  // On BDDs until an iteration shows that the arena pays off (at once when it is asked for).
  const detail::ExplicitArena* arena = game.arena_in_use();
  bool done = false;
  while (!arena && !(arena = game.arena_pays_off_by_probe(z, z))) {
    ++r.statistics.iterations;
    const double spent = game.pre_seconds();
    const bdd next = z & game.pre_states(z);  // states only; the pairs once at the end
    run.track(next);
    log::detail(fmt::format("safety: iteration {}, {} nodes, {:.2f} s", r.statistics.iterations, bdd_nodecount(next),
                            since(run.started())));
    done = next == z;
    z = next;
    if (done) break;
    arena = game.arena_pays_off(game.pre_seconds() - spent);
  }
  if (!done) {
    Bits zb = arena->from_bdd(z);
    std::optional<Bits> removed;  // by the last iteration on the arena
    for (;;) {
      ++r.statistics.iterations;
      // z ∧ pre(z): recomputed on the frontier of what the last iteration removed; the other
      // states of z were in pre of the last z and their successors' words have not changed.
      Bits care = zb;
      within_frontier(*arena, removed, care);
      Bits next = explicit_pre(game, *arena, zb, &care);
      for (std::size_t w = 0; w < next.size(); ++w) next[w] |= zb[w] & ~care[w];
      const std::uint64_t states = detail::count_of(next);
      run.track_states(states);
      log::detail(fmt::format("safety: iteration {}, {} states", r.statistics.iterations, states));
      if (next == zb) break;
      removed = Bits(zb.size());
      for (std::size_t w = 0; w < zb.size(); ++w) (*removed)[w] = zb[w] & ~next[w];
      zb = std::move(next);
    }
    z = arena->to_bdd(zb);
    fixed_point = std::move(zb);
    run.track(z);
    log::detail(fmt::format("safety: fixed point on the explicit arena, {:.2f} s", since(run.started())));
  }
  bdd pairs;
  std::optional<bdd> made;
  if (fixed_point) {
    const Bits* one[] = {&*fixed_point};
    const auto start = Clock::now();
    made = game.explicit_arena()->pairs(one, one);
    if (made) game.count_explicit_pre(since(start));  // as the BDD engine's pre(z) ∧ z
  }
  pairs = made ? *made : game.pre(z) & z;
  run.track(pairs);
  log::detail(fmt::format("safety: pairs extracted, {:.2f} s", since(run.started())));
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
  // On BDDs until an outer iteration shows that the arena pays off (at once when it is asked for).
  const detail::ExplicitArena* arena = game.arena_in_use();
  bool done = false;
  while (!arena && !(arena = game.arena_pays_off_by_probe(inside, inside))) {
    ++r.statistics.iterations;
    const double spent = game.pre_seconds();
    const std::size_t calls = game.pre_calls();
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
    if (fresh == bddfalse) {
      done = true;
      break;
    }
    // States of this layer keep its pairs: target states that stay in it, others that go down a layer.
    pairs |= ((game.pre(y) & t) | game.pre(x)) & fresh;
    run.track(pairs);
    // Every state that can force its way into y wins too: its attractor, layer by layer with
    // the pairs of reach, is the next x (one outer iteration per layer otherwise: 546 on the
    // DC-DC band, each a whole inner fixed point).
    SynthesisStatistics attraction;
    const LayeredReach attractor = layered_reach(game, y, bddfalse, inside, attraction);
    r.statistics.inner_iterations += attractor.layers;
    r.statistics.peak_nodes = std::max(r.statistics.peak_nodes, attraction.peak_nodes);
    pairs |= attractor.pairs;
    x = attractor.states;
    arena = game.arena_in_use();  // the attractor may have moved to it
    if (!arena)
      arena = game.arena_pays_off((game.pre_seconds() - spent) / static_cast<double>(game.pre_calls() - calls));
  }
  if (!done) {
    // The same outer iterations on the arena. A layer's pairs: pre(y) on its target states
    // (pre(x) ⊆ pre(y)), pre(x) on the others; made together for as many layers as 2 GiB
    // hold, else layer by layer on BDDs.
    const Bits in = arena->from_bdd(inside), tb = arena->from_bdd(t);
    std::vector<Bits> zs{arena->from_bdd(x)}, layers;
    std::vector<std::size_t> z_of;  // layers[i]'s predecessor set, an index into zs
    const std::uint64_t keep_limit = std::uint64_t{2} << 30;
    const bool in_chunks = arena->pairs_in_chunks();
    std::size_t attractor_layers = 0;
    auto flush = [&] {
      if (layers.empty()) return;
      std::vector<const Bits*> z, l;
      for (std::size_t i = 0; i < layers.size(); ++i) {
        z.push_back(&zs[z_of[i]]);
        l.push_back(&layers[i]);
      }
      pairs |= *arena->pairs(z, l);
      zs.erase(zs.begin(), zs.end() - 1);
      layers.clear();
      z_of.clear();
    };
    for (;;) {
      ++r.statistics.iterations;
      const Bits& xb = zs.back();
      const Bits down = explicit_pre(game, *arena, xb, &in);
      Bits y = in;
      std::optional<Bits> removed;  // by the last inner iteration
      for (;;) {
        ++r.statistics.inner_iterations;
        // (T ∧ pre(y)) ∨ down, pre recomputed on the frontier of what the last iteration removed.
        Bits care = tb;
        within_frontier(*arena, removed, care);
        Bits next = explicit_pre(game, *arena, y, &care);
        for (std::size_t w = 0; w < next.size(); ++w) next[w] |= down[w] | (y[w] & tb[w] & ~care[w]);
        run.track_states(detail::count_of(next));
        if (next == y) break;
        removed = Bits(y.size());
        for (std::size_t w = 0; w < y.size(); ++w) (*removed)[w] = y[w] & ~next[w];
        y = std::move(next);
      }
      Bits fresh_target(y.size()), fresh_other(y.size());
      for (std::size_t w = 0; w < y.size(); ++w) {
        const std::uint64_t fresh = y[w] & ~xb[w];
        fresh_target[w] = fresh & tb[w];
        fresh_other[w] = fresh & ~tb[w];
      }
      const std::uint64_t fresh_states = detail::count_of(fresh_target) + detail::count_of(fresh_other);
      log::detail(fmt::format("persistence: outer iteration {} on the explicit arena, {} states",
                              r.statistics.iterations, detail::count_of(y)));
      if (fresh_states == 0) break;
      if (in_chunks) {
        layers.push_back(std::move(fresh_target));
        z_of.push_back(zs.size());  // y, pushed below
        layers.push_back(std::move(fresh_other));
        z_of.push_back(zs.size() - 1);  // x
        zs.push_back(y);
      } else {
        const bdd yb = arena->to_bdd(y);
        pairs |= game.pre_within(yb, arena->to_bdd(fresh_target)) |
            game.pre_within(arena->to_bdd(xb), arena->to_bdd(fresh_other));
      }
      // The next x: y's attractor, as on BDDs.
      Bits attracted = arena_attractor(game, *arena, std::move(y), in, SIZE_MAX, pairs, attractor_layers, run);
      r.statistics.inner_iterations += attractor_layers;
      attractor_layers = 0;
      if (in_chunks) {
        zs.push_back(std::move(attracted));
        if (8 * (zs.size() + layers.size()) * arena->words() > keep_limit) flush();
      } else {
        zs.back() = std::move(attracted);
      }
    }
    flush();
    x = arena->to_bdd(zs.back());
    run.track(pairs);
    log::detail(
        fmt::format("persistence: fixed point and pairs on the explicit arena, {:.2f} s", since(run.started())));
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
  // On BDDs until an outer iteration shows that the arena pays off (at once when it is asked for).
  const detail::ExplicitArena* arena = game.arena_in_use();
  bool done = false;
  while (!arena && !(arena = game.arena_pays_off_by_probe(x, x))) {
    ++r.statistics.iterations;
    const double spent = game.pre_seconds();
    const std::size_t calls = game.pre_calls();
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
                            r.statistics.iterations, bdd_nodecount(next), since(run.started()), game.pre_seconds()));
    done = next == x;
    x = next;
    if (done) break;
    // The mean predecessor of this iteration against the arena's.
    arena = game.arena_pays_off((game.pre_seconds() - spent) / static_cast<double>(game.pre_calls() - calls));
  }
  std::optional<ArenaRecurrence> on_arena;
  if (!done) {
    on_arena = arena_recurrence(game, *arena, targets, x, r.statistics, run);
    x = arena->to_bdd(on_arena->x);
  }
  r.winning = x;
  if (x == bddfalse) {
    for (std::size_t k = 0; k < k_count; ++k) r.modes.push_back({names.at(k), bddfalse, bddfalse});
  } else if (done) {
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
                              bdd_nodecount(pairs), since(run.started()), game.pre_seconds()));
    }
  } else {
    // The same pairs from the arena: each mode's attractor once more, as a layered reach from
    // Tk ∧ pre(X) inside X (the rings of the last outer iteration were not kept: a vehicle's
    // would take gigabytes), with its pairs.
    for (std::size_t k = 0; k < k_count; ++k) {
      Bits base = arena->from_bdd(targets[k]);
      for (std::size_t w = 0; w < base.size(); ++w) base[w] &= on_arena->stay[w];
      const Bits* z[] = {&on_arena->x};
      const Bits* layer[] = {&base};
      const bdd base_states = arena->to_bdd(base);
      const auto start = Clock::now();
      const std::optional<bdd> made = arena->pairs(z, layer);
      if (made) game.count_explicit_pre(since(start));  // as pre_within(x, base) on BDDs
      const bdd base_pairs = made ? *made : game.pre_within(x, base_states);
      SynthesisStatistics layers;
      const LayeredReach attractor = layered_reach(game, base_states, base_pairs, x, layers);
      run.track(attractor.pairs);
      r.modes.push_back({names.at(k), attractor.pairs, targets[k] & x});
      log::detail(fmt::format("recurrence: mode {} extracted on the explicit arena, {} layers, {} nodes, {:.2f} s", k,
                              attractor.layers, bdd_nodecount(attractor.pairs), since(run.started())));
    }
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
