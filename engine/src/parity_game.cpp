// Zielonka's algorithm on the partitioned model (parity_game.hpp).
//
// A subgame is a set of states U with the pairs E the controller may take
// there; the environment's choices are the successors in U (those outside
// are not part of the subgame). Every state of a subgame has a pair and every
// pair a successor in U. With the game's predecessor pre (pairs with a
// successor, all of them in z):
//   the controller forces z in one step from the pairs E ∧ pre(z ∨ ¬U),
//   it avoids z for one step with the pairs E ∧ pre(¬z ∨ ¬U).
// Strategies are sets of pairs: every consistent choice wins (attractor
// pairs lead one layer down, the top priority's pairs stay in the subgame).
#include <sense/game.hpp>
#include <sense/log.hpp>
#include <sense/parity_game.hpp>

#include <fmt/format.h>

#include <chrono>

namespace sense {
namespace {

struct Subgame {
  bdd states;
  bdd pairs;
};

struct Solution {
  bdd won;  // by the controller
  bdd strategy;  // its pairs there
};

class Zielonka {
 public:
  Zielonka(const Game& game, const std::vector<bdd>& priorities, SynthesisStatistics& statistics)
      : game_(game), priorities_(priorities), statistics_(statistics) {}

  // The controller's attractor of `target` in g, with the pairs of the layer that reached each state.
  std::pair<bdd, bdd> controller_attractor(const Subgame& g, const bdd& target) const {
    bdd z = target & g.states, pairs = bddfalse;
    for (;;) {
      const bdd step = g.pairs & game_.pre(z | !g.states) & !z;
      if (step == bddfalse) return {z, pairs};
      pairs |= step;
      z |= game_.states_of(step);
    }
  }
  // The environment's attractor of `target` in g.
  bdd environment_attractor(const Subgame& g, const bdd& target) const {
    bdd z = target & g.states;
    for (;;) {
      const bdd escapes = g.pairs & game_.pre((!z) | (!g.states));
      const bdd next = z | (g.states & !game_.states_of(escapes));
      if (next == z) return z;
      z = next;
    }
  }
  // g without a controller's attractor: the pairs keep a successor in the rest.
  Subgame without_controller_attractor(const Subgame& g, const bdd& removed) const {
    const bdd rest = g.states & !removed;
    return {rest, g.pairs & rest & !game_.pre(!rest)};
  }
  // g without an environment's attractor: the pairs keep all their successors in the rest.
  Subgame without_environment_attractor(const Subgame& g, const bdd& removed) const {
    const bdd rest = g.states & !removed;
    return {rest, g.pairs & rest & game_.pre((!removed) | (!g.states))};
  }

  Solution solve(const Subgame& g) {
    ++statistics_.inner_iterations;
    if (g.states == bddfalse) return {bddfalse, bddfalse};
    std::size_t d = priorities_.size();
    while (d-- > 0) {
      if ((priorities_[d] & g.states) != bddfalse) break;
    }
    const bdd top = priorities_[d] & g.states;
    if (d % 2 == 0) {
      const auto [attracted, attractor_pairs] = controller_attractor(g, top);
      const Solution inner = solve(without_controller_attractor(g, attracted));
      const bdd lost = g.states & !attracted & !inner.won;
      if (lost == bddfalse) {
        // All of g: the top priority's states take any pair (they stay in g).
        return {g.states, inner.strategy | attractor_pairs | (g.pairs & top)};
      }
      const bdd environment = environment_attractor(g, lost);
      return solve(without_environment_attractor(g, environment));
    }
    const bdd environment = environment_attractor(g, top);
    const Solution inner = solve(without_environment_attractor(g, environment));
    if (inner.won == bddfalse) return {bddfalse, bddfalse};
    const auto [attracted, attractor_pairs] = controller_attractor(g, inner.won);
    const Solution rest = solve(without_controller_attractor(g, attracted));
    return {attracted | rest.won, inner.strategy | attractor_pairs | rest.strategy};
  }

 private:
  const Game& game_;
  const std::vector<bdd>& priorities_;
  SynthesisStatistics& statistics_;
};

}  // namespace

SynthesisResult solve_parity(const Game& game, const std::vector<bdd>& priorities, const bdd& allowed) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t calls = game.pre_calls();
  const double pre = game.pre_seconds();
  SynthesisResult r;
  Zielonka z(game, priorities, r.statistics);
  // The game: the allowed states and the pairs that stay allowed, without the
  // states the environment drives to where the controller has no such pair.
  const bdd within = allowed & game.valid();
  const Subgame all{within, game.pre(within)};
  const Subgame g = z.without_environment_attractor(all, z.environment_attractor(all, bddfalse));
  const Solution s = z.solve(g);
  // Over the model's full state (the game may play on a reduced arena); the
  // pairs mean something on the domain only (controller.hpp).
  r.winning = game.expand(s.won);
  r.modes.push_back({"", s.strategy & s.won, bddfalse});
  r.statistics.iterations = 1;
  r.statistics.pre_calls = game.pre_calls() - calls;
  r.statistics.pre_seconds = game.pre_seconds() - pre;
  r.statistics.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.statistics.peak_nodes = static_cast<std::size_t>(bdd_nodecount(s.won));
  log::detail(fmt::format("parity: {} priorities, {} recursive calls, {:.2f} s", priorities.size(),
                          r.statistics.inner_iterations, r.statistics.seconds));
  return r;
}

}  // namespace sense
