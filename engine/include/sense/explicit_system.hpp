#pragma once
// ExplicitSystem: a finite transition system with successor lists in CSR form,
// one row per state-input pair (row = state * inputs + input). It is the fast
// side of the explicit-state-plus-BDD hybrid and the oracle the BDD engine is
// tested against. Conversion to and from a Relation is done in bulk: all
// transitions are encoded, sorted in BDD variable order and the BDD is built
// bottom-up in one pass, never by one BDD insertion per transition.
#include <sense/export.hpp>
#include <sense/relation.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace sense {

struct Transition {
  std::uint64_t state = 0;
  std::uint64_t input = 0;
  std::uint64_t target = 0;
  auto operator<=>(const Transition&) const = default;
};

class SENSE_API ExplicitSystem {
 public:
  ExplicitSystem() = default;
  // Validates the CSR arrays (sizes, monotone offsets, targets in range).
  ExplicitSystem(std::uint64_t states, std::uint64_t inputs, std::vector<std::uint64_t> offsets,
                 std::vector<std::uint64_t> targets);
  // Sorts and de-duplicates. Refuses (before allocating) what would not fit in memory.
  static ExplicitSystem from_transitions(std::uint64_t states, std::uint64_t inputs,
                                         std::vector<Transition> transitions);

  std::uint64_t states() const noexcept { return states_; }
  std::uint64_t inputs() const noexcept { return inputs_; }
  std::uint64_t transitions() const noexcept { return targets_.size(); }
  std::span<const std::uint64_t> successors(std::uint64_t state, std::uint64_t input) const;
  const std::vector<std::uint64_t>& offsets() const noexcept { return offsets_; }
  const std::vector<std::uint64_t>& targets() const noexcept { return targets_; }

  // Explicit fixed-point building blocks (the oracle for the symbolic ones).
  std::vector<bool> post(const std::vector<bool>& states) const;
  std::vector<bool> pre_exists(const std::vector<bool>& states) const;  // some input, some successor in
  std::vector<bool> pre_pairs(const std::vector<bool>& states) const;  // per row: some successor in

  // The relation over (from, label, to') of `layout`: states are flat indices of
  // the `from` slot's grid (axis 0 fastest), inputs of the `label` slot's grid;
  // `to` must have the same grid as `from`.
  Relation to_relation(std::shared_ptr<const Layout> layout, std::size_t from, std::size_t label, std::size_t to) const;
  // The explicit form of a single-slot relation (from, label, to').
  static ExplicitSystem from_relation(const Relation& relation);

  bool operator==(const ExplicitSystem&) const = default;

 private:
  std::uint64_t states_ = 0;
  std::uint64_t inputs_ = 0;
  std::vector<std::uint64_t> offsets_{0};
  std::vector<std::uint64_t> targets_;
};

}  // namespace sense
