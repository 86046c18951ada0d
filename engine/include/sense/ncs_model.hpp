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
#include <sense/delay_bounds.hpp>
#include <sense/export.hpp>
#include <sense/layout.hpp>
#include <sense/ncs_structure.hpp>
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

// The model: its structure (slots, roles, closed-loop semantics; ncs_structure.hpp) and its BDDs.
class SENSE_API NcsModel : public NcsStructure {
 public:
  std::shared_ptr<const Layout> layout;
  std::vector<bdd> valid_parts;  // C as a conjunction of parts, over the state (never conjoined
      // by the rules: chains of several slots are large as one BDD)
  bdd step;  // G, over the state, the action and the fresh next slots;
      // valid codes on the action and fresh slots (C has the rest)
  std::optional<Count> state_count;  // set by rules that count explicitly (chain sums)
  std::optional<Count> transition_count;
  std::optional<Count> valid_transition_count;  // raw-code models: the count over valid codes

  bdd valid() const;  // C, conjoined (may be large for many slots)
  Space state_space() const;  // current copies of `state`
  Space step_space() const;  // state, action, next copies of `fresh`
  Space full_space() const;  // state, action, next copies of `state`

  Count states() const;  // |C|: the rule's count, else counted on C
  Count transitions() const;  // |R|: the rule's count, else |C ∧ G| (σ is a function of (s, a))
  Count states_symbolic() const;
  Count transitions_symbolic() const;
  // Over valid codes (grid points) only: transitions() for ordinary models; for
  // raw-code models (SENSE compat) the part of their relation on valid codes.
  Count valid_transitions() const;
  std::size_t nodes() const;  // nodes of C and G together

  bdd shift_constraint() const;  // [s'_shift = σ(s, a)]
  bdd monolithic() const;  // C ∧ G ∧ shift
  Relation relation() const;  // the monolithic relation (not for raw-code models)

  // The controllable predecessor on the partitioned form (DESIGN.md 5):
  //   pre(Z) = C ∧ (∃s'_fresh. G) ∧ ∀s'_fresh. (G → Z[s'_shift := σ(s, a)])
  // Z is renamed (fresh slots to their next copies, shifted slots to their
  // sources) instead of quantifying over the copied slots; only the fresh next
  // slots are quantified. Returns the state-action pairs (over state, input)
  // whose successors all lie in Z, and that have one.
  Set pre_pairs(const Set& z) const;
  Space pair_space() const;  // state, action

  // A plant set S as a set of plant states on the plant_state slot (space
  // {x1}); the NCS states it stands for are {s ∈ C : x1 ∈ S}. A set over
  // several slots (a product specification's, over aut and x1) is moved slot
  // by slot to the slots of the same names.
  Set lift(const Set& plant_set) const;
  // The initial states: every slot at its declared initial value (x0, u0 or a
  // code; for the prolonged family (x0, q, ..., q, u0, ..., u0, maximal delays)),
  // within C. x0 and u0 as grid indices.
  Set initial(const std::vector<std::uint64_t>& x0, const std::vector<std::uint64_t>& u0) const;
};

// What the host does with a rule's model (rules never do it themselves):
// records the rule's name and version and the delays it was asked for, and
// checks the structure against the layout. A mismatch is the rule's bug: a
// sense::Error (input) naming the rule and pointing to docs/writing-a-rule.md.
SENSE_API void record_expansion(NcsModel& model, std::string rule, std::string version, const DelayBounds& delays);

// The initial states of a structure without C: every slot at its declared
// initial value, the plant_state slot of age 0 in `x0` (a BDD over it). Slots
// starting at u0 are left free when `u0` is absent.
SENSE_API bdd initial_values(const NcsStructure& structure, const Layout& layout, const bdd& x0,
                             const std::optional<std::vector<std::uint64_t>>& u0);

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
  mutable std::shared_ptr<const bdd> projection;  // ∃u F, cached by chain_link()
  std::shared_ptr<const PlantBoxes> boxes;  // successor boxes, when the abstraction gave them
  mutable std::shared_future<std::shared_ptr<const PlantGraph>> pending_graph = {};  // prefetch_plant_graph()
};
// Reads the section "boxes" too when the file has it (checked against |F|).
SENSE_API PlantModel plant_model_from(const Archive& archive);
SENSE_API PlantModel plant_model_of(const PlantAbstraction& abstraction, double tau);

}  // namespace sense
