#include <sense/error.hpp>
#include <sense/explicit_system.hpp>
#include <sense/memory.hpp>

#include "detail/bdd_walk.hpp"
#include "detail/space_codec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

namespace sense {
namespace {

void require_rows(std::uint64_t states, std::uint64_t inputs) {
  if (inputs != 0 && states > std::numeric_limits<std::uint64_t>::max() / inputs) {
    throw Error(fmt::format("an explicit system of {} states and {} inputs has more than 2^64 rows", states, inputs),
                ErrorCategory::resource);
  }
  const double rows = static_cast<double>(states) * static_cast<double>(inputs);
  require_memory((rows + 1) * sizeof(std::uint64_t),
                 fmt::format("an explicit system of {} states and {} inputs", states, inputs));
}

}  // namespace

ExplicitSystem::ExplicitSystem(std::uint64_t states, std::uint64_t inputs, std::vector<std::uint64_t> offsets,
                               std::vector<std::uint64_t> targets)
    : states_(states), inputs_(inputs), offsets_(std::move(offsets)), targets_(std::move(targets)) {
  if (inputs_ != 0 && states_ > std::numeric_limits<std::uint64_t>::max() / inputs_) {
    throw Error("explicit system: too many rows");
  }
  if (offsets_.size() != states_ * inputs_ + 1 || offsets_.front() != 0 || offsets_.back() != targets_.size()) {
    throw Error("explicit system: offsets do not match the number of rows and targets");
  }
  for (std::size_t r = 0; r + 1 < offsets_.size(); ++r) {
    if (offsets_[r] > offsets_[r + 1]) throw Error("explicit system: offsets are not monotone");
  }
  for (std::uint64_t t : targets_) {
    if (t >= states_) throw Error(fmt::format("explicit system: target {} is not a state", t));
  }
}

ExplicitSystem ExplicitSystem::from_transitions(std::uint64_t states, std::uint64_t inputs,
                                                std::vector<Transition> transitions) {
  require_rows(states, inputs);
  for (const Transition& t : transitions) {
    if (t.state >= states || t.input >= inputs || t.target >= states) {
      throw Error(fmt::format("transition ({}, {}, {}) is outside {} states and {} inputs", t.state, t.input, t.target,
                              states, inputs));
    }
  }
  std::sort(transitions.begin(), transitions.end());
  transitions.erase(std::unique(transitions.begin(), transitions.end()), transitions.end());
  ExplicitSystem sys;
  sys.states_ = states;
  sys.inputs_ = inputs;
  sys.offsets_.assign(states * inputs + 1, 0);
  sys.targets_.reserve(transitions.size());
  for (const Transition& t : transitions) {
    ++sys.offsets_[t.state * inputs + t.input + 1];
    sys.targets_.push_back(t.target);
  }
  for (std::size_t r = 1; r < sys.offsets_.size(); ++r) sys.offsets_[r] += sys.offsets_[r - 1];
  return sys;
}

std::span<const std::uint64_t> ExplicitSystem::successors(std::uint64_t state, std::uint64_t input) const {
  const std::uint64_t row = state * inputs_ + input;
  return {targets_.data() + offsets_[row], targets_.data() + offsets_[row + 1]};
}

std::vector<bool> ExplicitSystem::post(const std::vector<bool>& states) const {
  std::vector<bool> out(states_, false);
  for (std::uint64_t s = 0; s < states_; ++s) {
    if (!states[s]) continue;
    for (std::uint64_t a = 0; a < inputs_; ++a) {
      for (std::uint64_t t : successors(s, a)) out[t] = true;
    }
  }
  return out;
}

std::vector<bool> ExplicitSystem::pre_pairs(const std::vector<bool>& states) const {
  std::vector<bool> out(states_ * inputs_, false);
  for (std::uint64_t row = 0; row < states_ * inputs_; ++row) {
    for (std::uint64_t i = offsets_[row]; i < offsets_[row + 1]; ++i) {
      if (states[targets_[i]]) {
        out[row] = true;
        break;
      }
    }
  }
  return out;
}

std::vector<bool> ExplicitSystem::pre_exists(const std::vector<bool>& states) const {
  const std::vector<bool> pairs = pre_pairs(states);
  std::vector<bool> out(states_, false);
  for (std::uint64_t row = 0; row < states_ * inputs_; ++row) {
    if (pairs[row]) out[row / inputs_] = true;
  }
  return out;
}

Relation ExplicitSystem::to_relation(std::shared_ptr<const Layout> layout, std::size_t from, std::size_t label,
                                     std::size_t to) const {
  const Slot& fs = layout->slot(from);
  const Slot& ls = layout->slot(label);
  const Slot& ts = layout->slot(to);
  if (fs.grid != ts.grid)
    throw Error("explicit system: source and target slots need the same grid", ErrorCategory::internal);
  if (fs.grid.points() != states_ || ls.grid.points() != inputs_) {
    throw Error(fmt::format("explicit system of {} states and {} inputs does not fit slots of {} and {} points",
                            states_, inputs_, fs.grid.points(), ls.grid.points()),
                ErrorCategory::internal);
  }
  const Space space{{from, Copy::current}, {label, Copy::current}, {to, Copy::next}};
  const detail::SpaceCodec codec(*layout, space);
  if (codec.sorted_vars().size() > 128) {
    throw Error("bulk conversion supports at most 128 BDD variables per relation", ErrorCategory::internal);
  }
  require_memory(static_cast<double>(targets_.size()) * sizeof(detail::Key), "encoding the explicit system");

  // Keys are OR-ed from per-component parts; the parts of a state are computed
  // once per state (as source) and looked up per transition (as target).
  const std::size_t dx = fs.grid.dimension(), du = ls.grid.dimension();
  auto state_part = [&](std::uint64_t id, std::size_t first_component) {
    std::vector<std::uint64_t> idx(dx);
    fs.grid.unflat(id, idx);
    detail::Key k = 0;
    for (std::size_t i = 0; i < dx; ++i) k |= codec.key_part(first_component + i, idx[i]);
    return k;
  };
  std::vector<detail::Key> input_keys(inputs_);
  for (std::uint64_t a = 0; a < inputs_; ++a) {
    std::vector<std::uint64_t> idx(du);
    ls.grid.unflat(a, idx);
    for (std::size_t i = 0; i < du; ++i) input_keys[a] |= codec.key_part(dx + i, idx[i]);
  }
  std::vector<detail::Key> keys;
  keys.reserve(targets_.size());
  for (std::uint64_t s = 0; s < states_; ++s) {
    const detail::Key sk = state_part(s, 0);
    for (std::uint64_t a = 0; a < inputs_; ++a) {
      const detail::Key pk = sk | input_keys[a];
      for (std::uint64_t t : successors(s, a)) keys.push_back(pk | state_part(t, dx + du));
    }
  }
  std::sort(keys.begin(), keys.end());
  return Relation(layout, {from}, {label}, {to}, detail::build_from_sorted_keys(keys, codec.sorted_vars()));
}

ExplicitSystem ExplicitSystem::from_relation(const Relation& relation) {
  if (relation.from().size() != 1 || relation.labels().size() != 1 || relation.to().size() != 1) {
    throw Error("explicit conversion needs a relation with one source, one label and one target slot",
                ErrorCategory::internal);
  }
  const Layout& layout = *relation.layout();
  const Slot& fs = layout.slot(relation.from()[0]);
  const Slot& ls = layout.slot(relation.labels()[0]);
  if (fs.grid != layout.slot(relation.to()[0]).grid) {
    throw Error("explicit conversion needs the same grid for source and target", ErrorCategory::internal);
  }
  const std::uint64_t states = fs.grid.points(), inputs = ls.grid.points();
  const Count count = relation.count();
  if (count > Count(std::numeric_limits<std::uint64_t>::max() / 32)) {
    throw Error(fmt::format("the relation has {} transitions, too many for the explicit form", count.str()),
                ErrorCategory::resource);
  }
  const double n = static_cast<double>(count.convert_to<std::uint64_t>());
  require_memory(n * sizeof(Transition) + static_cast<double>(states) * static_cast<double>(inputs) * 8,
                 fmt::format("the explicit form of {} transitions", count.str()));

  const detail::SpaceCodec codec(layout, relation.full_space());
  const std::size_t dx = fs.grid.dimension(), du = ls.grid.dimension();
  std::vector<Transition> transitions;
  transitions.reserve(static_cast<std::size_t>(n));
  Element e;
  detail::for_each_minterm(relation.function(), codec.sorted_vars(), [&](const std::vector<std::uint8_t>& bits) {
    if (codec.decode(bits, e)) {
      transitions.push_back(
          {fs.grid.flat({e.data(), dx}), ls.grid.flat({e.data() + dx, du}), fs.grid.flat({e.data() + dx + du, dx})});
    }
    return true;
  });
  return from_transitions(states, inputs, std::move(transitions));
}

}  // namespace sense
