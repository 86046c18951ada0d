#pragma once
// Small random plants for the differential tests: a grid, some states removed
// (no transitions in or out), and a random relation of a chosen density.
#include <sense/explicit_system.hpp>
#include <sense/grid.hpp>
#include <sense/ncs_model.hpp>
#include <sense/set.hpp>

#include "test_util.hpp"

#include <cstdint>
#include <random>
#include <vector>

namespace sense::test {

struct RandomPlant {
  PlantModel model;
  std::vector<bool> in_set;
  Grid xg, ug;
  std::vector<Transition> transitions;  // (state, input, successor), flat indices
};

// Inputs centred on 0 (values -1, 0, 1 for 3 points, -0.5, 0.5 for 2), so that the least
// and greatest norms are not simply the first and last indices (and ties occur).
inline Grid centred_grid(const std::vector<std::uint64_t>& points) {
  std::vector<Axis> axes;
  for (std::uint64_t n : points) {
    Axis a = Grid::discrete(n).axis(0);
    a.first = -static_cast<double>(n - 1) / 2;
    axes.push_back(a);
  }
  return Grid(axes);
}

// A random plant: some states removed (no transitions in or out), 0..2 successors per
// pair (ncs_test's plants); dense plants have 1..2 successors for most pairs.
enum class Density { sparse, dense, deterministic };

inline RandomPlant random_plant(std::mt19937_64& rng, std::vector<std::uint64_t> x_axes,
                                std::vector<std::uint64_t> u_axes, Density density) {
  const bool dense = density == Density::dense;
  const Grid xg = test::box_grid(x_axes), ug = centred_grid(u_axes);
  const std::uint64_t ns = xg.points(), nu = ug.points();
  std::vector<bool> in_set(ns, true);
  for (std::uint64_t s = 0; s < ns; ++s) in_set[s] = rng() % 6 != 0;
  std::vector<Transition> t;
  for (std::uint64_t s = 0; s < ns; ++s) {
    if (!in_set[s]) continue;
    for (std::uint64_t a = 0; a < nu; ++a) {
      const int k = density == Density::deterministic ? (rng() % 6 == 0 ? 0 : 1)
          : dense                                     ? (rng() % 10 == 0 ? 0 : 1 + static_cast<int>(rng() % 2))
                                                      : static_cast<int>(rng() % 3);
      for (int i = 0; i < k; ++i) {
        const std::uint64_t target = rng() % ns;
        if (in_set[target]) t.push_back({s, a, target});
      }
    }
  }
  const ExplicitSystem sys = ExplicitSystem::from_transitions(ns, nu, t);
  const auto layout = test::plant_layout(xg, ug);
  Set states = Set::empty(layout, {{0, Copy::current}});
  std::vector<std::uint64_t> idx(xg.dimension());
  for (std::uint64_t s = 0; s < ns; ++s) {
    if (!in_set[s]) continue;
    xg.unflat(s, idx);
    states = states | Set::point(layout, {{0, Copy::current}}, idx);
  }
  return RandomPlant{PlantModel{layout, sys.to_relation(layout, 0, 1, 0), states, {}, 1.0, nullptr, nullptr, nullptr},
                     in_set, xg, ug, t};
}

}  // namespace sense::test
