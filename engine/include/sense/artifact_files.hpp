#pragma once
// Reading the artifacts of the pipeline, with messages that name the file and
// what was expected (an NCS model where a controller was given, ...), and the
// provenance chain: the files an artifact was made from.
#include <sense/archive.hpp>
#include <sense/controller.hpp>
#include <sense/export.hpp>
#include <sense/ncs_model.hpp>

#include <optional>
#include <string>

namespace sense {

struct NcsFile {
  Archive archive;
  NcsModel model;
};
struct ControllerFile {
  Archive archive;
  Controller controller;
};

SENSE_API NcsFile read_ncs(const std::string& path);

// A file an artifact names in its provenance (e.g. "ncs_file", "plant_file"):
// the path as recorded (relative to where the command that wrote it ran), or
// the file of that name beside `artifact` when the recorded path does not
// exist from here. Nothing when the provenance does not name one.
SENSE_API std::optional<std::string> recorded_file(const nlohmann::json& provenance, const char* key,
                                                   const std::string& artifact);
SENSE_API ControllerFile read_controller(const std::string& path);

}  // namespace sense
