#pragma once
// What the remote controller cannot tell apart (DESIGN.md 4.4): the hidden
// fresh slots of a model along which one step branches while everything the
// controller observes of the successor is the same. A model without such
// slots keeps the controller's belief one state from a known start (the
// `information` rule, or `prolonged` on a deterministic abstraction); with
// them, a controller synthesized on the full state may read what no remote
// controller knows (`prolonged` on a nondeterministic abstraction, the delay
// slots of `time_varying`), and synthesize and verify say so.
#include <sense/export.hpp>
#include <sense/ncs_model.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace sense {

// The hidden fresh slots along which some step of G branches with the same
// observed successor slots, in the order of m.fresh; empty without execution
// semantics (nothing is known about what is observed).
SENSE_API std::vector<std::size_t> hidden_branching_slots(const NcsModel& m);

// The hidden fresh slots no step reads (neither G nor the shift depends on their current
// value): what the specification is checked on and nothing else, e.g. the plant state of
// `information` under lost measurements. Branching along them leaves the successors of every
// consistent state alike, so the controller's choices cannot depend on them (only the
// specification's sets do, and every consistent value must meet those).
SENSE_API std::vector<std::size_t> unread_hidden_slots(const NcsModel& m);

// hidden_branching_slots without the unread ones: the slots a controller could read that a
// remote controller cannot observe.
SENSE_API std::vector<std::size_t> unobservable_slots(const NcsModel& m);

// The warning synthesize and verify print for such a model (unobservable_slots), or nothing.
SENSE_API std::optional<std::string> unobservable_state_warning(const NcsModel& m);

}  // namespace sense
