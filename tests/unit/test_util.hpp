#pragma once
// Helpers shared by the unit tests: small layouts and random systems.
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/explicit_system.hpp>
#include <sense/layout.hpp>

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

}  // namespace sense::test
