#pragma once
// Helpers shared by the unit tests: small layouts and random systems.
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/explicit_system.hpp>
#include <sense/layout.hpp>
#include <sense/ncs_model.hpp>

#include <functional>
#include <memory>
#include <string>
#include <random>
#include <vector>

namespace sense::test {

// A plant layout: state slot x (with next copy) on grid X, input slot u on U.
// The message of the sense::Error that f throws, or "no error".
inline std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

inline std::shared_ptr<const Layout> plant_layout(const Grid& x, const Grid& u) {
  LayoutBuilder b;
  b.grid("X", x).grid("U", u).slot("x", "X", {"state", true}).slot("u", "U", {"input", false});
  return b.build(Context::get());
}

inline Grid box_grid(std::vector<std::uint64_t> points) {
  std::vector<Axis> axes;
  for (std::uint64_t n : points) axes.push_back(Grid::discrete(n).axis(0));
  return Grid(axes);
}

// A random system: each state-input pair gets 0..max_succ successors.
inline ExplicitSystem random_system(std::mt19937_64& rng, std::uint64_t states, std::uint64_t inputs, int max_succ) {
  std::vector<Transition> t;
  std::uniform_int_distribution<int> count(0, max_succ);
  std::uniform_int_distribution<std::uint64_t> target(0, states - 1);
  for (std::uint64_t s = 0; s < states; ++s) {
    for (std::uint64_t a = 0; a < inputs; ++a) {
      const int k = count(rng);
      for (int i = 0; i < k; ++i) t.push_back({s, a, target(rng)});
    }
  }
  return ExplicitSystem::from_transitions(states, inputs, std::move(t));
}

// A random plant on `x_axes` x `u_axes` points: one state removed, 0..2 successors per pair.
inline PlantModel small_plant(std::uint64_t seed, std::vector<std::uint64_t> x_axes,
                              std::vector<std::uint64_t> u_axes) {
  std::mt19937_64 rng(seed);
  const Grid xg = box_grid(x_axes), ug = box_grid(u_axes);
  const std::uint64_t ns = xg.points(), nu = ug.points(), removed = ns / 2;
  std::vector<Transition> t;
  for (std::uint64_t s = 0; s < ns; ++s) {
    for (std::uint64_t a = 0; s != removed && a < nu; ++a) {
      for (std::uint64_t k = rng() % 3; k > 0; --k) {
        const std::uint64_t target = rng() % ns;
        if (target != removed) t.push_back({s, a, target});
      }
    }
  }
  const ExplicitSystem sys = ExplicitSystem::from_transitions(ns, nu, t);
  const auto layout = plant_layout(xg, ug);
  Set states = Set::empty(layout, {layout->ref("x")});
  std::vector<std::uint64_t> idx(xg.dimension());
  for (std::uint64_t s = 0; s < ns; ++s) {
    xg.unflat(s, idx);
    if (s != removed) states = states | Set::point(layout, {layout->ref("x")}, idx);
  }
  return PlantModel{layout, sys.to_relation(layout, 0, 1, 0), states, {}, 1.0, nullptr, nullptr, nullptr};
}

}  // namespace sense::test
