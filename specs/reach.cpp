// Specification `reach`: F target (the union of the targets), avoiding the
// avoid sets and staying in the safe set on the way.
#include <sense/error.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/spec.hpp>

#include <cstdint>

namespace {

class Reach final : public sense::Specification {
 public:
  std::vector<sense::OptionSpec> options() const override {
    return {
        {"horizon", sense::OptionType::integer, std::int64_t{0}, "reach within this many steps (0: no bound)", false}};
  }
  std::string describe() const override {
    return "F target: reach the targets (their union) in finitely many steps, avoiding the avoid sets on the way";
  }
  sense::SpecificationResult synthesize(const sense::SynthesisRequest& request, const sense::Options& options,
                                        sense::Context&) const override {
    if (request.targets.empty()) throw sense::Error("reach needs a target (--target)");
    const std::int64_t horizon = options.integer("horizon");
    if (horizon < 0) throw sense::Error("spec option horizon must be at least 0");
    bdd target = bddfalse;
    for (const auto& [name, set] : request.targets) target |= request.game.lift(set);
    const std::size_t steps = horizon == 0 ? SIZE_MAX : static_cast<std::size_t>(horizon);
    sense::SpecificationResult out{sense::solve_reach(request.game, target, sense::allowed_states(request), steps), {}};
    out.acceptance = {sense::Acceptance::Goal::reach, request.targets, request.avoid, request.safe};
    return out;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Reach, spec, "reach", "1.0", "F target: reach a target set, optionally avoiding sets (layered)")
