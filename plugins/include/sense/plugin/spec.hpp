#pragma once
// The specification plugin kind (DESIGN.md 5): runs a fixed point on an NCS
// model's game and returns the winning states and the controller's modes.
// The engine's fixed points (sense/synthesis.hpp) are the building blocks.
#include <sense/controller.hpp>
#include <sense/export.hpp>
#include <sense/game.hpp>
#include <sense/plugin/plugin.hpp>
#include <sense/synthesis.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sense {

class Context;

// Sets are plant sets lifted to the model's current plant state x1 (space
// {x1}, NcsModel::lift), by name; the host has checked that none is empty.
struct SynthesisRequest {
  const Game& game;
  std::vector<std::pair<std::string, Set>> targets;
  std::vector<std::pair<std::string, Set>> avoid;
  std::optional<std::pair<std::string, Set>> safe;
};

struct SpecificationResult {
  SynthesisResult synthesis;
  Acceptance acceptance;  // what the controller enforces, for verify
};

class SENSE_API Specification : public Plugin {
 public:
  ~Specification() override;
  PluginKind kind() const final { return PluginKind::spec; }
  virtual std::string describe() const = 0;
  // Throws sense::Error for sets or options the specification cannot use.
  virtual SpecificationResult synthesize(const SynthesisRequest& request, const Options& options,
                                         Context& context) const = 0;
};

// The states a run may visit: C, inside the safe set (if any), outside every avoid set.
SENSE_API bdd allowed_states(const SynthesisRequest& request);

}  // namespace sense
