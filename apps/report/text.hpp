#pragma once
// Plain-text tables for the CLI (values are parsed by sense/text_values.hpp).
#include <sense/text_values.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace sense::cli {

// Columns padded to their widest cell, two spaces apart, each line indented.
std::string table(const std::vector<std::vector<std::string>>& rows, std::string_view indent = "  ");

}  // namespace sense::cli
