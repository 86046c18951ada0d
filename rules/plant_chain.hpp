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

inline PlantChain plant_chain(const ExpansionRequest& r, const Layout& l, SlotRef from, SlotRef to, std::size_t steps,
                              const std::function<std::size_t(std::size_t)>& first_sent, std::size_t window,
                              const std::vector<std::size_t>& by_age, SlotRef temp_a, SlotRef temp_b) {
  PlantChain out;
  if (steps == 0) {
    out.reached = slots_equal(l, from, to);
    return out;
  }
  const Layout& pl = *r.plant.layout;
  const std::size_t px = pl.slot_index("x"), pu = pl.slot_index("u");
  const bdd f = r.plant.transitions.function();
  const bdd f_moves = bdd_exist(f, pl.cube({{px, Copy::next}}));
  for (std::size_t i = 0; i < steps; ++i) {
    const std::size_t left = steps - 1 - i;  // the last step lands on `to`
    const SlotRef target = left == 0 ? to : left % 2 ? temp_a : temp_b;
    bdd one = bddfalse, all_move = bddtrue;
    for (std::size_t k = 0; k < window; ++k) {
      const SlotRef u{by_age.at(first_sent(i) + k), Copy::current};
      one |= transfer(f, pl, l, {{{px, Copy::current}, from}, {{pu, Copy::current}, u}, {{px, Copy::next}, target}});
      all_move &= transfer(f_moves, pl, l, {{{px, Copy::current}, from}, {{pu, Copy::current}, u}});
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

}  // namespace sense::rules
