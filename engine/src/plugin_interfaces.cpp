// Key functions of the plugin interfaces: their vtables and typeinfo live
// here, in libsense-engine.so, once for the host and all plugins.
#include <sense/plugin/plant.hpp>
#include <sense/plugin/plugin.hpp>
#include <sense/plugin/rule.hpp>

namespace sense {

Plugin::~Plugin() = default;
PlantEvaluator::~PlantEvaluator() = default;
Plant::~Plant() = default;
Rule::~Rule() = default;

}  // namespace sense
