// Specification `generalized_recurrence`: GF T1 ∧ … ∧ GF TK, a dynamic
// controller with one mode per target (mode k drives to Tk inside the final
// winning set and advances to k+1 there).
#include <sense/error.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/spec.hpp>

namespace {

class GeneralizedRecurrence final : public sense::Specification {
 public:
  std::string describe() const override {
    return "GF T1 and ... and GF TK: visit every target infinitely often, avoiding the avoid sets (K modes)";
  }
  sense::SpecificationResult synthesize(const sense::SynthesisRequest& request, const sense::Options&,
                                        sense::Context&) const override {
    if (request.targets.empty()) throw sense::Error("generalized_recurrence needs targets (--target, one per mode)");
    std::vector<bdd> targets;
    std::vector<std::string> names;
    for (const auto& [name, set] : request.targets) {
      targets.push_back(request.game.lift(set));
      names.push_back(name);
    }
    sense::SpecificationResult out{
        sense::solve_recurrence(request.game, targets, names, sense::allowed_states(request)), {}};
    out.acceptance = {sense::Acceptance::Goal::visit_each, request.targets, request.avoid, request.safe};
    return out;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(GeneralizedRecurrence, spec, "generalized_recurrence", "1.0",
                      "GF T1 and ... and GF TK: visit every target infinitely often (dynamic controller, K modes)")
