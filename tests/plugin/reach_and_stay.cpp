// A third-party specification: reach the targets' union and stay there forever
// (F G target), avoiding the avoid sets. Built from the engine's fixed points:
// the largest set inside the target the controller can keep the plant in
// (safety), then the layered reach to it; inside it the safety controller acts,
// outside it the reach controller. The acceptance condition is "eventually
// always in the target", which verify and simulate check without knowing this
// plugin. Built against the installed SDK alone (docs/writing-a-spec.md).
#include <sense/error.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/spec.hpp>

namespace {

class ReachAndStay final : public sense::Specification {
 public:
  std::string describe() const override { return "F G target: reach the targets and stay in them forever"; }

  sense::SpecificationResult synthesize(const sense::SynthesisRequest& request, const sense::Options&,
                                        sense::Context&) const override {
    if (request.targets.empty()) throw sense::Error("reach_and_stay needs a target (--target)");
    const sense::Game& game = request.game;
    const bdd allowed = sense::allowed_states(request);
    bdd target = bddfalse;
    for (const auto& [name, set] : request.targets) target |= game.lift(set);

    // Where the plant can be kept inside the target, and how.
    const sense::SynthesisResult stay = sense::solve_safety(game, allowed & target);
    // How to get there: its winning set is over the model's full state, which the
    // engine's fixed points take as a target as it is.
    sense::SynthesisResult go = sense::solve_reach(game, stay.winning, allowed);

    sense::SpecificationResult out;
    out.synthesis = go;
    const bdd inside = stay.winning;
    out.synthesis.modes[0].pairs = (inside & stay.modes[0].pairs) | (!inside & go.modes[0].pairs);
    out.synthesis.statistics.iterations += stay.statistics.iterations;
    out.acceptance = {sense::Acceptance::Goal::stay_eventually, request.targets, request.avoid, request.safe};
    return out;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(ReachAndStay, spec, "reach_and_stay", "0.1", "third-party test specification: F G target")
