#pragma once
// Values as people type them: comma-separated numbers, separated lists.
#include <sense/export.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace sense {

// "1,2.5,-3" -> {1, 2.5, -3}; throws sense::Error(usage) naming `what` (an option, a key).
SENSE_API std::vector<double> parse_numbers(std::string_view text, std::string_view what);

// {1, 2.5} -> "(1, 2.5)": values in messages and tables (format_value: 12 significant digits).
SENSE_API std::string values_text(const std::vector<double>& values);

// "a:b:c" -> {"a", "b", "c"}, empty parts dropped.
SENSE_API std::vector<std::string> split(std::string_view text, char separator);

}  // namespace sense
