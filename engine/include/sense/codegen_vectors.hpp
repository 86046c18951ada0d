#pragma once
// Test data for generated code, computed by sense from the controller, so
// that compiled or simulated code can be compared with it (DESIGN.md 7).
#include <sense/codegen_model.hpp>
#include <sense/export.hpp>
#include <sense/set.hpp>

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <vector>

namespace sense {

// At `state` (grid indices over the controller's state space) with the mode
// input `mode`: valid (in the domain), the deterministic action of that mode
// (if valid) and whether that mode advances at the state.
struct CodegenVector {
  std::size_t mode = 0;
  Element state;
  bool valid = false;
  bool advance = false;
  Element action;
};

// Every (domain state, mode) at which the mode has an action if there are at
// most `limit`, else a seeded uniform sample of `limit` of them (per mode in
// turn); then `outside` states outside the domain (fewer if hard to find).
SENSE_API std::vector<CodegenVector> codegen_vectors(const CodegenModel& model, std::size_t limit, std::size_t outside,
                                                     std::uint64_t seed);

// One step of a run of the mode logic: in register mode `mode_before` the
// state is applied; if valid, the mode becomes `mode_after` (advanced or not)
// and `action` is that mode's action; outside the domain the mode stays.
struct CodegenStep {
  Element state;
  std::size_t mode_before = 0;
  std::size_t mode_after = 0;
  bool valid = false;
  Element action;
};

// A seeded run of `steps` steps from mode 0 that advances about every other
// step where it can, with a few states outside the domain.
SENSE_API std::vector<CodegenStep> codegen_mode_sequence(const CodegenModel& model, std::size_t steps,
                                                         std::uint64_t seed);

// The expected-actions file (docs/codegen.md): for every domain state and
// register mode, the admissible actions after the mode logic, plus `outside`
// states outside the domain. Binary, one header line then fixed-size records.
// Returns the number of records.
SENSE_API std::size_t write_expected_actions(const CodegenModel& model, std::ostream& out, std::size_t outside,
                                             std::uint64_t seed);

}  // namespace sense

namespace sense {

// Every (mode, domain state, action) of the deterministic controller, the mode
// being the one after advancing; in mode order, states in index order.
SENSE_API void for_each_decision(const CodegenModel& model,
                                 const std::function<void(std::size_t, const Element&, const Element&)>& visit);
// Every (mode, domain state) at which the mode advances (dynamic controllers).
SENSE_API void for_each_advance(const CodegenModel& model,
                                const std::function<void(std::size_t, const Element&)>& visit);

}  // namespace sense
