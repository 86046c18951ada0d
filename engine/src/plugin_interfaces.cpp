// Key functions of the plugin interfaces: their vtables and typeinfo live
// here, in libsense-engine.so, once for the host and all plugins.
#include <sense/error.hpp>
#include <sense/plugin/backend.hpp>
#include <sense/plugin/plant.hpp>
#include <sense/plugin/plugin.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/plugin/spec.hpp>

namespace sense {

Plugin::~Plugin() = default;
PlantEvaluator::~PlantEvaluator() = default;
void PlantEvaluator::post_disturbed(const double*, const double*, const double*, double*) {
  throw Error("this plant cannot be simulated under a disturbance (its evaluator has no post_disturbed)");
}
Plant::~Plant() = default;
Rule::~Rule() = default;
Specification::~Specification() = default;
Backend::~Backend() = default;

bdd allowed_states(const SynthesisRequest& request) {
  bdd out = request.game.valid();
  if (request.safe) out &= request.game.lift(request.safe->second);
  for (const auto& [name, set] : request.avoid) out &= !request.game.lift(set);
  return out;
}

}  // namespace sense
