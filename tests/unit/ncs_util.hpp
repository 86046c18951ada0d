#pragma once
// Helpers of the unit tests that expand plants with the built-in rule plugins.
#include <sense/context.hpp>
#include <sense/controller.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/synthesis.hpp>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sense::test {

inline const PluginRegistry& registry() {
  static const PluginRegistry r;
  return r;
}

// The NCS model of `plant` by rule `rule` (a plugin of the build tree).
inline NcsModel expand(const PlantModel& plant, const std::string& rule, DelayBounds d,
                       std::optional<std::vector<std::uint64_t>> u0 = std::nullopt,
                       std::map<std::string, OptionValue> options = {}) {
  const auto r = registry().create_as<Rule>(PluginKind::rule, rule);
  NcsModel m = r->expand({plant, d, u0}, Options::validate(r->options(), options, rule), Context::get());
  record_expansion(m, rule, "test", d);
  return m;
}

inline DelayBounds constant(int n, int m) { return {n, n, m, m}; }

// The controller of a synthesis result on `m`, as `synthesize` writes it (without provenance).
inline Controller make_controller(const NcsModel& m, const SynthesisResult& r, Acceptance spec) {
  return controller_of(m, r, "test", std::move(spec));
}

}  // namespace sense::test
