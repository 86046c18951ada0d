#pragma once
// Several plant steps in one NCS step, for rules whose controller acts on a measurement
// older than the step it predicts (rule `information` with lost or fresher measurements):
// the relation "`to` is reached from `from` in `steps` steps of F, step i driven by any of
// the actions by_age[first_sent(i)] .. by_age[first_sent(i) + window - 1]" (by_age[0] the
// action being chosen, by_age[i] the one sent i steps ago), with the states in
// between quantified, and the "dead" set: some path of those steps reaches a state where an
// input that may be applied has no successor (the plant would leave the state space).
// Intermediate states alternate between two free slot copies of the plant grid.
#include <sense/bdd.hpp>
#include <sense/layout.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/transfer.hpp>

#include <cstddef>
#include <functional>
#include <vector>

namespace sense::rules {

struct PlantChain {
  bdd reached = bddtrue;  // over from, the sent actions, to
  bdd dead = bddfalse;  // over from and the sent actions
};

// One plant step from `from` to `target` under the input in slot u, and the states at which it
// has a successor under u.
struct PlantMove {
  bdd to, moves;
};
class PlantSteps {
 public:
  explicit PlantSteps(const ExpansionRequest& r)
      : pl_(*r.plant.layout),
        px_(pl_.slot_index("x")),
        pu_(pl_.slot_index("u")),
        f_(r.plant.transitions.function()),
        f_moves_(bdd_exist(f_, pl_.cube({{px_, Copy::next}}))) {}
  PlantMove move(const Layout& l, SlotRef from, SlotRef u, SlotRef target) const {
    return {
        transfer(f_, pl_, l, {{{px_, Copy::current}, from}, {{pu_, Copy::current}, u}, {{px_, Copy::next}, target}}),
        transfer(f_moves_, pl_, l, {{{px_, Copy::current}, from}, {{pu_, Copy::current}, u}})};
  }

 private:
  const Layout& pl_;
  std::size_t px_, pu_;
  bdd f_, f_moves_;
};

inline PlantChain plant_chain(const ExpansionRequest& r, const Layout& l, SlotRef from, SlotRef to, std::size_t steps,
                              const std::function<std::size_t(std::size_t)>& first_sent, std::size_t window,
                              const std::vector<std::size_t>& by_age, SlotRef temp_a, SlotRef temp_b) {
  PlantChain out;
  if (steps == 0) {
    out.reached = slots_equal(l, from, to);
    return out;
  }
  const PlantSteps plant(r);
  for (std::size_t i = 0; i < steps; ++i) {
    const std::size_t left = steps - 1 - i;  // the last step lands on `to`
    const SlotRef target = left == 0 ? to : left % 2 ? temp_a : temp_b;
    bdd one = bddfalse, all_move = bddtrue;
    for (std::size_t k = 0; k < window; ++k) {
      const PlantMove move = plant.move(l, from, {by_age.at(first_sent(i) + k), Copy::current}, target);
      one |= move.to;
      all_move &= move.moves;
    }
    if (i == 0) {
      out.dead = !all_move;
      out.reached = one;
    } else {
      const bdd from_cube = l.cube({from});
      out.dead |= bdd_exist(out.reached & !all_move, from_cube);
      out.reached = bdd_exist(out.reached & one, from_cube);
    }
    from = target;
  }
  return out;
}

// The same steps when the actuator's choice is tracked along the path (rule `information`
// with `applied = tracked` or acks and lost measurements): offset j at step i applies
// by_age[first_sent(i) + j]; step 0 may apply any offset of `first`, and after offset j the
// next step any of following(j). ends[j]: "`to` is reached along a path whose last step
// applied offset j" (over from, the sent actions, to); dead as above, along these paths only.
struct TrackedChain {
  std::vector<bdd> ends;
  bdd dead = bddfalse;
};

inline TrackedChain tracked_chain(const ExpansionRequest& r, const Layout& l, SlotRef from, SlotRef to,
                                  std::size_t steps, const std::function<std::size_t(std::size_t)>& first_sent,
                                  const std::vector<std::size_t>& first,
                                  const std::function<std::vector<std::size_t>(std::size_t)>& following,
                                  std::size_t offsets, const std::vector<std::size_t>& by_age, SlotRef temp_a,
                                  SlotRef temp_b) {
  TrackedChain out;
  const PlantSteps plant(r);
  std::vector<bdd> at(offsets, bddfalse);  // paths to the state before step i that apply offset j there
  for (std::size_t j : first) at.at(j) = bddtrue;
  for (std::size_t i = 0; i < steps; ++i) {
    const std::size_t left = steps - 1 - i;
    const SlotRef target = left == 0 ? to : left % 2 ? temp_a : temp_b;
    const bdd from_cube = l.cube({from});
    out.ends.assign(offsets, bddfalse);
    for (std::size_t j = 0; j < offsets; ++j) {
      if (at[j] == bddfalse) continue;
      const PlantMove move = plant.move(l, from, {by_age.at(first_sent(i) + j), Copy::current}, target);
      if (i == 0) {
        out.dead |= !move.moves;
        out.ends[j] = move.to;
      } else {
        out.dead |= bdd_exist(at[j] & !move.moves, from_cube);
        out.ends[j] = bdd_appex(at[j], move.to, bddop_and, from_cube);
      }
    }
    if (left > 0) {
      at.assign(offsets, bddfalse);
      for (std::size_t j = 0; j < offsets; ++j) {
        if (out.ends[j] == bddfalse) continue;
        for (std::size_t next : following(j)) at.at(next) |= out.ends[j];
      }
    }
    from = target;
  }
  return out;
}

}  // namespace sense::rules
