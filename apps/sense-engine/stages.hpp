#pragma once
// The CLI's side of the pipeline stages (sense/pipeline.hpp): their summaries as
// text tables, the coverage picture, KEY=VALUE options.
#include <sense/controller.hpp>
#include <sense/pipeline.hpp>
#include <sense/plugin/options.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sense::cli {

std::string abstract_table(const nlohmann::json& summary);
std::string expand_table(const nlohmann::json& summary);
std::string synthesize_table(const nlohmann::json& summary);

// The coverage picture of a controller over axes (ax, ay) of x1 (command_coverage.cpp).
struct CoveragePicture {
  std::string terminal, legend, svg;
  std::uint64_t cells = 0, free_cells = 0, winning_cells = 0;
  bool from_initial = false;  // winning = from the initial NCS state of each x0
};
CoveragePicture coverage_picture(const Controller& controller, std::size_t ax, std::size_t ay,
                                 std::optional<std::size_t> mode);

// "KEY=VALUE" options of --rule-option / --spec-option.
std::map<std::string, OptionValue> key_values(const std::vector<std::string>& given, const char* option);

}  // namespace sense::cli
