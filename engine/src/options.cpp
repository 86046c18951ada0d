#include <sense/error.hpp>
#include <sense/plugin/options.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>

namespace sense {
namespace {

std::string_view type_name(const OptionValue& v) {
  switch (v.index()) {
    case 0: return "number";
    case 1: return "integer";
    case 2: return "boolean";
    case 3: return "text";
    default: return "list of numbers";
  }
}

bool parse_double(std::string_view s, double& out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return !s.empty() && ec == std::errc() && end == s.data() + s.size() && std::isfinite(out);
}

// Converts `v` to the schema's type, or throws.
OptionValue coerce(const OptionSpec& spec, const OptionValue& v, std::string_view owner) {
  auto fail = [&]() -> OptionValue {
    throw Error(fmt::format("{}: option '{}' must be {} (got {} '{}')", owner, spec.name, to_string(spec.type),
                            type_name(v), to_string(v)));
  };
  const std::string* text = std::get_if<std::string>(&v);
  switch (spec.type) {
    case OptionType::number:
      if (const auto* d = std::get_if<double>(&v)) return *d;
      if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
      if (double d; text && parse_double(*text, d)) return d;
      return fail();
    case OptionType::integer:
      if (const auto* i = std::get_if<std::int64_t>(&v)) return *i;
      if (text) {
        std::int64_t i = 0;
        const auto [end, ec] = std::from_chars(text->data(), text->data() + text->size(), i);
        if (!text->empty() && ec == std::errc() && end == text->data() + text->size()) return i;
      }
      return fail();
    case OptionType::boolean:
      if (const auto* b = std::get_if<bool>(&v)) return *b;
      if (text && (*text == "true" || *text == "yes" || *text == "1")) return true;
      if (text && (*text == "false" || *text == "no" || *text == "0")) return false;
      return fail();
    case OptionType::text:
      if (text) {
        if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), *text) == spec.choices.end()) {
          std::string allowed;
          for (const std::string& c : spec.choices) allowed += (allowed.empty() ? "" : ", ") + c;
          throw Error(fmt::format("{}: option '{}' must be one of {} (got '{}')", owner, spec.name, allowed, *text),
                      ErrorCategory::usage);
        }
        return *text;
      }
      return fail();
    case OptionType::numbers:
      if (const auto* l = std::get_if<std::vector<double>>(&v)) return *l;
      if (const auto* d = std::get_if<double>(&v)) return std::vector<double>{*d};
      if (const auto* i = std::get_if<std::int64_t>(&v)) return std::vector<double>{static_cast<double>(*i)};
      if (text) {
        std::vector<double> out;
        std::size_t start = 0;
        while (true) {
          const std::size_t comma = text->find(',', start);
          double d = 0;
          if (!parse_double(
                  std::string_view(*text).substr(start, comma == std::string::npos ? std::string::npos : comma - start),
                  d))
            return fail();
          out.push_back(d);
          if (comma == std::string::npos) break;
          start = comma + 1;
        }
        return out;
      }
      return fail();
  }
  return fail();
}

}  // namespace

std::string_view to_string(OptionType t) {
  switch (t) {
    case OptionType::number: return "a number";
    case OptionType::integer: return "an integer";
    case OptionType::boolean: return "true or false";
    case OptionType::text: return "text";
    case OptionType::numbers: return "a list of numbers";
  }
  return "?";
}

std::string to_string(const OptionValue& v) {
  struct Visitor {
    std::string operator()(double d) const { return fmt::format("{}", d); }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(const std::string& s) const { return s; }
    std::string operator()(const std::vector<double>& l) const {
      std::string out;
      for (double d : l) out += (out.empty() ? "" : ",") + fmt::format("{}", d);
      return out;
    }
  };
  return std::visit(Visitor{}, v);
}

Options Options::validate(const std::vector<OptionSpec>& schema, const std::map<std::string, OptionValue>& given,
                          std::string_view owner) {
  Options out;
  for (const auto& [name, value] : given) {
    const OptionSpec* spec = nullptr;
    for (const OptionSpec& s : schema) {
      if (s.name == name) spec = &s;
    }
    if (!spec) {
      std::string known;
      for (const OptionSpec& s : schema) known += (known.empty() ? "" : ", ") + s.name;
      throw Error(fmt::format("{}: unknown option '{}' ({})", owner, name,
                              known.empty() ? "it takes no options" : "its options: " + known));
    }
    out.values_[name] = coerce(*spec, value, owner);
  }
  for (const OptionSpec& s : schema) {
    if (out.values_.count(s.name)) continue;
    if (s.required) throw Error(fmt::format("{}: option '{}' is required ({})", owner, s.name, s.help));
    out.values_[s.name] = coerce(s, s.default_value, owner);
  }
  return out;
}

bool Options::has(std::string_view name) const { return values_.find(name) != values_.end(); }

const OptionValue& Options::at(std::string_view name) const {
  const auto it = values_.find(name);
  if (it == values_.end())
    throw Error(fmt::format("internal: option '{}' is not in the schema", name), ErrorCategory::internal);
  return it->second;
}

double Options::number(std::string_view name) const { return std::get<double>(at(name)); }
std::int64_t Options::integer(std::string_view name) const { return std::get<std::int64_t>(at(name)); }
bool Options::boolean(std::string_view name) const { return std::get<bool>(at(name)); }
const std::string& Options::text(std::string_view name) const { return std::get<std::string>(at(name)); }
const std::vector<double>& Options::numbers(std::string_view name) const {
  return std::get<std::vector<double>>(at(name));
}

}  // namespace sense
