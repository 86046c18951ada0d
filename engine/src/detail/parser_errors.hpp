#pragma once
// One line for a muparser error: its message without muparser's own 0-based position,
// then the 1-based position and the expression (problem files' expressions and conditions).
#include <fmt/format.h>
#include <muParser.h>

#include <string>

namespace sense::detail {

inline std::string parser_error_text(const mu::Parser::exception_type& e, const std::string& expr) {
  std::string message = e.GetMsg();
  if (const auto at = message.find(" found at position"); at != std::string::npos) message.erase(at);
  return fmt::format("{} at position {} of '{}'", message, e.GetPos() + 1, expr);
}

}  // namespace sense::detail
