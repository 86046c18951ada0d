// Backend `c-lut`: the determinised controller as a lookup table in C99, with
// the same interface as backend `c` (so the same programs use either). The
// table is dense over the grid points of the state (not over bit codes):
// field f contributes its flat index (axis 0 fastest; a field that may wait
// has one more code, "no packet yet", after its grid points) times the
// product of the earlier fields' sizes, and the mode is outermost. An entry
// is the flat action index, or the number of actions outside the domain,
// packed in w bits (w a power of two) into 32-bit words. Dynamic controllers
// add one bit per (mode, state) for the advance sets. The size is reported
// before anything is written; above max-bytes it is refused unless --force.
#include "common/c_api.hpp"

#include <sense/codegen_vectors.hpp>
#include <sense/error.hpp>
#include <sense/memory.hpp>
#include <sense/plugin/backend.hpp>
#include <sense/plugin/register.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace sense::backends {
namespace {

struct TableShape {
  std::vector<bool> indexed;  // the field's values are part of the index (the actions or the advance sets read them)
  std::vector<bool> flag_only;  // only whether the field waits (q) is (2 codes), e.g. x2 of a (2,2) model
  std::vector<long double> field_size;  // radix of each field (1 when it is not indexed)
  long double states = 1;  // product of the field sizes
  long double entries = 1;  // modes * states
  int width = 1;  // bits per entry
  long double bytes = 0;  // table + advance bitmap
};

// The netlist inputs that the outputs other than `valid` read. The actions of
// a controller on a closed model never read the history slots x2..xN (only
// the domain does, through the chain rule of C), so the table can leave them
// out of its index: for the robot 1.3 M entries instead of 2.7·10⁹.
std::vector<bool> read_by_decisions(const BooleanNetlist& net) {
  std::vector<bool> node_used(net.nodes().size(), false), input_read(net.inputs(), false);
  for (const BooleanNetlist::Output& o : net.outputs()) {
    if (o.name != "valid" && !BooleanNetlist::is_constant(o.ref)) node_used[BooleanNetlist::node_index(o.ref)] = true;
  }
  for (std::size_t i = net.nodes().size(); i-- > 0;) {  // children have smaller numbers
    if (!node_used[i]) continue;
    const BooleanNetlist::Node& n = net.nodes()[i];
    input_read[n.input] = true;
    for (BooleanNetlist::Ref r : {n.low, n.high}) {
      if (!BooleanNetlist::is_constant(r)) node_used[BooleanNetlist::node_index(r)] = true;
    }
  }
  return input_read;
}

TableShape shape(const CodegenModel& m) {
  TableShape t;
  const std::vector<bool> read = read_by_decisions(m.netlist);
  auto reads_slot = [&](const CodegenSlot& s) {
    for (const CodegenAxis& a : s.axes) {
      for (int j = 0; j < a.bits; ++j) {
        if (read[a.first_bit + static_cast<std::size_t>(j)]) return true;
      }
    }
    return false;
  };
  for (const CodegenField& f : m.fields) {
    const CodegenSlot& slot = m.slots[f.slot];
    const bool indexed = reads_slot(slot);
    const bool flag_only = !indexed && slot.flag && reads_slot(m.slots[*slot.flag]);
    long double size = flag_only ? 2 : 1;
    if (indexed) {
      for (const CodegenAxis& a : slot.axes) size *= static_cast<long double>(a.points);
      if (f.can_wait) size += 1;
    }
    t.indexed.push_back(indexed);
    t.flag_only.push_back(flag_only);
    t.field_size.push_back(size);
    t.states *= size;
  }
  t.entries = t.states * static_cast<long double>(m.modes);
  const int needed = std::bit_width(m.action_points);  // codes 0 .. action_points
  t.width = 1;
  while (t.width < needed) t.width *= 2;
  if (t.width > 32) throw Error("c-lut: more than 2^32 actions");
  t.bytes = std::ceil(t.entries * t.width / 32) * 4 + (m.dynamic() ? std::ceil(t.entries / 32) * 4 : 0);
  return t;
}

std::string human(long double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024 && u < 6) bytes /= 1024, ++u;
  return fmt::format("{:.1f} {}", static_cast<double>(bytes), units[u]);
}

std::string words_text(const std::vector<std::uint32_t>& words) {
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i) {
    s += fmt::format("{}0x{:08x}u,", i % 8 == 0 ? "\n  " : " ", words[i]);
  }
  return s + "\n";
}

// The domain test as boolean functions (the netlist's `valid` output, its nodes
// only), for tables that leave fields out of their index.
std::string valid_function(const CodegenModel& m, const std::string& name) {
  const BooleanNetlist& net = m.netlist;
  const BooleanNetlist::Ref root = net.output("valid").ref;
  std::vector<bool> used(net.nodes().size(), false);
  if (!BooleanNetlist::is_constant(root)) used[BooleanNetlist::node_index(root)] = true;
  for (std::size_t i = net.nodes().size(); i-- > 0;) {
    if (!used[i]) continue;
    for (BooleanNetlist::Ref r : {net.nodes()[i].low, net.nodes()[i].high}) {
      if (!BooleanNetlist::is_constant(r)) used[BooleanNetlist::node_index(r)] = true;
    }
  }
  auto ref = [](BooleanNetlist::Ref r) {
    if (r == BooleanNetlist::zero) return std::string("0");
    if (r == BooleanNetlist::one) return std::string("1");
    return fmt::format("v{}(b)", BooleanNetlist::node_index(r));
  };
  std::string c =
      "/* The domain (the chain rule reads the history slots the table leaves out): node i is `input ? high : low`. */\n";
  c += "static int bit(const uint32_t* b, unsigned i) { return (int)((b[i >> 5] >> (i & 31u)) & 1u); }\n";
  for (std::size_t i = 0; i < net.nodes().size(); ++i) {
    if (!used[i]) continue;
    const BooleanNetlist::Node& n = net.nodes()[i];
    c += fmt::format("static int v{}(const uint32_t* b) {{ return bit(b, {}u) ? {} : {}; }}\n", i, n.input, ref(n.high),
                     ref(n.low));
  }
  c += fmt::format("int {0}_valid(const {0}_state* s) {{ {1}return {2}; }}\n\n", name,
                   BooleanNetlist::is_constant(root) ? "(void)s; " : "const uint32_t* b = s->bits; ", ref(root));
  return c;
}

std::string source(const CodegenModel& m, const std::string& name, const TableShape& t) {
  const std::string N = upper(name);
  const auto states = static_cast<std::uint64_t>(t.states);
  const auto entries = static_cast<std::uint64_t>(t.entries);
  const std::uint64_t per_word = 32 / static_cast<std::uint64_t>(t.width);
  const std::uint64_t none = m.action_points;
  // State index of an element over the encoding slots.
  std::vector<std::size_t> slot_offset;
  {
    std::size_t o = 0;
    for (const CodegenSlot& s : m.slots) slot_offset.push_back(o), o += s.axes.size();
  }
  auto state_index = [&](const Element& e) {
    std::uint64_t index = 0, weight = 1;
    for (std::size_t f = 0; f < m.fields.size(); ++f) {
      const CodegenSlot& s = m.slots[m.fields[f].slot];
      if (t.flag_only[f]) index += (e[slot_offset[*s.flag]] == 1 ? 1 : 0) * weight;
      if (!t.indexed[f]) {
        weight *= static_cast<std::uint64_t>(t.field_size[f]);
        continue;
      }
      std::uint64_t code = 0, w = 1;
      for (std::size_t a = 0; a < s.axes.size(); ++a) {
        code += e[slot_offset[m.fields[f].slot] + a] * w;
        w *= s.axes[a].points;
      }
      if (s.flag && e[slot_offset[*s.flag]] == 1) code = w;
      index += code * weight;
      weight *= static_cast<std::uint64_t>(t.field_size[f]);
    }
    return index;
  };
  std::vector<std::uint32_t> table((entries + per_word - 1) / per_word, 0);
  auto set_entry = [&](std::uint64_t e, std::uint64_t v) {
    const std::uint64_t shift = (e % per_word) * static_cast<std::uint64_t>(t.width);
    const std::uint32_t mask = t.width == 32 ? 0xffffffffu : ((1u << t.width) - 1u);
    table[e / per_word] = (table[e / per_word] & ~(mask << shift)) | (static_cast<std::uint32_t>(v) << shift);
  };
  for (std::uint64_t e = 0; e < entries; ++e) set_entry(e, none);
  for_each_decision(m, [&](std::size_t mode, const Element& s, const Element& a) {
    set_entry(mode * states + state_index(s), m.action_index(a));
  });
  std::vector<std::uint32_t> advance;
  if (m.dynamic()) {
    advance.assign((entries + 31) / 32, 0);
    for_each_advance(m, [&](std::size_t mode, const Element& s) {
      const std::uint64_t e = mode * states + state_index(s);
      advance[e / 32] |= 1u << (e % 32);
    });
  }

  std::string c = fmt::format("/* {}.c: generated by sense-engine codegen (backend c-lut); do not edit. See {}.h. */\n",
                              name, name);
  c += fmt::format("#include \"{}.h\"\n\n#include <math.h>\n\n", name);
  c += c_common_source(m, name);
  c += fmt::format(
      "\n/* {} entries ({} modes x {} states) of {} bits: the flat action index, {} outside the domain. */\n", entries,
      m.modes, states, t.width, none);
  c += fmt::format("#define STATES UINT64_C({})\n#define NONE {}u\n#define WIDTH {}u\n#define PER_WORD {}u\n", states,
                   none, t.width, per_word);
  c += fmt::format("static const uint32_t table[{}] = {{{}}};\n", table.size(), words_text(table));
  if (m.dynamic())
    c += fmt::format(
        "/* One bit per entry: the mode advances at the state. */\nstatic const uint32_t advance_bits[{}] = {{{}}};\n",
        advance.size(), words_text(advance));
  c += R"(
static uint64_t get_bits(const uint32_t* b, unsigned first, unsigned count) {
  uint64_t k = 0;
  unsigned j;
  for (j = 0; j < count; ++j) k |= (uint64_t)((b[(first + j) >> 5] >> ((first + j) & 31u)) & 1u) << j;
  return k;
}

static unsigned entry(uint64_t e) {
  return (unsigned)((table[e / PER_WORD] >> ((e % PER_WORD) * WIDTH)) & (WIDTH == 32u ? 0xffffffffu : ((1u << WIDTH) - 1u)));
}

)";
  c += fmt::format(
      "/* The table index of a state (mode 0), or STATES for codes beyond a grid. */\nstatic uint64_t state_index(const {}_state* s) {{\n"
      "  uint64_t index = 0, code, k;\n",
      name);
  std::uint64_t weight = 1;
  for (std::size_t f = 0; f < m.fields.size(); ++f) {
    const CodegenSlot& s = m.slots[m.fields[f].slot];
    if (t.flag_only[f]) {
      c += fmt::format("  /* {}: only whether it waits (its values are history, which the domain check reads) */\n",
                       s.name);
      c += fmt::format("  index += (uint64_t)get_bits(s->bits, {}u, 1u) * UINT64_C({});\n",
                       m.slots[*s.flag].axes[0].first_bit, weight);
    } else if (!t.indexed[f]) {
      c += fmt::format("  /* {}: not read by the actions (history); the domain check reads it */\n", s.name);
    }
    if (!t.indexed[f]) {
      weight *= static_cast<std::uint64_t>(t.field_size[f]);
      continue;
    }
    c += fmt::format("  /* {} */\n  code = 0;\n", s.name);
    std::uint64_t w = 1;
    for (std::size_t a = 0; a < s.axes.size(); ++a) {
      c += fmt::format(
          "  k = get_bits(s->bits, {}u, {}u);\n  if (k >= UINT64_C({})) return STATES;\n  code += k * UINT64_C({});\n",
          s.axes[a].first_bit, s.axes[a].bits, s.axes[a].points, w);
      w *= s.axes[a].points;
    }
    if (s.flag)
      c += fmt::format("  if (get_bits(s->bits, {}u, 1u)) code = UINT64_C({});\n", m.slots[*s.flag].axes[0].first_bit,
                       w);
    c += fmt::format("  index += code * UINT64_C({});\n", weight);
    weight *= static_cast<std::uint64_t>(t.field_size[f]);
  }
  c += "  return index;\n}\n\n";
  const bool all_indexed = std::all_of(t.indexed.begin(), t.indexed.end(), [](bool b) { return b; });
  if (all_indexed) {
    c += fmt::format(
        "int {0}_valid(const {0}_state* s) {{\n  const uint64_t i = state_index(s);\n  unsigned mode;\n"
        "  if (i == STATES) return 0;\n  for (mode = 0; mode < {1}_MODES; ++mode) {{\n"
        "    if (entry(mode * STATES + i) != NONE) return 1;\n  }}\n  return 0;\n}}\n\n",
        name, N);
  } else {
    c += valid_function(m, name);
  }
  c += fmt::format(
      "int {0}_evaluate(const {0}_state* s, unsigned mode, uint64_t action[{1}_ACTION_VALUES]) {{\n"
      "  const uint64_t i = state_index(s);\n  uint64_t a;\n  unsigned j;\n"
      "  if (i == STATES || mode >= {1}_MODES || !{0}_valid(s)) return 0;\n  a = entry(mode * STATES + i);\n  if (a == NONE) return 0;\n"
      "  for (j = 0; j < {1}_ACTION_VALUES; ++j) {{\n    action[j] = a % {1}_ACTION_POINTS[j];\n    a /= {1}_ACTION_POINTS[j];\n  }}\n"
      "  return 1;\n}}\n\n",
      name, N);
  if (m.dynamic()) {
    c += fmt::format(
        "int {0}_advances(const {0}_state* s, unsigned mode) {{\n  const uint64_t i = state_index(s);\n  uint64_t e;\n"
        "  if (i == STATES || mode >= {1}_MODES || !{0}_valid(s)) return 0;\n  e = mode * STATES + i;\n"
        "  return (int)((advance_bits[e / 32u] >> (e % 32u)) & 1u);\n}}\n",
        name, N);
  } else {
    c += fmt::format(
        "int {0}_advances(const {0}_state* s, unsigned mode) {{\n  (void)s;\n  (void)mode;\n  return 0;\n}}\n", name);
  }
  return c;
}

std::string readme(const CodegenModel& m, const std::string& name, const std::string& source, const TableShape& t) {
  std::string r = fmt::format("# {}: the controller as a C lookup table\n\n", name);
  r += fmt::format("Generated by `sense-engine codegen --backend c-lut` from `{}`. C99, no dependency beyond libm.\n\n",
                   source);
  r += fmt::format(
      "- `{0}.h`: the interface (the same as backend `c`'s); `{0}.c`: a dense table of {1} entries of {2} bits "
      "({3}): state index -> action.\n\n",
      name, static_cast<std::uint64_t>(t.entries), t.width, human(t.bytes));
  r +=
      "Index: field by field (axis 0 fastest within a field; a field that may wait has one extra code after its grid\n"
      "points), each weighted by the product of the earlier fields' sizes; the mode outermost. Entry: the flat action\n"
      "index (axis 0 fastest), or the number of actions outside the domain.\n";
  std::string skipped;
  for (std::size_t f = 0; f < m.fields.size(); ++f) {
    if (!t.indexed[f])
      skipped += (skipped.empty() ? "" : ", ") + m.slots[m.fields[f].slot].name +
          (t.flag_only[f] ? " (only whether it waits)" : "");
  }
  if (!skipped.empty()) {
    r += fmt::format(
        "Fields the actions do not read ({}: history, which only the domain's chain rule reads) are left out\n"
        "of the index; `{}_valid` tests the domain with its boolean function.\n",
        skipped, name);
  }
  r += "\n";
  r += fmt::format("## Build\n\n```\ncc -std=c99 -O2 -Wall -Wextra -c {0}.c\ncc your_program.c {0}.o -lm\n```\n\n",
                   name);
  r += "## Interface\n\n```\n" + commented(interface_lines(m, source), "") + "```\n";
  return r;
}

class CLutBackend final : public Backend {
 public:
  std::string describe() const override {
    return "C99 lookup table (state index -> action), the same interface as backend c";
  }
  std::vector<OptionSpec> options() const override {
    return {{"max-bytes", OptionType::integer, std::int64_t{64} << 20, "refuse a larger table unless --force", false}};
  }
  std::vector<GeneratedFile> generate(const BackendRequest& q, const Options& options) const override {
    const TableShape t = shape(q.model);
    q.report(fmt::format("c-lut: table of {} entries ({} modes x {} states) of {} bits: {}",
                         fmt::format("{:.0f}", static_cast<double>(t.entries)), q.model.modes,
                         fmt::format("{:.0f}", static_cast<double>(t.states)), t.width, human(t.bytes)));
    const auto limit = static_cast<long double>(options.integer("max-bytes"));
    if (t.bytes > limit && !q.force) {
      throw Error(
          fmt::format("c-lut: the table would take {} ({:.0f} entries), more than max-bytes = {}; give --force to "
                      "write it anyway, or use backend c",
                      human(t.bytes), static_cast<double>(t.entries), human(limit)));
    }
    if (t.entries > static_cast<long double>(std::numeric_limits<std::uint64_t>::max() / 2)) {
      throw Error("c-lut: the table has more than 2^63 entries");
    }
    require_memory(static_cast<double>(t.bytes) * 8, "the lookup table and its C text");
    return {{q.name + ".h", c_header(q.model, q.name, q.source, "c-lut")},
            {q.name + ".c", source(q.model, q.name, t)},
            {"README.md", readme(q.model, q.name, q.source, t)}};
  }
};

}  // namespace
}  // namespace sense::backends

SENSE_REGISTER_PLUGIN(sense::backends::CLutBackend, backend, "c-lut", "1.0",
                      "C99 lookup table of a determinised controller")
