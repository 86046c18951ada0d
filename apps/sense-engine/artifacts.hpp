#pragma once
// Reading the artifacts the commands take, with messages that name the file
// and what was expected (an NCS model where a controller was given, ...).
#include <sense/archive.hpp>
#include <sense/controller.hpp>
#include <sense/ncs_model.hpp>

#include <string>

namespace sense::cli {

struct NcsFile {
  Archive archive;
  NcsModel model;
};
struct ControllerFile {
  Archive archive;
  Controller controller;
};

NcsFile read_ncs(const std::string& path);
ControllerFile read_controller(const std::string& path);

}  // namespace sense::cli
