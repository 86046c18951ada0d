#pragma once
// The code-generation plugin kind (DESIGN.md 7): turns a determinised
// controller (CodegenModel: the state encoding and the boolean functions as a
// shared netlist) into source files a user compiles or simulates. The host
// (sense-engine codegen) checks the name and the output folder and writes the
// files; a backend only returns their contents.
#include <sense/codegen_model.hpp>
#include <sense/remote_controller.hpp>
#include <sense/export.hpp>
#include <sense/plugin/plugin.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace sense {

struct BackendRequest {
  const CodegenModel& model;
  std::string name;  // the prefix of every generated identifier and file; a valid identifier
  std::string source;  // the controller file, for comments
  bool force = false;  // the user accepts outputs beyond the backend's size limits
  std::size_t vectors = 20000;  // test-bench size: all domain states up to this many, else a sample
  std::uint64_t seed = 1;  // of the samples
  // Says something to the user before the files are written (e.g. a table's size).
  std::function<void(const std::string&)> report = [](const std::string&) {};
  // The complete remote controller (remote_controller.hpp), for backends that emit it
  // (emits_remote_controller) when the controller's model declares how its closed loop runs.
  const RemoteController* remote = nullptr;
};

struct GeneratedFile {
  std::string name;  // relative to the output folder
  std::string contents;
};

class SENSE_API Backend : public Plugin {
 public:
  ~Backend() override;
  PluginKind kind() const final { return PluginKind::backend; }
  virtual std::string describe() const = 0;
  // Whether generate() writes the remote controller when the request has one.
  virtual bool emits_remote_controller() const { return false; }
  // How its remote controller tracks the model's states (one_state: the host adds the
  // deduction functions, RemoteController::tracking).
  virtual RemoteTracking remote_tracking() const { return RemoteTracking::belief_set; }
  // Throws sense::Error for controllers or options it cannot serve.
  virtual std::vector<GeneratedFile> generate(const BackendRequest& request, const Options& options) const = 0;
};

}  // namespace sense
