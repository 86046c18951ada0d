#include <sense/error.hpp>
#include <sense/grid.hpp>
#include <sense/text_values.hpp>

#include <fmt/format.h>

#include <charconv>
#include <cmath>

namespace sense {

std::string values_text(const std::vector<double>& values) {
  std::string out;
  for (double v : values) out += (out.empty() ? "" : ", ") + format_value(v);
  return "(" + out + ")";
}

std::vector<double> parse_numbers(std::string_view text, std::string_view option) {
  std::vector<double> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    std::string_view item =
        text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    double value = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size() || !std::isfinite(value)) {
      throw Error(fmt::format("{}: '{}' is not a comma-separated list of numbers", option, text), ErrorCategory::usage);
    }
    out.push_back(value);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<std::string> split(std::string_view text, char separator) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t at = text.find(separator, start);
    const std::string_view part =
        text.substr(start, at == std::string_view::npos ? std::string_view::npos : at - start);
    if (!part.empty()) out.emplace_back(part);
    if (at == std::string_view::npos) break;
    start = at + 1;
  }
  return out;
}

}  // namespace sense
