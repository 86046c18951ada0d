#include <sense/error.hpp>
#include <sense/game.hpp>
#include <sense/log.hpp>

#include "detail/explicit_arena.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <set>

namespace sense {
namespace {

bool contains(const std::vector<std::size_t>& v, std::size_t x) { return std::find(v.begin(), v.end(), x) != v.end(); }

// The slots of the model's variable support of f (current copies only).
std::set<std::size_t> slots_in_support(const Layout& layout, const bdd& f) {
  std::set<std::size_t> out;
  const bdd support = bdd_support(f);
  if (support == bddfalse || support == bddtrue) return out;
  std::vector<int> vars;
  for (bdd s = support; s != bddtrue; s = bdd_high(s)) vars.push_back(bdd_var(s));
  for (const Slot& slot : layout.slots()) {
    for (const Domain& d : slot.domains) {
      for (int v : d.current) {
        if (std::find(vars.begin(), vars.end(), v) != vars.end()) out.insert(d.slot);
      }
    }
  }
  return out;
}

// History slots: read by no part of G (but for their valid codes), never
// fresh, and copied only into history.
std::vector<std::size_t> history_slots(const NcsModel& m) {
  const std::set<std::size_t> in_step = slots_in_support(*m.layout, m.step);
  std::vector<std::size_t> h;
  for (std::size_t s : m.state) {
    if (contains(m.fresh, s)) continue;
    const SlotRef ref{s, Copy::current};
    if (!in_step.count(s) || (bdd_exist(m.step, m.layout->cube({ref})) & m.layout->valid(ref)) == m.step) {
      h.push_back(s);
    }
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& [from, to] : m.shift) {
      if (contains(h, from) && !contains(h, to)) {
        h.erase(std::find(h.begin(), h.end(), from));
        changed = true;
      }
    }
  }
  return h;
}

}  // namespace

GameEngine parse_game_engine(const std::string& name) {
  if (name == "auto") return GameEngine::automatic;
  if (name == "bdd") return GameEngine::bdd;
  if (name == "explicit") return GameEngine::explicit_arena;
  throw Error(fmt::format("unknown engine '{}': auto, bdd or explicit", name), ErrorCategory::usage);
}

const char* to_string(GameEngine engine) {
  switch (engine) {
    case GameEngine::automatic: return "auto";
    case GameEngine::bdd: return "bdd";
    case GameEngine::explicit_arena: return "explicit";
  }
  return "?";
}

Game::~Game() = default;

const detail::ExplicitArena* Game::explicit_arena() const {
  if (engine_ == GameEngine::bdd) return nullptr;
  if (!arena_tried_) {
    arena_tried_ = true;
    const auto start = std::chrono::steady_clock::now();
    // Forced: as much as the machine is likely to give; automatic: what leaves BuDDy room.
    const std::uint64_t budget = engine_ == GameEngine::explicit_arena ? std::uint64_t{16} << 30
                                                                       : std::uint64_t{1} << 30;
    std::string why_not;
    arena_ = detail::ExplicitArena::make(*this, budget, why_not);
    if (!arena_) {
      if (engine_ == GameEngine::explicit_arena)
        throw Error(fmt::format("the explicit engine cannot play this game: {}", why_not));
      log::detail(fmt::format("synthesis on BDDs: {}", why_not));
    } else {
      log::detail(
          fmt::format("synthesis on the explicit arena: {} states in {} words, {} transitions of G, "
                      "{} state variables; built in {:.2f} s",
                      arena_->states(), arena_->words(), arena_->transitions(), arena_->table_variables(),
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
    }
  }
  return arena_.get();
}

bool Game::may_move() const { return engine_ == GameEngine::automatic && !(arena_tried_ && !arena_); }

const detail::ExplicitArena* Game::arena_pays_off(double seconds) const {
  if (!may_move()) return nullptr;
  const double words = arena_words();
  if (seconds < arena_threshold_ * words) return nullptr;
  // Small games only once their BDD predecessors have taken a while in all.
  if (words < small_arena_words_ && pre_seconds_ < small_game_seconds_) return nullptr;
  const detail::ExplicitArena* arena = explicit_arena();
  moved_ = arena != nullptr;
  return arena;
}

const detail::ExplicitArena* Game::arena_in_use() const {
  if (engine_ == GameEngine::explicit_arena) return explicit_arena();
  return moved_ ? arena_.get() : nullptr;
}

double Game::arena_words() const {
  // The arena's words without building it: its states over the values of the action's slot.
  double words = 1;
  for (const SlotRef& r : state_space_) words *= model_.layout->slot(r.slot).grid.points_approx();
  return words / model_.layout->slot(model_.input).grid.points_approx();
}

const detail::ExplicitArena* Game::arena_pays_off_by_probe(const bdd& z, const bdd& care) const {
  if (!may_move()) return nullptr;
  const std::uint64_t points = model_.layout->slot(model_.plant_state).grid.axis(0).points;
  if (points < 16) return nullptr;
  if (probe_seconds_ > std::max(1.0, pre_seconds_)) return nullptr;
  const double nodes = bdd_nodecount(z);
  if (nodes < 1.25 * probe_nodes_) return nullptr;
  probe_nodes_ = nodes;
  // A slab across the middle, where the sets of the fixed points are (safe sets are boxes inside the grid).
  const std::uint64_t lo = points / 2 - points / 32;
  const bdd slab = model_.layout->interval({model_.plant_state, Copy::current}, 0, lo, lo + points / 16 - 1);
  const std::size_t calls = pre_calls_;
  const double seconds = pre_seconds_;
  (void)pre_within(z, care & slab);
  const double probe = pre_seconds_ - seconds;
  pre_calls_ = calls;  // a probe, not a step of the fixed point
  pre_seconds_ = seconds;
  probe_seconds_ += probe;
  log::detail(fmt::format("synthesis: a sixteenth of the next predecessor on BDDs took {:.3f} s", probe));
  return arena_pays_off(16 * probe);
}

Game::Game(const NcsModel& model, bool reduce, GameEngine engine) : model_(model), engine_(engine) {
  if (model.raw_codes) {
    throw Error(
        "synthesis needs a model over grid points; a SENSE-compatible (raw-code) model only reproduces "
        "SENSE's counts (expand without compat = \"sense\")");
  }
  std::vector<std::size_t> h;
  if (reduce && model.closed) h = history_slots(model);
  reduced_ = !h.empty();
  for (std::size_t s : model.state) {
    if (contains(h, s))
      history_.push_back({s, Copy::current});
    else
      state_space_.push_back({s, Copy::current});
  }
  pair_space_ = state_space_;
  pair_space_.push_back({model.input, Copy::current});

  if (reduced_) {
    // ∃H. C with early quantification: conjoin the parts from the last one (the
    // chains' oldest links) and quantify each history slot once no part left mentions it.
    std::vector<std::set<std::size_t>> mentions;
    for (const bdd& p : model.valid_parts) mentions.push_back(slots_in_support(*model.layout, p));
    std::vector<std::size_t> pending(h.begin(), h.end());
    bdd acc = bddtrue;
    for (std::size_t i = model.valid_parts.size(); i-- > 0;) {
      acc &= model.valid_parts[i];
      Space done;
      for (auto it = pending.begin(); it != pending.end();) {
        bool later = false;
        for (std::size_t j = 0; j < i; ++j) later = later || mentions[j].count(*it);
        if (!later) {
          done.push_back({*it, Copy::current});
          it = pending.erase(it);
        } else {
          ++it;
        }
      }
      if (!done.empty()) acc = bdd_exist(acc, model.layout->cube(done));
    }
    valid_ = acc;
  } else {
    valid_ = model.valid();
    full_valid_ = valid_;
    have_full_valid_ = true;
  }
  // z at the successor: fresh slots read their next copy, shifted slots their source.
  std::vector<std::pair<SlotRef, SlotRef>> successor;
  for (std::size_t f : model.fresh) successor.push_back({{f, Copy::current}, {f, Copy::next}});
  for (const auto& [from, to] : model.shift) {
    if (!contains(h, to)) successor.push_back({{to, Copy::current}, {from, Copy::current}});
  }
  to_successor_ = model.layout->renaming(successor);
  // G reads the history slots at most for their valid codes, which valid states have.
  history_cube_ = model.layout->cube(history_);
  step_ = reduced_ ? bdd_exist(model.step, history_cube_) : model.step;
  Space fresh_next;
  for (std::size_t f : model.fresh) fresh_next.push_back({f, Copy::next});
  fresh_cube_ = model.layout->cube(fresh_next);
  input_cube_ = model.layout->cube({{model.input, Copy::current}});
  const bdd step_pairs = bdd_exist(step_, fresh_cube_);
  enabled_ = valid_ & step_pairs;
  fresh_and_input_cube_ = fresh_cube_ & input_cube_;
  {
    // Deterministic: every assignment of (state, action) with a successor has exactly one.
    Space with_fresh = pair_space_;
    for (std::size_t f : model.fresh) with_fresh.push_back({f, Copy::next});
    deterministic_ = count_assignments(step_, model.layout->vars(with_fresh)) ==
        count_assignments(step_pairs, model.layout->vars(pair_space_));
  }
  if (reduced_) {
    std::string names;
    for (const SlotRef& r : history_) names += (names.empty() ? "" : ", ") + model.layout->slot(r.slot).name;
    log::detail(
        fmt::format("synthesis on the slots that drive the future: history ({}) left out, {} of {} BDD variables",
                    names, model.layout->vars(pair_space_).size(), model.layout->vars(model.pair_space()).size()));
  }
}

bdd Game::all_successors_in(const bdd& step, const bdd& z) const {
  return bdd_appall(step, to_successor_.apply(z), bddop_imp, fresh_cube_);
}

bdd Game::pre(const bdd& z) const {
  const auto start = std::chrono::steady_clock::now();
  const bdd all_in_z = all_successors_in(step_, z);
  const bdd out = enabled_ & all_in_z;
  ++pre_calls_;
  pre_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

bdd Game::pre_states(const bdd& z) const {
  if (!deterministic_) return states_with(step_, enabled_, z);
  const auto start = std::chrono::steady_clock::now();
  const bdd out = valid_ & bdd_appex(step_, to_successor_.apply(z), bddop_and, fresh_and_input_cube_);
  ++pre_calls_;
  pre_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

bdd Game::pre_within(const bdd& z, const bdd& care) const {
  const auto start = std::chrono::steady_clock::now();
  const bdd restricted = step_ & care;  // implication from false is true: the ∀ skips the states outside care
  // Deterministic: the one successor lies in z; a relational product (∃) instead of the ∀.
  const bdd out = deterministic_ ? care & valid_ & bdd_appex(restricted, to_successor_.apply(z), bddop_and, fresh_cube_)
                                 : enabled_ & care & all_successors_in(restricted, z);
  ++pre_calls_;
  pre_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

bdd Game::states_with(const bdd& step, const bdd& enabled, const bdd& z) const {
  const auto start = std::chrono::steady_clock::now();
  // ∃a. enabled ∧ ∀s'_fresh. (step → z[σ]), the ∃ as one relational product: the pairs are never built.
  const bdd out = bdd_appex(enabled, all_successors_in(step, z), bddop_and, input_cube_);
  ++pre_calls_;
  pre_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

bdd Game::pre_states_within(const bdd& z, const bdd& care) const {
  if (!deterministic_) return states_with(step_ & care, enabled_ & care, z);
  const auto start = std::chrono::steady_clock::now();
  const bdd out = valid_ & bdd_appex(step_ & care, to_successor_.apply(z), bddop_and, fresh_and_input_cube_);
  ++pre_calls_;
  pre_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

bdd Game::states_of(const bdd& pairs) const { return bdd_exist(pairs, input_cube_); }

bdd Game::states_reaching(const bdd& z) const {
  const auto start = std::chrono::steady_clock::now();
  const bdd out = bdd_appex(step_, to_successor_.apply(z), bddop_and, fresh_and_input_cube_);
  pre_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

bdd Game::pre_within_grown(const bdd& z, const bdd& care, const bdd& grown, std::size_t layers_done) const {
  const bool narrow = layers_done > 0 &&
      (narrowing_ == Narrowing::always ||
       (narrowing_ == Narrowing::after_layers && layers_done >= narrow_after_layers));
  return narrow ? pre_within(z, care & states_reaching(grown)) : pre_within(z, care);
}

bdd Game::lift(const Set& plant_set) const { return model_.lift(plant_set).function() & valid_; }

bdd Game::on_arena(const bdd& f, const char* what) const {
  if (!reduced_) return f;
  const bdd projected = bdd_exist(f, history_cube_);
  if (projected == f) return f;
  // A set over the model's full state that only C ties to the history (a winning set of
  // a solve_* result, a lifted set met with C): the same states on the arena.
  if (expand(projected) == (f & expand(bddtrue))) return projected;
  std::string names;
  for (const SlotRef& r : history_) names += (names.empty() ? "" : ", ") + model_.layout->slot(r.slot).name;
  throw Error(
      fmt::format("{} reads the history slots ({}) beyond what the model's valid states say, but the game "
                  "iterates without them: build sets with Game::lift, Game::valid and the fixed points' "
                  "results, or play a game built with reduce = false (docs/writing-a-spec.md)",
                  what, names));
}

bdd Game::expand(const bdd& f) const {
  if (!reduced_) return f;
  if (!have_full_valid_) {
    full_valid_ = model_.valid();
    have_full_valid_ = true;
  }
  return f & full_valid_;
}

}  // namespace sense
