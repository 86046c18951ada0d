#pragma once
// Plugin options: each plugin declares a schema; the host checks what the
// user gave (problem file, command line) against it, fills in defaults and
// rejects unknown options before the plugin sees them.
#include <sense/export.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace sense {

enum class OptionType { number, integer, boolean, text, numbers };

using OptionValue = std::variant<double, std::int64_t, bool, std::string, std::vector<double>>;

struct OptionSpec {
  OptionSpec() = default;
  OptionSpec(std::string name_, OptionType type_, OptionValue default_value_, std::string help_, bool required_ = false,
             std::vector<std::string> choices_ = {})
      : name(std::move(name_)),
        type(type_),
        default_value(std::move(default_value_)),
        help(std::move(help_)),
        required(required_),
        choices(std::move(choices_)) {}

  std::string name;
  OptionType type = OptionType::number;
  OptionValue default_value;  // used when the user gives none
  std::string help;
  bool required = false;
  std::vector<std::string> choices;  // text options: the only values allowed (empty: any)
};

class SENSE_API Options {
 public:
  Options() = default;
  // Checks `given` against `schema` (types, unknown names, required ones) and
  // fills in defaults. `owner` names the plugin in messages. Integers are
  // accepted where numbers are expected, and text is parsed by type (for
  // command-line key=value options).
  static Options validate(const std::vector<OptionSpec>& schema, const std::map<std::string, OptionValue>& given,
                          std::string_view owner);

  bool has(std::string_view name) const;
  double number(std::string_view name) const;
  std::int64_t integer(std::string_view name) const;
  bool boolean(std::string_view name) const;
  const std::string& text(std::string_view name) const;
  const std::vector<double>& numbers(std::string_view name) const;
  const std::map<std::string, OptionValue, std::less<>>& values() const noexcept { return values_; }

 private:
  const OptionValue& at(std::string_view name) const;
  std::map<std::string, OptionValue, std::less<>> values_;
};

SENSE_API std::string to_string(const OptionValue& v);
SENSE_API std::string_view to_string(OptionType t);

}  // namespace sense
