// Backend `cpp`: the controller's boolean functions as C++17 (a header and a
// source file) in a namespace named after the prefix, with std::array types
// and std::optional results; one function per netlist node, or a node table
// for large netlists, as in `c`.
#include "common/emit.hpp"
#include "common/netlist_form.hpp"
#include "common/remote_c.hpp"

#include <sense/plugin/backend.hpp>
#include <sense/plugin/register.hpp>

#include <fmt/format.h>

namespace sense::backends {
namespace {

std::size_t words_for(std::size_t bits) { return bits == 0 ? 1 : (bits + 31) / 32; }

std::string ref(BooleanNetlist::Ref r) {
  if (r == BooleanNetlist::zero) return "false";
  if (r == BooleanNetlist::one) return "true";
  return fmt::format("n{}(b)", BooleanNetlist::node_index(r));
}

template <class F>
std::string list(const std::vector<CodegenAxis>& axes, F f) {
  std::string s;
  for (std::size_t i = 0; i < axes.size(); ++i) s += (i ? ", " : "") + f(axes[i]);
  return "{" + s + "}";
}

std::vector<CodegenAxis> state_axes(const CodegenModel& m) {
  std::vector<CodegenAxis> out;
  for (const CodegenField& f : m.fields) {
    for (const CodegenAxis& a : m.slots[f.slot].axes) out.push_back(a);
  }
  return out;
}

std::string header(const CodegenModel& m, const std::string& name, const std::string& source) {
  std::string h = fmt::format("// {}.hpp: the controller as C++ code (backend cpp).\n", name);
  h += commented(interface_lines(m, source), "//");
  h +=
      "#pragma once\n\n#include <array>\n#include <cstddef>\n#include <cstdint>\n#include <optional>\n#include <string_view>\n\n";
  h += fmt::format("namespace {} {{\n\n", name);
  h += fmt::format("inline constexpr std::size_t fields = {};        // state slots a user gives (q flags folded in)\n",
                   m.fields.size());
  h += fmt::format("inline constexpr std::size_t state_values = {};  // their values, slot by slot, axis by axis\n",
                   m.state_values);
  h += fmt::format("inline constexpr std::size_t action_values = {};\n", m.action_axes.size());
  h += fmt::format("inline constexpr std::uint64_t actions = {};     // flat action indices 0 .. actions-1\n",
                   m.action_points);
  h += fmt::format("inline constexpr unsigned modes = {};\n", m.modes);
  h += fmt::format("inline constexpr std::size_t state_bits = {}, mode_bits = {}, action_bits = {};\n", m.state_bits,
                   m.mode_bits, m.action_bits);
  h += fmt::format("inline constexpr std::size_t words = {};         // 32-bit words of the encoded state and mode\n\n",
                   words_for(m.input_bits()));
  std::string names, offsets, waits;
  for (std::size_t i = 0; i < m.fields.size(); ++i) {
    names += fmt::format("{}\"{}\"", i ? ", " : "", m.slots[m.fields[i].slot].name);
    offsets += fmt::format("{}{}", i ? ", " : "", m.fields[i].first_value);
    waits += fmt::format("{}{}", i ? ", " : "", m.fields[i].can_wait ? "true" : "false");
  }
  h += fmt::format("inline constexpr std::array<std::string_view, fields> field_name{{{}}};\n", names);
  h += fmt::format("inline constexpr std::array<std::size_t, fields> field_offset{{{}}};\n", offsets);
  h += fmt::format("inline constexpr std::array<bool, fields> field_can_wait{{{}}};\n", waits);
  const std::vector<CodegenAxis> sa_v = state_axes(m);
  const std::vector<CodegenAxis>& sa = sa_v;
  for (const auto& [what, axes] : {std::pair{"state", &sa}, std::pair{"action", &m.action_axes}}) {
    h += fmt::format("inline constexpr std::array<double, {}_values> {}_first{};\n", what, what,
                     list(*axes, [](const CodegenAxis& a) { return c_double(a.first); }));
    h += fmt::format("inline constexpr std::array<double, {}_values> {}_eta{};\n", what, what,
                     list(*axes, [](const CodegenAxis& a) { return c_double(a.eta); }));
    h += fmt::format("inline constexpr std::array<std::uint64_t, {}_values> {}_points{};\n", what, what,
                     list(*axes, [](const CodegenAxis& a) { return std::to_string(a.points); }));
  }
  h += R"(
using StateValues = std::array<double, state_values>;   // user units
using Waiting = std::array<bool, fields>;               // true: that field holds no packet yet (q)
using Action = std::array<double, action_values>;       // user units
using ActionIndex = std::array<std::uint64_t, action_values>;

struct State {  // an encoded state
  std::array<std::uint32_t, words> bits{};
};

// Quantises a state given in user units (as the engine does); nothing if a
// value lies off its grid. Values of waiting fields are ignored.
std::optional<State> encode(const StateValues& values, const Waiting& waiting = {});
// True if the state lies in the controller's domain.
bool valid(const State& s);
// The action indices of `mode` (the mode after advancing); nothing outside the domain.
std::optional<ActionIndex> evaluate(const State& s, unsigned mode = 0);
// True if `mode` advances at s (never for a static controller).
bool advances(const State& s, unsigned mode);
Action decode(const ActionIndex& index);

// The controller with its mode register: one call per sampling instant.
class Controller {
 public:
  // Encodes, advances the mode, evaluates and decodes; nothing (and no mode
  // change) if the state is off the grid or outside the domain.
  std::optional<Action> operator()(const StateValues& values, const Waiting& waiting = {});
  unsigned mode() const noexcept { return mode_; }
  void reset(unsigned mode = 0) noexcept { mode_ = mode; }

 private:
  unsigned mode_ = 0;
};

)";
  h += fmt::format("}}  // namespace {}\n", name);
  return h;
}

std::string source(const CodegenModel& m, const std::string& name, NetlistForm form) {
  const BooleanNetlist& net = m.netlist;
  std::string c =
      fmt::format("// {}.cpp: generated by sense-engine codegen (backend cpp); do not edit. See {}.hpp.\n", name, name);
  c += fmt::format("#include \"{}.hpp\"\n\n#include <cmath>\n\nnamespace {} {{\nnamespace {{\n\n", name, name);
  c += R"(using Bits = std::array<std::uint32_t, words>;

void put_bits(Bits& b, std::size_t first, std::size_t count, std::uint64_t k) {
  for (std::size_t j = 0; j < count; ++j) {
    if ((k >> j) & 1u) b[(first + j) >> 5] |= std::uint32_t{1} << ((first + j) & 31u);
  }
}

bool bit(const Bits& b, std::size_t i) { return ((b[i >> 5] >> (i & 31u)) & 1u) != 0; }

// index(v) = lround((v - first)/eta) for v within half a cell of the grid (sense's Axis::index_of).
std::optional<std::uint64_t> quantise(double v, std::size_t axis) {
  const double first = state_first[axis], eta = state_eta[axis];
  const std::uint64_t points = state_points[axis];
  if (!(v >= first - eta / 2 && v <= eta * static_cast<double>(points - 1) + first + eta / 2)) return std::nullopt;
  const long long r = std::llround((v - first) / eta);
  if (r < 0 || static_cast<std::uint64_t>(r) >= points) return std::nullopt;
  return static_cast<std::uint64_t>(r);
}

)";
  if (form == NetlistForm::functions) {
    c += "\n// The boolean functions over the encoded state and mode: node i is `input ? high : low`.\n";
    for (std::size_t i = 0; i < net.nodes().size(); ++i) {
      const BooleanNetlist::Node& n = net.nodes()[i];
      c += fmt::format("bool n{}(const Bits& b) {{ return bit(b, {}) ? {} : {}; }}\n", i, n.input, ref(n.high),
                       ref(n.low));
    }
    c += "\n// One function per output.\n";
    for (const BooleanNetlist::Output& o : net.outputs()) {
      c += fmt::format("bool f_{}([[maybe_unused]] const Bits& b) {{ return {}; }}\n", o.name, ref(o.ref));
    }
  } else {
    c += fmt::format(
        "\n// The boolean functions over the encoded state and mode, as a table of {} if-then-else nodes:\n"
        "// node i is nodes[3i] ? nodes[3i+2] : nodes[3i+1] (the input bit it tests, then its low and high\n"
        "// references); reference 0 is false, 1 true, r >= 2 node r-2. Children come before parents.\n"
        "const std::uint32_t nodes[{}] = {{\n{}}};\n\n",
        net.nodes().size(), node_table_entries(net), node_table_initialiser(net));
    c +=
        "bool walk(const Bits& b, std::uint32_t r) {\n"
        "  while (r >= 2) {\n    const std::uint32_t* n = nodes + 3 * (r - 2);\n    r = bit(b, n[0]) ? n[2] : n[1];\n  }\n"
        "  return r == 1;\n}\n";
    c += "\n// One function per output.\n";
    for (const BooleanNetlist::Output& o : net.outputs()) {
      c += fmt::format("bool f_{}(const Bits& b) {{ return walk(b, {}); }}\n", o.name, o.ref);
    }
  }
  c +=
      "\nBits with_mode(const State& s, unsigned mode) {\n  Bits b = s.bits;\n  put_bits(b, state_bits, mode_bits, mode);\n  return b;\n}\n\n";
  c += "}  // namespace\n\n";
  c +=
      "std::optional<State> encode(const StateValues& values, [[maybe_unused]] const Waiting& waiting) {\n  State s;\n";
  for (std::size_t fi = 0; fi < m.fields.size(); ++fi) {
    const CodegenField& f = m.fields[fi];
    const CodegenSlot& slot = m.slots[f.slot];
    std::string body;
    const std::string ind = f.can_wait ? "    " : "  ";
    for (std::size_t a = 0; a < slot.axes.size(); ++a) {
      const std::size_t v = f.first_value + a;
      body += fmt::format(
          "{0}if (const auto k = quantise(values[{1}], {1})) put_bits(s.bits, {2}, {3}, *k); else return std::nullopt;\n",
          ind, v, slot.axes[a].first_bit, slot.axes[a].bits);
    }
    if (f.can_wait) {
      c += fmt::format(
          "  // {}: may wait (flag {})\n  if (waiting[{}]) {{\n    put_bits(s.bits, {}, 1, 1);\n  }} else {{\n{}  }}\n",
          slot.name, m.slots[*slot.flag].name, fi, m.slots[*slot.flag].axes[0].first_bit, body);
    } else {
      c += fmt::format("  // {}\n{}", slot.name, body);
    }
  }
  c += "  return s;\n}\n\n";
  c += "bool valid(const State& s) { return f_valid(s.bits); }\n\n";
  c +=
      "std::optional<ActionIndex> evaluate(const State& s, unsigned mode) {\n  if (!f_valid(s.bits)) return std::nullopt;\n"
      "  const Bits b = with_mode(s, mode);\n  ActionIndex a{};\n";
  for (std::size_t a = 0; a < m.action_axes.size(); ++a) {
    std::string e;
    for (int j = 0; j < m.action_axes[a].bits; ++j) {
      e += fmt::format("{}(std::uint64_t{{f_a{}(b)}} << {})", j ? " | " : "",
                       m.action_axes[a].first_bit + static_cast<std::size_t>(j), j);
    }
    c += fmt::format("  a[{}] = {};\n", a, e);
  }
  c += "  return a;\n}\n\n";
  if (m.dynamic()) {
    c +=
        "bool advances(const State& s, unsigned mode) { return f_valid(s.bits) && f_advance(with_mode(s, mode)); }\n\n";
  } else {
    c += "bool advances(const State&, unsigned) { return false; }\n\n";
  }
  c +=
      "Action decode(const ActionIndex& index) {\n  Action out{};\n"
      "  for (std::size_t i = 0; i < action_values; ++i) out[i] = action_eta[i] * static_cast<double>(index[i]) + action_first[i];\n"
      "  return out;\n}\n\n";
  c += "std::optional<Action> Controller::operator()(const StateValues& values, const Waiting& waiting) {\n"
       "  const std::optional<State> s = encode(values, waiting);\n  if (!s || !valid(*s)) return std::nullopt;\n"
       "  const unsigned mode = advances(*s, mode_) ? (mode_ + 1) % modes : mode_;\n"
       "  const std::optional<ActionIndex> a = evaluate(*s, mode);\n  if (!a) return std::nullopt;\n"
       "  mode_ = mode;\n  return decode(*a);\n}\n\n";
  c += fmt::format("}}  // namespace {}\n", name);
  return c;
}

std::string readme(const CodegenModel& m, const std::string& name, const std::string& source, NetlistForm form,
                   bool remote) {
  std::string r = fmt::format("# {}: the controller as C++ code\n\n", name);
  r += fmt::format("Generated by `sense-engine codegen --backend cpp` from `{}`. C++17, standard library only.\n\n",
                   source);
  r += fmt::format(
      "- `{0}.hpp`: the interface in namespace `{0}` (documented there); `{0}.cpp`: the boolean functions,\n"
      "  one per output bit of the encoded action, plus `valid`{1}, as a shared network of if-then-else nodes\n"
      "  ({2}).\n\n",
      name, m.dynamic() ? " and `advance`" : "", netlist_form_text(form, m.netlist));
  r += fmt::format(
      "## Build\n\n```\nc++ -std=c++17 -O2 -Wall -Wextra -c {0}.cpp\nc++ -std=c++17 your_program.cpp {0}.o\n```\n\n",
      name);
  r += fmt::format(
      "## Use\n\n```cpp\n#include \"{0}.hpp\"\n\n{0}::Controller controller;\n{0}::StateValues state{{...}};\n"
      "{0}::Waiting waiting{{}};  // true: that field has no packet yet (q)\n"
      "if (const auto action = controller(state, waiting)) {{ /* apply *action */ }}\n"
      "else {{ /* outside the controller's domain */ }}\n```\n\n",
      name);
  if (remote) r += remote_readme(name, "cpp");
  r += "## Interface\n\n```\n" + commented(interface_lines(m, source), "") + "```\n";
  return r;
}

class CppBackend final : public Backend {
 public:
  std::string describe() const override {
    return "C++17 header and source in a namespace: boolean functions, std::array types, encode/decode in user units";
  }
  std::vector<OptionSpec> options() const override { return {netlist_form_option(), remote_capacity_option()}; }
  bool emits_remote_controller() const override { return true; }
  std::vector<GeneratedFile> generate(const BackendRequest& q, const Options& options) const override {
    const NetlistForm form = netlist_form(options, q.model.netlist, "cpp");
    std::vector<GeneratedFile> files = {{q.name + ".hpp", header(q.model, q.name, q.source)},
                                        {q.name + ".cpp", source(q.model, q.name, form)},
                                        {"README.md", readme(q.model, q.name, q.source, form, q.remote != nullptr)}};
    if (q.remote) {
      // The same code as C's, compiled as C++ (it is written in the common subset).
      const std::size_t capacity = remote_capacity(options, "cpp");
      std::string header_text = remote_c_header(*q.remote, q.name, q.source, capacity);
      std::string source_text = remote_c_source(*q.remote, q.name);
      const std::string c_include = "#include \"" + q.name + "_remote.h\"";
      source_text.replace(source_text.find(c_include), c_include.size(), "#include \"" + q.name + "_remote.hpp\"");
      files.push_back({q.name + "_remote.hpp", std::move(header_text)});
      files.push_back({q.name + "_remote.cpp", std::move(source_text)});
    }
    return files;
  }
};

}  // namespace
}  // namespace sense::backends

SENSE_REGISTER_PLUGIN(sense::backends::CppBackend, backend, "cpp", "1.0",
                      "C++17 boolean functions of a determinised controller (namespace, std::array)")
