#pragma once
// The C interface shared by the `c` (boolean functions) and `c-lut` (lookup
// table) backends: the header, and the encoding, decoding and mode logic of
// the source. Each backend supplies the bodies of <name>_valid,
// <name>_evaluate and <name>_advances.
#include "emit.hpp"

#include <sense/codegen_model.hpp>

#include <fmt/format.h>

#include <string>

namespace sense::backends {

inline std::size_t words_for(std::size_t bits) { return bits == 0 ? 1 : (bits + 31) / 32; }

inline std::string c_header(const CodegenModel& m, const std::string& name, const std::string& source,
                            const std::string& backend) {
  const std::string N = upper(name);
  std::string h = fmt::format("/* {}.h: the controller as C code (backend {}).\n", name, backend);
  h += commented(interface_lines(m, source), " *") + " */\n";
  h += fmt::format(
      "#ifndef {0}_H\n#define {0}_H\n\n#include <stdint.h>\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n", N);
  h += fmt::format("#define {}_FIELDS {}        /* state slots a user gives (q flags folded in) */\n", N,
                   m.fields.size());
  h += fmt::format("#define {}_STATE_VALUES {}  /* their values, slot by slot, axis by axis */\n", N, m.state_values);
  h += fmt::format("#define {}_ACTION_VALUES {}\n", N, m.action_axes.size());
  h += fmt::format("#define {}_ACTIONS {}       /* flat action indices 0 .. {}_ACTIONS-1 */\n", N, m.action_points, N);
  h += fmt::format("#define {}_MODES {}\n", N, m.modes);
  h += fmt::format("#define {}_STATE_BITS {}\n#define {}_MODE_BITS {}\n#define {}_ACTION_BITS {}\n", N, m.state_bits, N,
                   m.mode_bits, N, m.action_bits);
  h += fmt::format("#define {}_WORDS {}         /* 32-bit words of the encoded state and mode */\n\n", N,
                   words_for(m.input_bits()));
  h += fmt::format(
      "/* Field i: its values start at {0}_FIELD_OFFSET[i]; {0}_FIELD_CAN_WAIT[i] != 0 if it may hold no\n"
      "   packet yet (q). The grid of state value j: {0}_STATE_FIRST[j] + {0}_STATE_ETA[j] * k,\n"
      "   k = 0 .. {0}_STATE_POINTS[j]-1; the same for the action. */\n",
      N);
  h += fmt::format("extern const char* const {0}_FIELD_NAME[{0}_FIELDS];\n", N);
  h += fmt::format("extern const unsigned {0}_FIELD_OFFSET[{0}_FIELDS];\n", N);
  h += fmt::format("extern const unsigned char {0}_FIELD_CAN_WAIT[{0}_FIELDS];\n", N);
  for (const char* what : {"STATE", "ACTION"}) {
    h += fmt::format("extern const double {0}_{1}_FIRST[{0}_{1}_VALUES];\n", N, what);
    h += fmt::format("extern const double {0}_{1}_ETA[{0}_{1}_VALUES];\n", N, what);
    h += fmt::format("extern const uint64_t {0}_{1}_POINTS[{0}_{1}_VALUES];\n", N, what);
  }
  h += fmt::format("\ntypedef struct {{ uint32_t bits[{0}_WORDS]; }} {1}_state;  /* an encoded state */\n", N, name);
  h += fmt::format("typedef struct {{ unsigned mode; }} {}_controller;         /* the mode register */\n\n", name);
  h += fmt::format(
      "/* Quantises a state given in user units (as the engine does). waiting[i] != 0 marks field i as\n"
      "   holding no packet yet (only fields that can wait; their values are then ignored). Returns 1, or\n"
      "   0 if a value lies off its grid (more than half a cell outside). */\n"
      "int {0}_encode(const double values[{1}_STATE_VALUES], const unsigned char waiting[{1}_FIELDS], {0}_state* out);\n"
      "/* 1 if the state lies in the controller's domain. */\n"
      "int {0}_valid(const {0}_state* s);\n"
      "/* The action indices of mode `mode` (the mode after advancing) at s; returns {0}_valid(s) and\n"
      "   leaves `action` untouched outside the domain. */\n"
      "int {0}_evaluate(const {0}_state* s, unsigned mode, uint64_t action[{1}_ACTION_VALUES]);\n"
      "/* 1 if mode `mode` advances at s (always 0 for a static controller). */\n"
      "int {0}_advances(const {0}_state* s, unsigned mode);\n"
      "/* Action indices to user units. */\n"
      "void {0}_decode_action(const uint64_t index[{1}_ACTION_VALUES], double action[{1}_ACTION_VALUES]);\n"
      "/* Mode 0. */\n"
      "void {0}_init({0}_controller* c);\n"
      "/* One control step: encode, advance the mode, evaluate, decode. Returns 1 with the action written,\n"
      "   or 0 (mode and action untouched) if the state is off the grid or outside the domain. */\n"
      "int {0}_control({0}_controller* c, const double values[{1}_STATE_VALUES],\n"
      "                const unsigned char waiting[{1}_FIELDS], double action[{1}_ACTION_VALUES]);\n",
      name, N);
  h += fmt::format("\n#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {}_H */\n", N);
  return h;
}

// Constants, quantisation and encoding, decoding, the control step.
inline std::string c_common_source(const CodegenModel& m, const std::string& name) {
  const std::string N = upper(name);
  std::string c;
  auto list = [&](auto&& each) {
    std::string s;
    bool first = true;
    auto add = [&](const std::string& v) { s += (first ? "" : ", ") + v, first = false; };
    each(add);
    return "{" + s + "}";
  };
  c += fmt::format("const char* const {}_FIELD_NAME[{}_FIELDS] = {};\n", N, N, list([&](auto add) {
                     for (const CodegenField& f : m.fields) add("\"" + m.slots[f.slot].name + "\"");
                   }));
  c += fmt::format("const unsigned {}_FIELD_OFFSET[{}_FIELDS] = {};\n", N, N, list([&](auto add) {
                     for (const CodegenField& f : m.fields) add(std::to_string(f.first_value));
                   }));
  c += fmt::format("const unsigned char {}_FIELD_CAN_WAIT[{}_FIELDS] = {};\n", N, N, list([&](auto add) {
                     for (const CodegenField& f : m.fields) add(f.can_wait ? "1" : "0");
                   }));
  std::vector<CodegenAxis> state_axes_v;
  const std::vector<CodegenAxis>& state_axes = state_axes_v;
  for (const CodegenField& f : m.fields) {
    for (const CodegenAxis& a : m.slots[f.slot].axes) state_axes_v.push_back(a);
  }
  for (const auto& entry : {std::pair{"STATE", &state_axes}, std::pair{"ACTION", &m.action_axes}}) {
    const char* what = entry.first;  // not structured bindings: clang 14's lambdas cannot capture them
    const std::vector<CodegenAxis>* axes = entry.second;
    c += fmt::format("const double {}_{}_FIRST[{}_{}_VALUES] = {};\n", N, what, N, what, list([&](auto add) {
                       for (const CodegenAxis& a : *axes) add(c_double(a.first));
                     }));
    c += fmt::format("const double {}_{}_ETA[{}_{}_VALUES] = {};\n", N, what, N, what, list([&](auto add) {
                       for (const CodegenAxis& a : *axes) add(c_double(a.eta));
                     }));
    c += fmt::format("const uint64_t {}_{}_POINTS[{}_{}_VALUES] = {};\n", N, what, N, what, list([&](auto add) {
                       for (const CodegenAxis& a : *axes) add(fmt::format("UINT64_C({})", a.points));
                     }));
  }
  c += R"(
static void put_bits(uint32_t* b, unsigned first, unsigned count, uint64_t k) {
  unsigned j;
  for (j = 0; j < count; ++j) {
    if ((k >> j) & 1u) b[(first + j) >> 5] |= UINT32_C(1) << ((first + j) & 31u);
  }
}

/* index(v) = lround((v - first)/eta) for v within half a cell of the grid (sense's Axis::index_of). */
static int quantise(double v, double first, double eta, uint64_t points, uint64_t* k) {
  long long r;
  if (!(v >= first - eta / 2 && v <= eta * (double)(points - 1) + first + eta / 2)) return 0;
  r = llround((v - first) / eta);
  if (r < 0 || (uint64_t)r >= points) return 0;
  *k = (uint64_t)r;
  return 1;
}

)";
  bool any_wait = false;
  for (const CodegenField& f : m.fields) any_wait = any_wait || f.can_wait;
  c += fmt::format(
      "int {0}_encode(const double values[{1}_STATE_VALUES], const unsigned char waiting[{1}_FIELDS], {0}_state* out) {{\n"
      "  unsigned i;\n  uint64_t k = 0;\n  for (i = 0; i < {1}_WORDS; ++i) out->bits[i] = 0;\n",
      name, N);
  if (!any_wait) c += "  (void)waiting;\n";
  for (std::size_t fi = 0; fi < m.fields.size(); ++fi) {
    const CodegenField& f = m.fields[fi];
    const CodegenSlot& s = m.slots[f.slot];
    std::string body;
    for (std::size_t a = 0; a < s.axes.size(); ++a) {
      const std::size_t v = f.first_value + a;
      body += fmt::format(
          "{0}if (!quantise(values[{1}], {2}_STATE_FIRST[{1}], {2}_STATE_ETA[{1}], {2}_STATE_POINTS[{1}], &k)) return 0;\n"
          "{0}put_bits(out->bits, {3}u, {4}u, k);\n",
          f.can_wait ? "    " : "  ", v, N, s.axes[a].first_bit, s.axes[a].bits);
    }
    if (f.can_wait) {
      const CodegenSlot& flag = m.slots[*s.flag];
      c += fmt::format(
          "  /* {}: may wait (flag {}) */\n  if (waiting[{}]) {{\n    put_bits(out->bits, {}u, 1u, 1u);\n  }} else {{\n{}  }}\n",
          s.name, flag.name, fi, flag.axes[0].first_bit, body);
    } else {
      c += fmt::format("  /* {} */\n{}", s.name, body);
    }
  }
  c += "  return 1;\n}\n\n";
  c += fmt::format(
      "void {0}_decode_action(const uint64_t index[{1}_ACTION_VALUES], double action[{1}_ACTION_VALUES]) {{\n"
      "  unsigned i;\n  for (i = 0; i < {1}_ACTION_VALUES; ++i) action[i] = {1}_ACTION_ETA[i] * (double)index[i] + {1}_ACTION_FIRST[i];\n}}\n\n",
      name, N);
  c += fmt::format("void {}_init({}_controller* c) {{ c->mode = 0; }}\n\n", name, name);
  c += fmt::format(
      "int {0}_control({0}_controller* c, const double values[{1}_STATE_VALUES],\n"
      "                const unsigned char waiting[{1}_FIELDS], double action[{1}_ACTION_VALUES]) {{\n"
      "  {0}_state s;\n  uint64_t index[{1}_ACTION_VALUES];\n  unsigned mode = c->mode;\n"
      "  if (!{0}_encode(values, waiting, &s) || !{0}_valid(&s)) return 0;\n"
      "  if ({0}_advances(&s, mode)) mode = (mode + 1u) % {1}_MODES;\n"
      "  if (!{0}_evaluate(&s, mode, index)) return 0;\n"
      "  c->mode = mode;\n  {0}_decode_action(index, action);\n  return 1;\n}}\n",
      name, N);
  return c;
}

}  // namespace sense::backends
