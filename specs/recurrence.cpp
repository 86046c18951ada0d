// Specification `recurrence`: GF target (visit the targets' union infinitely often).
#include <sense/error.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/spec.hpp>

namespace {

class Recurrence final : public sense::Specification {
 public:
  std::string describe() const override {
    return "GF target: visit the targets (their union) infinitely often, avoiding the avoid sets";
  }
  sense::SpecificationResult synthesize(const sense::SynthesisRequest& request, const sense::Options&,
                                        sense::Context&) const override {
    if (request.targets.empty()) throw sense::Error("recurrence needs a target (--target)");
    bdd target = bddfalse;
    std::string name;
    for (const auto& [n, set] : request.targets) {
      target |= request.game.lift(set);
      name += (name.empty() ? "" : "|") + n;
    }
    sense::SpecificationResult out{
        sense::solve_recurrence(request.game, {target}, {name}, sense::allowed_states(request)), {}};
    // One target: the union (verify checks GF of it).
    sense::Set united = request.targets.front().second;
    for (const auto& [n, set] : request.targets) united = united | set;
    out.acceptance = {sense::Acceptance::Goal::visit_each, {{name, united}}, request.avoid, request.safe};
    return out;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Recurrence, spec, "recurrence", "1.0", "GF target: visit a target set infinitely often")
