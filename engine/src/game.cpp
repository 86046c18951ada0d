#include <sense/error.hpp>
#include <sense/game.hpp>

#include <chrono>

namespace sense {

Game::Game(const NcsModel& model)
    : model_(model), state_space_(model.state_space()), pair_space_(model.pair_space()) {
  if (model.raw_codes) {
    throw Error("synthesis needs a model over grid points; a SENSE-compatible (raw-code) model only reproduces "
                "SENSE's counts (expand without compat = \"sense\")");
  }
  valid_ = model.valid();
  // Z at the successor: fresh slots read their next copy, shifted slots their source.
  std::vector<std::pair<SlotRef, SlotRef>> successor;
  for (std::size_t f : model.fresh) successor.push_back({{f, Copy::current}, {f, Copy::next}});
  for (const auto& [from, to] : model.shift) successor.push_back({{to, Copy::current}, {from, Copy::current}});
  to_successor_ = model.layout->renaming(successor);
  Space fresh_next;
  for (std::size_t f : model.fresh) fresh_next.push_back({f, Copy::next});
  fresh_cube_ = model.layout->cube(fresh_next);
  input_cube_ = model.layout->cube({{model.input, Copy::current}});
  enabled_ = valid_ & bdd_exist(model.step, fresh_cube_);
}

bdd Game::pre(const bdd& z) const {
  const auto start = std::chrono::steady_clock::now();
  const bdd all_in_z = bdd_appall(model_.step, to_successor_.apply(z), bddop_imp, fresh_cube_);
  const bdd out = enabled_ & all_in_z;
  ++pre_calls_;
  pre_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

bdd Game::states_of(const bdd& pairs) const { return bdd_exist(pairs, input_cube_); }

bdd Game::lift(const Set& plant_set) const { return model_.lift(plant_set).function() & valid_; }

}  // namespace sense
