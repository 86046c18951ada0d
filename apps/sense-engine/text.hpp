#pragma once
// Parsing of command-line values and plain-text tables for the CLI.
#include <string>
#include <string_view>
#include <vector>

namespace sense::cli {

// "1,2.5,-3" -> {1, 2.5, -3}; throws sense::Error(usage) naming `option`.
std::vector<double> parse_numbers(std::string_view text, std::string_view option);

// "a:b:c" -> {"a", "b", "c"}, empty parts dropped.
std::vector<std::string> split(std::string_view text, char separator);

// Columns padded to their widest cell, two spaces apart, each line indented.
std::string table(const std::vector<std::vector<std::string>>& rows, std::string_view indent = "  ");

}  // namespace sense::cli
