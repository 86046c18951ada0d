#pragma once
// Game: a synthesis problem's arena over an NCS model, with the controllable
// predecessor on the partitioned form (DESIGN.md 5). Fixed points iterate
// hundreds of times, so the game works on plain BDDs, caches what does not
// change between iterations (the renaming into the successor, the cube of the
// fresh next slots, the enabled pairs) and counts its own work.
//
// Reduced arena. The future of an NCS state depends on some of its slots
// only: x2..xN are history (what the controller has seen), read by no part of
// G and copied only into other history slots. When the model is closed (every
// successor of a valid state is valid, NcsModel::closed), every fixed point
// of the specifications is C ∧ f(R) with R the other slots, so the game
// iterates on R alone: states are BDDs over R (standing for C ∧ f), `valid()`
// is ∃H. C, and `expand` gives the sets over the model's full state.
#include <sense/bdd.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>
#include <sense/ncs_model.hpp>
#include <sense/set.hpp>

#include <cstddef>
#include <memory>
#include <string>

namespace sense {

namespace detail {
class ExplicitArena;
}

// Where the fixed points run: on BDDs, or on the explicit arena (detail/explicit_arena.hpp)
// where the game has its shape and fits; `automatic` takes the arena when it fits in 1 GiB.
enum class GameEngine { automatic, bdd, explicit_arena };
SENSE_API GameEngine parse_game_engine(const std::string& name);  // auto, bdd, explicit
SENSE_API const char* to_string(GameEngine engine);

class SENSE_API Game {
 public:
  // `reduce`: iterate on the slots that drive the future when the model allows it.
  explicit Game(const NcsModel& model, bool reduce = true, GameEngine engine = GameEngine::automatic);
  ~Game();
  Game(const Game&) = delete;
  Game& operator=(const Game&) = delete;

  const NcsModel& model() const noexcept { return model_; }
  const std::shared_ptr<const Layout>& layout() const noexcept { return model_.layout; }
  const Space& state_space() const noexcept { return state_space_; }  // R (or the full state)
  const Space& pair_space() const noexcept { return pair_space_; }
  bool reduced() const noexcept { return reduced_; }
  const Space& history() const noexcept { return history_; }  // H: slots left out

  const bdd& valid() const noexcept { return valid_; }  // ∃H. C: the valid (reduced) states
  const bdd& enabled() const noexcept { return enabled_; }  // pairs of valid states with a successor

  // Pairs (s, a) of valid states with a successor, all of whose successors lie in z:
  //   C ∧ (∃s'_fresh. G) ∧ ∀s'_fresh. (G → z[s'_shift := σ(s, a)]).
  bdd pre(const bdd& z) const;
  // The states with some action whose successors all lie in z: ∃a. pre(z),
  // without the pairs when the game is deterministic (one successor per
  // enabled pair): then it is one relational product ∃a, s'_fresh. G ∧ z[σ].
  bdd pre_states(const bdd& z) const;
  bool deterministic() const noexcept { return deterministic_; }
  // The same restricted to the states of `care` (pre(z) ∧ care, pre_states(z) ∧
  // care), computed on G ∧ care: outside care nothing is evaluated, which is
  // what the layered attractors need (the states not reached yet).
  bdd pre_within(const bdd& z, const bdd& care) const;
  // pre_within(z, care) for the layer after `layers_done` layers of an attractor, z having
  // grown by `grown` alone in the last of them: a state of care that enters now has a successor
  // in `grown`, so from the 8th layer on, care is narrowed to the predecessors of `grown`
  // (one relational product with the layer). Layers that late are thin beside what is left to
  // reach (DC-DC: 102 layers, 6.2 s -> 2.8 s under `information`); the first ones are thick,
  // and narrowing them costs more than it saves (Vehi under `information`, 10 layers: 0.33 s
  // -> 0.6 s when every layer is narrowed). The count, not a timing, decides: the same
  // statistics on every machine (the pairs are the same either way).
  enum class Narrowing { after_layers, always, never };  // tests: always, never
  static constexpr std::size_t narrow_after_layers = 8;
  bdd pre_within_grown(const bdd& z, const bdd& care, const bdd& grown, std::size_t layers_done) const;
  void set_narrowing(Narrowing n) noexcept { narrowing_ = n; }
  bdd pre_states_within(const bdd& z, const bdd& care) const;
  // G on the arena (the history slots quantified away in a reduced game).
  const bdd& step() const noexcept { return step_; }
  GameEngine engine() const noexcept { return engine_; }
  // The explicit arena the fixed points run on, or null for BDDs: built on first use. With
  // GameEngine::explicit_arena a game the arena cannot hold is sense::Error.
  const detail::ExplicitArena* explicit_arena() const;
  bool arena_built() const noexcept { return arena_ != nullptr; }  // without building it
  // With GameEngine::automatic the fixed points start on BDDs and move to the arena once a
  // predecessor on BDDs took `seconds` beyond ten explicit ones: an explicit predecessor costs
  // about 30 ns per word of the arena (one word per value of the slots other than the one
  // that receives the action); the factor pays for building the arena and making the results
  // BDDs again. The arena, or null.
  // Once it has moved, the game's later fixed points start on the arena (arena_in_use).
  const detail::ExplicitArena* arena_pays_off(double seconds) const;
  // The arena the next fixed point starts on: the explicit engine's, or the one an earlier
  // fixed point of this game moved to under `automatic`; null otherwise.
  const detail::ExplicitArena* arena_in_use() const;
  // Before each iteration of a fixed point on BDDs: the predecessor of z on the states of care
  // in a sixteenth of x1's first axis (across its middle), timed (and not counted), sixteen
  // times over as the estimate for arena_pays_off. Large games whose next BDD iteration alone
  // would take long (Vehi safety's second: 20 s) so move before it. Null for small games, and
  // once the probes have taken more than the BDD predecessors themselves and over a second
  // (the probe makes pairs; a fixed point that needs only states can be far cheaper: dcdc-lossy's
  // probes took 27 s of its 31 s safety fixed point, its 62 predecessors 4 s). A probe that
  // found no move is repeated only once z has grown by a quarter (in BDD nodes) since: what a
  // predecessor costs follows z's size, and the full predecessor measured meanwhile can still
  // move (Jet's `information` safety: 13 probes of 0.3 s on sets of about the same size).
  const detail::ExplicitArena* arena_pays_off_by_probe(const bdd& z, const bdd& care) const;
  // The cost per arena word beyond which arena_pays_off moves (tests: 0 moves at once).
  // Games below `min_words` (2^20: an explicit predecessor of ~30 ms) move only once their
  // BDD predecessors have taken `small_game_seconds` in all (1 s; SCOTS's vehicle at (1,1):
  // 1.6 s an iteration on BDDs against 0.01 s on its arena): far above what the small games
  // of the tests take under any load or BDD table size, so their choice, and with it the
  // statistics in their files, stays independent of timing.
  void set_arena_threshold(double seconds_per_word, double min_words = 1 << 20,
                           double small_game_seconds = 1) noexcept {
    arena_threshold_ = seconds_per_word;
    small_arena_words_ = min_words;
    small_game_seconds_ = small_game_seconds;
  }
  // On the arena the fixed points recompute only the frontier (the predecessors of what the
  // last iteration changed) while marking it costs at most this share of a whole predecessor,
  // and read a care set word by word while it has at most half this share of the arena's
  // words (tests: 1e9, the frontier wherever the arena indexes predecessors). Set before the
  // arena is built.
  void set_frontier_share(double share) noexcept { frontier_share_ = share; }
  double frontier_share() const noexcept { return frontier_share_; }
  // Explicit predecessor computations (counted with pre_calls and pre_seconds).
  void count_explicit_pre(double seconds) const noexcept {
    ++pre_calls_;
    pre_seconds_ += seconds;
  }

  // The states of a set of pairs (∃a).
  bdd states_of(const bdd& pairs) const;
  // A plant set (over x1, as NcsModel::lift gives it) as valid states.
  bdd lift(const Set& plant_set) const;
  // f as a set of the arena. A set over the model's full state (a SynthesisResult's
  // winning set, a lifted set met with C) is projected when C alone ties it to the
  // history slots; one that depends on them otherwise cannot be played without them:
  // sense::Error (input, a plugin's mistake) naming `what`.
  bdd on_arena(const bdd& f, const char* what) const;
  // A set of states or pairs of the game over the model's full state: f ∧ C.
  bdd expand(const bdd& f) const;

  Set state_set(const bdd& f) const { return Set(model_.layout, state_space_, f); }
  Set pair_set(const bdd& f) const { return Set(model_.layout, pair_space_, f); }

  std::size_t pre_calls() const noexcept { return pre_calls_; }
  double pre_seconds() const noexcept { return pre_seconds_; }

 private:
  const NcsModel& model_;
  GameEngine engine_;
  double arena_words() const;
  bool may_move() const;  // automatic, the arena not refused
  // ∀s'_fresh. (step → z[σ]): the pairs all of whose successors under step lie in z (true
  // where step has none: callers meet it with the enabled pairs).
  bdd all_successors_in(const bdd& step, const bdd& z) const;
  // ∃a. enabled ∧ ∀s'_fresh. (step → z[σ]): pre_states of a nondeterministic game (step and
  // enabled restricted alike to a care set, or not at all).
  bdd states_with(const bdd& step, const bdd& enabled, const bdd& z) const;
  mutable std::unique_ptr<detail::ExplicitArena> arena_;
  mutable bool arena_tried_ = false;
  mutable bool moved_ = false;  // a fixed point moved to the arena
  double arena_threshold_ = 3e-7;
  double frontier_share_ = 0.25;
  double small_arena_words_ = 1 << 20;
  double small_game_seconds_ = 1;
  bool reduced_ = false;
  bool deterministic_ = false;
  bdd fresh_and_input_cube_;
  Space state_space_, pair_space_, history_;
  bdd valid_, enabled_, step_, fresh_cube_, input_cube_, history_cube_;
  mutable bdd full_valid_;  // C, conjoined on first use
  mutable bool have_full_valid_ = false;
  Renaming to_successor_;
  mutable std::size_t pre_calls_ = 0;
  mutable double pre_seconds_ = 0;
  mutable double probe_seconds_ = 0;  // spent in arena_pays_off_by_probe
  mutable double probe_nodes_ = 0;  // the size of z at the last probe
  Narrowing narrowing_ = Narrowing::after_layers;
  bdd states_reaching(const bdd& z) const;  // with an action and a successor in z under it
};

}  // namespace sense
