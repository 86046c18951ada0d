#pragma once
// Game: a synthesis problem's arena over an NCS model, with the controllable
// predecessor on the partitioned form (DESIGN.md 5). Fixed points iterate
// hundreds of times, so the game works on plain BDDs over the model's state
// space (states) and state-action space (pairs), caches what does not change
// between iterations (the renaming into the successor, the cube of the fresh
// next slots, the enabled pairs) and counts its own work.
#include <sense/bdd.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>
#include <sense/ncs_model.hpp>
#include <sense/set.hpp>

#include <cstddef>
#include <memory>

namespace sense {

class SENSE_API Game {
 public:
  explicit Game(const NcsModel& model);

  const NcsModel& model() const noexcept { return model_; }
  const std::shared_ptr<const Layout>& layout() const noexcept { return model_.layout; }
  const Space& state_space() const noexcept { return state_space_; }
  const Space& pair_space() const noexcept { return pair_space_; }

  const bdd& valid() const noexcept { return valid_; }      // C: the valid states
  const bdd& enabled() const noexcept { return enabled_; }  // pairs of C with a successor

  // Pairs (s, a) of C with a successor, all of whose successors lie in z:
  //   C ∧ (∃s'_fresh. G) ∧ ∀s'_fresh. (G → z[s'_shift := σ(s, a)]).
  bdd pre(const bdd& z) const;
  // The states of a set of pairs (∃a).
  bdd states_of(const bdd& pairs) const;
  // A plant set (over x1, as NcsModel::lift gives it) as states of C.
  bdd lift(const Set& plant_set) const;

  Set state_set(const bdd& f) const { return Set(model_.layout, state_space_, f); }
  Set pair_set(const bdd& f) const { return Set(model_.layout, pair_space_, f); }

  std::size_t pre_calls() const noexcept { return pre_calls_; }
  double pre_seconds() const noexcept { return pre_seconds_; }

 private:
  const NcsModel& model_;
  Space state_space_, pair_space_;
  bdd valid_, enabled_, fresh_cube_, input_cube_;
  Renaming to_successor_;
  mutable std::size_t pre_calls_ = 0;
  mutable double pre_seconds_ = 0;
};

}  // namespace sense
