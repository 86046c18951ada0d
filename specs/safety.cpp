// Specification `safety`: G safe (stay in the safe set, never enter an avoid set).
#include <sense/error.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/spec.hpp>

namespace {

class Safety final : public sense::Specification {
 public:
  std::string describe() const override {
    return "G safe: keep the plant state in the safe set and out of the avoid sets";
  }
  sense::SpecificationResult synthesize(const sense::SynthesisRequest& request, const sense::Options&,
                                        sense::Context&) const override {
    if (!request.targets.empty()) {
      throw sense::Error(
          "safety takes no targets: give the set to stay in with --safe and the sets to keep out of with --avoid");
    }
    if (!request.safe && request.avoid.empty()) {
      throw sense::Error("safety needs a safe set (--safe) or avoid sets (--avoid); without them every state is safe");
    }
    sense::SpecificationResult out{sense::solve_safety(request.game, sense::allowed_states(request)), {}};
    out.acceptance = {sense::Acceptance::Goal::stay, {}, request.avoid, request.safe};
    return out;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Safety, spec, "safety", "1.0", "G safe: stay in a safe set (maximal safe controller)")
