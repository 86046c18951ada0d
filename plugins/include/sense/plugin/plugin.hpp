#pragma once
// The base of every plugin object. Kind-specific interfaces (plant.hpp, and
// the rule, spec and backend interfaces) derive from it; their vtables and
// typeinfo live in libsense-engine.so, so dynamic_cast works across plugins.
#include <sense/export.hpp>
#include <sense/plugin/abi.hpp>
#include <sense/plugin/options.hpp>

#include <memory>
#include <vector>

namespace sense {

class SENSE_API Plugin {
 public:
  virtual ~Plugin();
  virtual PluginKind kind() const = 0;
  // The options this plugin understands (merged into --help).
  virtual std::vector<OptionSpec> options() const { return {}; }
  // The shared object the plugin's code lives in (set by the registry; empty for
  // objects of the engine). Objects a plugin hands out keep it loaded with this.
  const std::shared_ptr<const void>& library() const noexcept { return library_; }

 private:
  friend class PluginRegistry;
  std::shared_ptr<const void> library_;
};

}  // namespace sense
