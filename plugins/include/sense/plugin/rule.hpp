#pragma once
// The construction-rule plugin kind: turns a plant's symbolic model into the
// networked system's (DESIGN.md 4), in the partitioned form of NcsModel.
#include <sense/export.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/plugin.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sense {

class Context;
struct PlantModel;

struct ExpansionRequest {
  const PlantModel& plant;
  DelayBounds delays;  // checked by the host: all >= 1, min <= max
  // u0 as input-grid indices: the action the controller keeps while it has no
  // measurement (channel initialisation). Absent: the action is free then.
  std::optional<std::vector<std::uint64_t>> initial_input;
};

class SENSE_API Rule : public Plugin {
 public:
  ~Rule() override;
  PluginKind kind() const final { return PluginKind::rule; }
  virtual std::string describe() const = 0;
  // Throws sense::Error for delay bounds or options the rule does not support.
  virtual NcsModel expand(const ExpansionRequest& request, const Options& options, Context& context) const = 0;
};

}  // namespace sense
