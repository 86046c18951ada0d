// Specification `persistence`: FG target (eventually stay in the targets' union forever).
#include <sense/error.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/spec.hpp>

namespace {

class Persistence final : public sense::Specification {
 public:
  std::string describe() const override {
    return "FG target: eventually stay in the targets (their union) forever, avoiding the avoid sets";
  }
  sense::SpecificationResult synthesize(const sense::SynthesisRequest& request, const sense::Options&,
                                        sense::Context&) const override {
    if (request.targets.empty()) throw sense::Error("persistence needs a target (--target)");
    bdd target = bddfalse;
    for (const auto& [name, set] : request.targets) target |= request.game.lift(set);
    sense::SpecificationResult out{sense::solve_persistence(request.game, target, sense::allowed_states(request)), {}};
    out.acceptance = {sense::Acceptance::Goal::stay_eventually, request.targets, request.avoid, request.safe};
    return out;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Persistence, spec, "persistence", "1.0", "FG target: eventually stay in a target set forever")
