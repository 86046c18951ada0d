#pragma once
// NcsModel: a networked system's symbolic model in the partitioned form of
// DESIGN.md 4.0,
//   R(s, a, s') = C(s) ∧ G(s, a, s'_fresh) ∧ [s'_shift = σ(s, a)],
// with C the valid states (coherent chains, channel initialisation, valid
// codes), G the constraint on the fresh next slots (the plant step) and σ a
// renaming that copies current slots and the action into the shifted next
// slots. Rules build it; the engine stores it in this form and builds the
// monolithic relation only on request.
#include <sense/archive.hpp>
#include <sense/bdd.hpp>
#include <sense/count.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>
#include <sense/relation.hpp>
#include <sense/set.hpp>

#include <nlohmann/json.hpp>

#include <future>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sense {

struct DelayBounds {
  int sc_min = 1, sc_max = 1;  // sensor-to-controller (state slots N = sc_max)
  int ca_min = 1, ca_max = 1;  // controller-to-actuator (input slots M = ca_max)
};

// "N,M" (constant delays) or "Nmin:Nmax,Mmin:Mmax" (ranges), in sampling
// periods; every bound at least 1 and min <= max. `what` names the source in
// messages (e.g. "--delays"). Throws sense::Error.
SENSE_API DelayBounds parse_delay_bounds(std::string_view text, std::string_view what);

class SENSE_API NcsModel {
 public:
  std::shared_ptr<const Layout> layout;
  std::vector<std::size_t> state;     // slots of the NCS state, in layout order
  std::size_t input = 0;              // the action (the relation's label)
  std::vector<std::size_t> fresh;     // slots whose next copy G constrains
  std::vector<std::pair<std::size_t, std::size_t>> shift;  // (source slot, target slot): target' := source
  std::size_t plant_state = 0;        // x1: the current plant state, where plant sets are lifted
  std::vector<std::size_t> x_slots;   // x1..xN
  std::vector<std::size_t> q_slots;   // the "no packet yet" flag of x_slots[i + q_offset]
  std::size_t q_offset = 1;           // 1: flags for x2..xN; 0 (SENSE compat): flags for x1..xN
  std::vector<std::size_t> u_slots;   // u1..uM
  std::vector<std::size_t> delay_slots;  // delay variables (time-varying rules)
  std::vector<bdd> valid_parts;       // C as a conjunction of parts, over the state (never conjoined
                                      // by the rules: chains of several slots are large as one BDD)
  bdd step;                           // G, over the state, the action and the fresh next slots;
                                      // valid codes on the action and fresh slots (C has the rest)
  bool raw_codes = false;             // count over all codes, not only grid points (SENSE compat)
  // Every successor of a valid state is valid (C(s) ∧ G ∧ σ implies C(s')). The
  // built-in rules guarantee it by construction; synthesis then iterates on the
  // slots that drive the future only (Game, DESIGN.md 5).
  bool closed = false;
  std::optional<Count> state_count;       // set by rules that count explicitly (chain sums)
  std::optional<Count> transition_count;
  std::optional<Count> valid_transition_count;  // raw-code models: the count over valid codes
  std::string rule;
  DelayBounds delays;

  bdd valid() const;                  // C, conjoined (may be large for many slots)
  Space state_space() const;          // current copies of `state`
  Space step_space() const;           // state, action, next copies of `fresh`
  Space full_space() const;           // state, action, next copies of `state`

  Count states() const;               // |C|: the rule's count, else counted on C
  Count transitions() const;          // |R|: the rule's count, else |C ∧ G| (σ is a function of (s, a))
  Count states_symbolic() const;
  Count transitions_symbolic() const;
  // Over valid codes (grid points) only: transitions() for ordinary models; for
  // raw-code models (SENSE compat) the part of their relation on valid codes.
  Count valid_transitions() const;
  std::size_t nodes() const;          // nodes of C and G together

  bdd shift_constraint() const;       // [s'_shift = σ(s, a)]
  bdd monolithic() const;             // C ∧ G ∧ shift
  Relation relation() const;          // the monolithic relation (not for raw-code models)

  // The controllable predecessor on the partitioned form (DESIGN.md 5):
  //   pre(Z) = C ∧ (∃s'_fresh. G) ∧ ∀s'_fresh. (G → Z[s'_shift := σ(s, a)])
  // Z is renamed (fresh slots to their next copies, shifted slots to their
  // sources) instead of quantifying over the copied slots; only the fresh next
  // slots are quantified. Returns the state-action pairs (over state, input)
  // whose successors all lie in Z, and that have one.
  Set pre_pairs(const Set& z) const;
  Space pair_space() const;           // state, action

  // A plant set S as a set of current plant states x1 (space {x1}); the NCS
  // states it stands for are {s ∈ C : x1 ∈ S}.
  Set lift(const Set& plant_set) const;
  // The initial states (x0, q, ..., q, u0, ..., u0, maximal delays), as grid indices.
  Set initial(const std::vector<std::uint64_t>& x0, const std::vector<std::uint64_t>& u0) const;

  nlohmann::json structure() const;   // the fields above (but the BDDs), for the archive
};

// Payloads: "valid:0", "valid:1", ... (the parts of C), "step" (G), optionally
// "monolithic" (the relation given, normally model.monolithic()), then `sets` as named.
SENSE_API Archive ncs_archive(const NcsModel& model, const nlohmann::json& provenance,
                              const std::vector<std::pair<std::string, Set>>& sets,
                              const std::optional<bdd>& monolithic = std::nullopt);
SENSE_API NcsModel ncs_model_from(const Archive& archive);

// The plant part of a plant archive.
struct PlantAbstraction;
struct PlantBoxes;
struct PlantGraph;
struct PlantModel {
  std::shared_ptr<const Layout> layout;  // slots x (with x'), u
  Relation transitions;
  Set states;
  std::vector<std::pair<std::string, Set>> sets;  // "set:<name>" payloads, without the prefix
  double tau = 0;
  mutable std::shared_ptr<const PlantGraph> graph;  // plant_graph() caches it here
  mutable std::shared_ptr<const bdd> projection;    // ∃u F, cached by chain_link()
  std::shared_ptr<const PlantBoxes> boxes;          // successor boxes, when the abstraction gave them
  mutable std::shared_future<std::shared_ptr<const PlantGraph>> pending_graph = {};  // prefetch_plant_graph()
};
// Reads the section "boxes" too when the file has it (checked against |F|).
SENSE_API PlantModel plant_model_from(const Archive& archive);
SENSE_API PlantModel plant_model_of(const PlantAbstraction& abstraction, double tau);

}  // namespace sense
