#pragma once
// The complete remote controller as C99 (backends `c` and `cpp`): <name>_remote.h
// and <name>_remote.c, on their own beside the state-to-action functions. A
// deployment calls <name>_remote_step once per sampling instant with the
// measurement packets it received; the step keeps the actions it sent, tracks
// the NCS states consistent with what it has seen (the model's successors
// under the action it sent, met with the observations the rule declares) and
// writes an action admissible in all of them (docs/codegen.md, "The remote
// controller"). The code is the same for every controller; tables describe
// the model (its slots, observations, initial values, shift, fresh slots) and a
// node table holds the admissible pairs, switching sets, domain, C and G.
// It compiles as C99 and as C++17.
#include "emit.hpp"
#include "netlist_form.hpp"

#include <sense/remote_controller.hpp>

#include <fmt/format.h>

#include <string>
#include <vector>

namespace sense::backends {

inline std::string remote_substitute(std::string text, const std::string& name) {
  const std::string upper_name = upper(name);
  for (std::size_t at = 0; (at = text.find("@p@", at)) != std::string::npos;) text.replace(at, 3, name);
  for (std::size_t at = 0; (at = text.find("@P@", at)) != std::string::npos;) text.replace(at, 3, upper_name);
  return text;
}

inline OptionSpec remote_capacity_option() {
  return {"capacity", OptionType::integer, std::int64_t{1024},
          "remote controller: how many consistent states it can track", false};
}

inline std::size_t remote_capacity(const Options& options, const std::string& backend) {
  const std::int64_t c = options.integer("capacity");
  if (c < 1 || c > (std::int64_t{1} << 20)) {
    throw Error(fmt::format("{}: option capacity must be between 1 and 1048576, not {}", backend, c),
                ErrorCategory::usage);
  }
  return static_cast<std::size_t>(c);
}

// The README's section on the remote controller, with the loop a deployment runs.
inline std::string remote_readme(const std::string& name, const std::string& backend) {
  const std::string ext = backend == "cpp" ? "cpp" : "c", hext = backend == "cpp" ? "hpp" : "h";
  std::string r = "## The remote controller\n\n";
  r += fmt::format(
      "`{0}_remote.{2}` / `{0}_remote.{1}` hold the complete remote controller: what runs on the controller's side\n"
      "of the network. Each sampling instant, hand it the measurement packets that arrived (with the instant\n"
      "each was taken at) and send the action it writes; it keeps the actions it sent and tracks the states of\n"
      "the NCS model consistent with what it received, so no part of the model has to be rebuilt by hand.\n\n",
      name, ext, hext);
  r += "```c\n";
  r += fmt::format(
      "#include \"{0}_remote.{1}\"\n\n"
      "{0}_remote controller;   /* large: keep it static or on the heap */\n"
      "{0}_remote_init(&controller, x0, u0);\n"
      "for (;;) {{                                  /* once per sampling period */\n"
      "  {0}_packet received[8];\n"
      "  unsigned n = receive_packets(received);  /* each: taken_at, state (and applied, with acks) */\n"
      "  double action[{2}_REMOTE_ACTION_VALUES];\n"
      "  if ({0}_remote_step(&controller, received, n, action) == {2}_REMOTE_ACTION) send_to_actuator(action);\n"
      "  else {{ /* cannot act: outside the domain, or the network or plant left the model: re-initialise */ }}\n"
      "}}\n",
      name, hext, upper(name));
  r += "```\n\n";
  return r;
}

inline std::size_t remote_words(const RemoteController& r) {
  return (r.input_bits() + 31) / 32 + (r.input_bits() == 0 ? 1 : 0);
}

inline std::string remote_c_header(const RemoteController& r, const std::string& name, const std::string& source,
                                   std::size_t capacity) {
  const RemoteSlot& plant = r.slots.at(r.plant_slot);
  std::string h = fmt::format("/* {}_remote.h: the remote controller of {} as C code; do not edit.\n", name, source);
  h += " * One call of @p@_remote_step per sampling instant, with the measurement packets received since\n"
       " * the last call: it tracks the states of the NCS model consistent with what it received and sent,\n"
       " * and writes an action admissible in every one of them (docs/codegen.md, \"The remote controller\").\n */\n";
  h +=
      "#ifndef @P@_REMOTE_H\n#define @P@_REMOTE_H\n\n#include <stdint.h>\n\n#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n";
  h += fmt::format("#define @P@_REMOTE_PLANT_VALUES {}   /* a measurement: the plant state, user units */\n",
                   plant.axes.size());
  h += fmt::format("#define @P@_REMOTE_ACTION_VALUES {}\n", r.action_axes.size());
  h += fmt::format("#define @P@_REMOTE_CAPACITY {}         /* consistent states it can track */\n", capacity);
  h += fmt::format("#define @P@_REMOTE_WORDS {}\n", remote_words(r));
  h += fmt::format(
      "#define @P@_REMOTE_HISTORY {}          /* steps of sent actions and measurements it keeps */\n",
      std::max<std::size_t>(static_cast<std::size_t>(r.oldest_action), static_cast<std::size_t>(r.delays.sc_max)) + 1);
  h += R"(
/* What step returns. */
#define @P@_REMOTE_ACTION 1         /* an action was written */
#define @P@_REMOTE_NO_ACTION 0      /* a consistent state is outside the domain, or they admit no common action */
#define @P@_REMOTE_CONTRADICTION -1 /* no state of the model explains what was received (bounds exceeded?) */
#define @P@_REMOTE_FULL -2          /* more consistent states than @P@_REMOTE_CAPACITY */
#define @P@_REMOTE_OFF_GRID -3      /* a measurement (or x0) lies off the state grid */

/* A measurement packet: the plant state measured at sampling instant `taken_at` (counted from 0,
   the instant of the first step). With acknowledgements (if the model has them), `applied` is
   the input the actuator applied from instant taken_at - 1 on. */
typedef struct {
  uint64_t taken_at;
  double state[@P@_REMOTE_PLANT_VALUES];
  int acknowledged;
  double applied[@P@_REMOTE_ACTION_VALUES];
} @p@_packet;

typedef struct {
  uint64_t step;       /* the sampling instant of the next call */
  unsigned mode;       /* of a dynamic controller */
  unsigned count;      /* consistent states */
  uint32_t belief[@P@_REMOTE_CAPACITY][@P@_REMOTE_WORDS];
  uint32_t next[@P@_REMOTE_CAPACITY][@P@_REMOTE_WORDS];
  uint64_t sent[@P@_REMOTE_HISTORY][@P@_REMOTE_ACTION_VALUES];   /* by instant mod HISTORY */
  uint64_t measured[@P@_REMOTE_HISTORY][@P@_REMOTE_PLANT_VALUES]; /* cells, by instant mod HISTORY */
  uint64_t measured_at[@P@_REMOTE_HISTORY];                        /* instant + 1; 0: none */
  uint64_t applied[@P@_REMOTE_HISTORY][@P@_REMOTE_ACTION_VALUES];  /* acknowledged, by instant mod HISTORY */
  uint64_t applied_at[@P@_REMOTE_HISTORY];
  uint64_t newest;                                                 /* the freshest measurement's instant + 1 */
  uint64_t x0[@P@_REMOTE_PLANT_VALUES], u0[@P@_REMOTE_ACTION_VALUES];
} @p@_remote;

/* Starts the controller at instant 0 with the initial plant state x0 and the initial input u0
   (the action the actuator applies until the first one arrives). Returns 1, or OFF_GRID. */
int @p@_remote_init(@p@_remote* r, const double x0[@P@_REMOTE_PLANT_VALUES], const double u0[@P@_REMOTE_ACTION_VALUES]);
/* One sampling instant: the packets received since the last call (any order, any age), then the
   action to send to the actuator (user units). Returns one of the codes above; on ACTION the
   action is remembered as sent, otherwise the instant still passes and nothing is sent. */
int @p@_remote_step(@p@_remote* r, const @p@_packet* received, unsigned count, double action[@P@_REMOTE_ACTION_VALUES]);

#ifdef __cplusplus
}
#endif

#endif /* @P@_REMOTE_H */
)";
  return remote_substitute(h, name);
}

inline std::string remote_c_source(const RemoteController& r, const std::string& name) {
  std::string c =
      fmt::format("/* {0}_remote.c: generated by sense-engine codegen; do not edit. See {0}_remote.h. */\n", name);
  c += "#include \"@p@_remote.h\"\n\n#include <math.h>\n#include <string.h>\n\n";
  auto list = [](const auto& values, auto format) {
    std::string s;
    for (std::size_t i = 0; i < values.size(); ++i) s += (i ? ", " : "") + format(values[i]);
    return "{" + (s.empty() ? std::string("0") : s) + "}";
  };
  auto num = [](auto v) { return fmt::format("{}", v); };
  // The model's slots and their axes.
  std::vector<unsigned> slot_axes, slot_first;
  std::vector<CodegenAxis> axes;
  for (const RemoteSlot& s : r.slots) {
    slot_first.push_back(static_cast<unsigned>(axes.size()));
    slot_axes.push_back(static_cast<unsigned>(s.axes.size()));
    axes.insert(axes.end(), s.axes.begin(), s.axes.end());
  }
  c +=
      fmt::format("#define R_SLOTS {}\n#define R_STATE_BITS {}u\n#define R_ACTION_BITS {}u\n#define R_FRESH_BITS {}u\n",
                  r.slots.size(), r.state_bits, r.action_bits, r.fresh_bits);
  c += fmt::format(
      "#define R_MODES {}u\n#define R_ACTIONS {}u\n#define R_PLANT_SLOT {}u\n#define R_FRESHEST {}\n#define R_CLOSED {}\n\n",
      r.modes, r.action_points, r.plant_slot,
      r.semantics.measurement == ExecutionSemantics::MeasurementUse::freshest ? 1 : 0, r.closed ? 1 : 0);
  c += "static const unsigned R_SLOT_AXES[R_SLOTS] = " + list(slot_axes, num) + ";\n";
  c += "static const unsigned R_SLOT_FIRST[R_SLOTS] = " + list(slot_first, num) + ";\n";
  c += "static const unsigned R_AXIS_BIT[] = " +
      list(axes, [](const CodegenAxis& a) { return std::to_string(a.first_bit); }) + ";\n";
  c += "static const unsigned R_AXIS_BITS[] = " +
      list(axes, [](const CodegenAxis& a) { return std::to_string(a.bits); }) + ";\n";
  c += "static const uint64_t R_AXIS_POINTS[] = " +
      list(axes, [](const CodegenAxis& a) { return fmt::format("UINT64_C({})", a.points); }) + ";\n";
  c += "static const double R_AXIS_FIRST[] = " + list(axes, [](const CodegenAxis& a) { return c_double(a.first); }) +
      ";\n";
  c += "static const double R_AXIS_ETA[] = " + list(axes, [](const CodegenAxis& a) { return c_double(a.eta); }) + ";\n";
  c += "static const unsigned R_ACTION_BIT[] = " +
      list(r.action_axes, [](const CodegenAxis& a) { return std::to_string(a.first_bit); }) + ";\n";
  c += "static const unsigned R_ACTION_AXIS_BITS[] = " +
      list(r.action_axes, [](const CodegenAxis& a) { return std::to_string(a.bits); }) + ";\n";
  c += "static const uint64_t R_ACTION_POINTS[] = " +
      list(r.action_axes, [](const CodegenAxis& a) { return fmt::format("UINT64_C({})", a.points); }) + ";\n";
  c += "static const double R_ACTION_FIRST[] = " +
      list(r.action_axes, [](const CodegenAxis& a) { return c_double(a.first); }) + ";\n";
  c += "static const double R_ACTION_ETA[] = " +
      list(r.action_axes, [](const CodegenAxis& a) { return c_double(a.eta); }) + ";\n";
  // Observations: kind (0 measurement, 1 its age, 2 a sent action, 3 an acknowledged one), slot, age, flag slot.
  std::vector<int> ok, os, oa, of;
  for (const RemoteObservation& o : r.observations) {
    ok.push_back(static_cast<int>(o.kind));
    os.push_back(static_cast<int>(o.slot));
    oa.push_back(o.age);
    of.push_back(o.flag ? static_cast<int>(*o.flag) : -1);
  }
  c += fmt::format("#define R_OBSERVATIONS {}\n", r.observations.size());
  c += "static const int R_OBS_KIND[] = " + list(ok, num) + ";\n";
  c += "static const int R_OBS_SLOT[] = " + list(os, num) + ";\n";
  c += "static const int R_OBS_AGE[] = " + list(oa, num) + ";\n";
  c += "static const int R_OBS_FLAG[] = " + list(of, num) + ";\n";
  // Initial values: kind per slot (0 x0, 1 u0, 2 code, 3 any) and the codes, axis by axis.
  std::vector<int> ik;
  std::vector<std::uint64_t> icode;
  for (std::size_t i = 0; i < r.slots.size(); ++i) {
    ik.push_back(static_cast<int>(r.initial[i].kind));
    for (std::size_t a = 0; a < r.slots[i].axes.size(); ++a) {
      icode.push_back(r.initial[i].kind == InitialValue::Kind::code ? r.initial[i].code.at(a) : 0);
    }
  }
  c += "static const int R_INIT_KIND[R_SLOTS] = " + list(ik, num) + ";\n";
  c += "static const uint64_t R_INIT_CODE[] = " +
      list(icode, [](std::uint64_t v) { return fmt::format("UINT64_C({})", v); }) + ";\n";
  std::vector<int> src, dst;
  for (const RemoteController::Shift& s : r.shift) {
    src.push_back(s.source ? static_cast<int>(*s.source) : -1);
    dst.push_back(static_cast<int>(s.target));
  }
  c += fmt::format("#define R_SHIFTS {}\n", r.shift.size());
  if (!r.shift.empty()) {  // none in the delay-free loop: the controller keeps nothing it sent
    c += "static const int R_SHIFT_SOURCE[] = " + list(src, num) + ";\n";
    c += "static const int R_SHIFT_TARGET[] = " + list(dst, num) + ";\n";
  }
  std::vector<unsigned> fs, fb;
  for (const RemoteController::Fresh& f : r.fresh) {
    fs.push_back(static_cast<unsigned>(f.slot));
    fb.push_back(static_cast<unsigned>(f.first_bit));
  }
  c += fmt::format("#define R_FRESHES {}\n", r.fresh.size());
  c += "static const unsigned R_FRESH_SLOT[] = " + list(fs, num) + ";\n";
  c += "static const unsigned R_FRESH_BIT[] = " + list(fb, num) + ";\n";
  c += "static const uint32_t R_ACTION_ORDER[R_ACTIONS] = " + list(r.action_order, num) + ";\n";
  c += fmt::format(
      "\n/* The functions, as a table of {} if-then-else nodes (node i: NODES[3i] ? NODES[3i+2] : NODES[3i+1];\n"
      "   references 0 false, 1 true, r >= 2 node r-2). Inputs: the state's bits, the action's, the fresh\n"
      "   slots' next bits. */\nstatic const uint32_t R_NODES[{}] = {{\n{}}};\n",
      r.netlist.nodes().size(), node_table_entries(r.netlist), node_table_initialiser(r.netlist));
  c += "static const uint32_t R_PAIRS[R_MODES] = " + list(r.pairs, num) + ";\n";
  c += "static const uint32_t R_ADVANCE[R_MODES] = " + list(r.advance, num) + ";\n";
  c += fmt::format("#define R_DOMAIN {}u\n#define R_STEP {}u\n#define R_VALID {}u\n", r.domain, r.step, r.valid);
  c += R"(
static int r_bit(const uint32_t* b, unsigned i) { return (int)((b[i >> 5] >> (i & 31u)) & 1u); }
static void r_set(uint32_t* b, unsigned i, int v) {
  if (v) b[i >> 5] |= UINT32_C(1) << (i & 31u);
  else b[i >> 5] &= ~(UINT32_C(1) << (i & 31u));
}
static void r_put(uint32_t* b, unsigned first, unsigned count, uint64_t k) {
  unsigned j;
  for (j = 0; j < count; ++j) r_set(b, first + j, (int)((k >> j) & 1u));
}
static uint64_t r_get(const uint32_t* b, unsigned first, unsigned count) {
  uint64_t k = 0;
  unsigned j;
  for (j = 0; j < count; ++j) k |= (uint64_t)r_bit(b, first + j) << j;
  return k;
}
static int r_walk(const uint32_t* b, uint32_t r) {
  while (r >= 2) {
    const uint32_t* n = R_NODES + 3 * (r - 2);
    r = r_bit(b, n[0]) ? n[2] : n[1];
  }
  return (int)r;
}
/* index(v) = lround((v - first)/eta) for v within half a cell of the grid. */
static int r_quantise(double v, double first, double eta, uint64_t points, uint64_t* k) {
  long long q;
  if (!(v >= first - eta / 2 && v <= eta * (double)(points - 1) + first + eta / 2)) return 0;
  q = llround((v - first) / eta);
  if (q < 0 || (uint64_t)q >= points) return 0;
  *k = (uint64_t)q;
  return 1;
}
static int r_cells(const double* values, uint64_t* cells) {
  unsigned a;
  const unsigned first = R_SLOT_FIRST[R_PLANT_SLOT];
  for (a = 0; a < R_SLOT_AXES[R_PLANT_SLOT]; ++a) {
    if (!r_quantise(values[a], R_AXIS_FIRST[first + a], R_AXIS_ETA[first + a], R_AXIS_POINTS[first + a], &cells[a])) return 0;
  }
  return 1;
}
static int r_action_cells(const double* values, uint64_t* cells) {
  unsigned a;
  for (a = 0; a < @P@_REMOTE_ACTION_VALUES; ++a) {
    if (!r_quantise(values[a], R_ACTION_FIRST[a], R_ACTION_ETA[a], R_ACTION_POINTS[a], &cells[a])) return 0;
  }
  return 1;
}
static void r_put_slot(uint32_t* b, unsigned slot, const uint64_t* value) {
  unsigned a;
  for (a = 0; a < R_SLOT_AXES[slot]; ++a) r_put(b, R_AXIS_BIT[R_SLOT_FIRST[slot] + a], R_AXIS_BITS[R_SLOT_FIRST[slot] + a], value[a]);
}
static int r_slot_is(const uint32_t* b, unsigned slot, const uint64_t* value) {
  unsigned a;
  for (a = 0; a < R_SLOT_AXES[slot]; ++a) {
    if (r_get(b, R_AXIS_BIT[R_SLOT_FIRST[slot] + a], R_AXIS_BITS[R_SLOT_FIRST[slot] + a]) != value[a]) return 0;
  }
  return 1;
}
static void r_put_action(uint32_t* b, const uint64_t* action) {
  unsigned a;
  for (a = 0; a < @P@_REMOTE_ACTION_VALUES; ++a) r_put(b, R_STATE_BITS + R_ACTION_BIT[a], R_ACTION_AXIS_BITS[a], action[a]);
}
static void r_unflat_action(uint32_t flat, uint64_t* action) {
  unsigned a;
  for (a = 0; a < @P@_REMOTE_ACTION_VALUES; ++a) {
    action[a] = flat % R_ACTION_POINTS[a];
    flat = (uint32_t)(flat / R_ACTION_POINTS[a]);
  }
}
static const uint64_t* r_sent(const @p@_remote* r, int64_t instant) {
  return instant < 0 ? r->u0 : r->sent[(uint64_t)instant % @P@_REMOTE_HISTORY];
}

/* Whether state b agrees with what the controller observes at the current instant. */
static int r_observed(const @p@_remote* r, const uint32_t* b) {
  int i;
  const uint64_t zero[1] = {0}, one[1] = {1};
  const int64_t k = (int64_t)r->step;
  for (i = 0; i < R_OBSERVATIONS; ++i) {
    const unsigned slot = (unsigned)R_OBS_SLOT[i];
    const int64_t t = k - R_OBS_AGE[i];
    switch (R_OBS_KIND[i]) {
      case 0: /* a measurement, with its packet flag */
        if (R_FRESHEST) {
          if (r->newest) {
            if (!r_slot_is(b, slot, r->measured[(r->newest - 1) % @P@_REMOTE_HISTORY])) return 0;
            if (R_OBS_FLAG[i] >= 0 && !r_slot_is(b, (unsigned)R_OBS_FLAG[i], zero)) return 0;
          } else if (R_OBS_FLAG[i] >= 0 && !r_slot_is(b, (unsigned)R_OBS_FLAG[i], one)) {
            return 0;
          }
        } else if (t < 0) {
          if (R_OBS_FLAG[i] >= 0 && !r_slot_is(b, (unsigned)R_OBS_FLAG[i], one)) return 0;
        } else if (r->measured_at[(uint64_t)t % @P@_REMOTE_HISTORY] == (uint64_t)t + 1) {
          if (!r_slot_is(b, slot, r->measured[(uint64_t)t % @P@_REMOTE_HISTORY])) return 0;
          if (R_OBS_FLAG[i] >= 0 && !r_slot_is(b, (unsigned)R_OBS_FLAG[i], zero)) return 0;
        }
        break;
      case 1: /* the age of the newest measurement it uses (with a fixed age: at least that old), as a code */
        {
          uint64_t used = r->newest;
          if (!R_FRESHEST) {
            int64_t s;
            used = 0;
            for (s = t; s >= 0 && s + @P@_REMOTE_HISTORY > k && !used; --s) {
              if (r->measured_at[(uint64_t)s % @P@_REMOTE_HISTORY] == (uint64_t)s + 1) used = (uint64_t)s + 1;
            }
          }
          if (used) {
            const int64_t code = k - (int64_t)(used - 1) - R_OBS_AGE[i];
            uint64_t v[1];
            if (code < 0) return 0;
            v[0] = (uint64_t)code;
            if (!r_slot_is(b, slot, v)) return 0;
          }
        }
        break;
      case 2: /* an action it sent */
        if (!r_slot_is(b, slot, r_sent(r, t))) return 0;
        break;
      default: /* an acknowledged action: with the freshest measurement, the one its packet carries */
        if (R_FRESHEST) {
          const int64_t before = (int64_t)r->newest - 2; /* the instant the acknowledged input began */
          if (before < 0) {
            if (!r_slot_is(b, slot, r->u0)) return 0;
          } else if (r->applied_at[(uint64_t)before % @P@_REMOTE_HISTORY] == (uint64_t)before + 1) {
            if (!r_slot_is(b, slot, r->applied[(uint64_t)before % @P@_REMOTE_HISTORY])) return 0;
          }
        } else if (t < 0) {
          if (!r_slot_is(b, slot, r->u0)) return 0;
        } else if (r->applied_at[(uint64_t)t % @P@_REMOTE_HISTORY] == (uint64_t)t + 1) {
          if (!r_slot_is(b, slot, r->applied[(uint64_t)t % @P@_REMOTE_HISTORY])) return 0;
        }
        break;
    }
  }
  return 1;
}

/* Adds b (its state bits) to r->next unless it is there; 0 when full. */
static int r_add(@p@_remote* r, unsigned* count, const uint32_t* b) {
  unsigned i, w;
  uint32_t clean[@P@_REMOTE_WORDS];
  for (w = 0; w < @P@_REMOTE_WORDS; ++w) clean[w] = 0;
  for (i = 0; i < R_STATE_BITS; ++i) r_set(clean, i, r_bit(b, i));
  for (i = 0; i < *count; ++i) {
    if (memcmp(r->next[i], clean, sizeof clean) == 0) return 1;
  }
  if (*count == @P@_REMOTE_CAPACITY) return 0;
  memcpy(r->next[*count], clean, sizeof clean);
  ++*count;
  return 1;
}

/* The successors of one state (its bits and the action in `in`) that agree with the
   observations: every assignment of the fresh inputs with G = 1, walked on the node table. */
typedef struct {
  @p@_remote* r;
  unsigned count;
  int full;
  const uint32_t* from;
} r_image;
static void r_emit(r_image* im, const uint32_t* in) {
  uint32_t s[@P@_REMOTE_WORDS];
  unsigned f, a;
  memcpy(s, im->from, sizeof s);
#if R_SHIFTS > 0 /* none in the delay-free loop: the controller keeps nothing it sent */
  {
  unsigned i;
  for (i = 0; i < R_SHIFTS; ++i) {
    const unsigned t = (unsigned)R_SHIFT_TARGET[i];
    for (a = 0; a < R_SLOT_AXES[t]; ++a) {
      const unsigned ta = R_SLOT_FIRST[t] + a;
      uint64_t v;
      if (R_SHIFT_SOURCE[i] < 0) {
        v = r_get(in, R_STATE_BITS + R_ACTION_BIT[a], R_ACTION_AXIS_BITS[a]);
      } else {
        const unsigned sa = R_SLOT_FIRST[R_SHIFT_SOURCE[i]] + a;
        v = r_get(im->from, R_AXIS_BIT[sa], R_AXIS_BITS[sa]);
      }
      r_put(s, R_AXIS_BIT[ta], R_AXIS_BITS[ta], v);
    }
  }
  }
#endif
  for (f = 0; f < R_FRESHES; ++f) {
    const unsigned slot = R_FRESH_SLOT[f];
    unsigned bit = R_STATE_BITS + R_ACTION_BITS + R_FRESH_BIT[f];
    for (a = 0; a < R_SLOT_AXES[slot]; ++a) {
      const unsigned sa = R_SLOT_FIRST[slot] + a;
      r_put(s, R_AXIS_BIT[sa], R_AXIS_BITS[sa], r_get(in, bit, R_AXIS_BITS[sa]));
      bit += R_AXIS_BITS[sa];
    }
  }
  if (!R_CLOSED && !r_walk(s, R_VALID)) return;
  if (!r_observed(im->r, s)) return;
  if (!r_add(im->r, &im->count, s)) im->full = 1;
}
static void r_enumerate(r_image* im, uint32_t* in, uint32_t ref, unsigned char* fixed) {
  if (im->full || ref == 0) return;
  if (ref == 1) {
    /* Fresh bits the path left free take both values. */
    unsigned free_bits[R_FRESH_BITS + 1], n = 0, i;
    uint64_t combo;
    for (i = 0; i < R_FRESH_BITS; ++i) {
      if (!fixed[i]) free_bits[n++] = i;
    }
    for (combo = 0; combo < ((uint64_t)1 << n) && !im->full; ++combo) {
      for (i = 0; i < n; ++i) r_set(in, R_STATE_BITS + R_ACTION_BITS + free_bits[i], (int)((combo >> i) & 1u));
      r_emit(im, in);
    }
    return;
  } else {
    const uint32_t* node = R_NODES + 3 * (ref - 2);
    const unsigned input = node[0];
    if (input < R_STATE_BITS + R_ACTION_BITS) {
      r_enumerate(im, in, r_bit(in, input) ? node[2] : node[1], fixed);
    } else {
      const unsigned f = input - R_STATE_BITS - R_ACTION_BITS;
      if (fixed[f]) {
        r_enumerate(im, in, r_bit(in, input) ? node[2] : node[1], fixed);
      } else {
        fixed[f] = 1;
        r_set(in, input, 0);
        r_enumerate(im, in, node[1], fixed);
        r_set(in, input, 1);
        r_enumerate(im, in, node[2], fixed);
        fixed[f] = 0;
      }
    }
  }
}

/* The belief's successors under the action sent last, met with what is observed now. */
static int r_advance_belief(@p@_remote* r) {
  unsigned i;
  r_image im;
  im.r = r;
  im.count = 0;
  im.full = 0;
  for (i = 0; i < r->count && !im.full; ++i) {
    uint32_t in[@P@_REMOTE_WORDS];
    unsigned char fixed[R_FRESH_BITS + 1];
    memcpy(in, r->belief[i], sizeof in);
    memset(fixed, 0, sizeof fixed);
    r_put_action(in, r_sent(r, (int64_t)r->step - 1));
    im.from = r->belief[i];
    r_enumerate(&im, in, R_STEP, fixed);
  }
  if (im.full) return @P@_REMOTE_FULL;
  memcpy(r->belief, r->next, sizeof(uint32_t) * @P@_REMOTE_WORDS * im.count);
  r->count = im.count;
  return im.count ? 1 : @P@_REMOTE_CONTRADICTION;
}

int @p@_remote_init(@p@_remote* r, const double x0[@P@_REMOTE_PLANT_VALUES], const double u0[@P@_REMOTE_ACTION_VALUES]) {
  unsigned i, a;
  uint64_t combos = 1, combo;
  memset(r, 0, sizeof *r);
  if (!r_cells(x0, r->x0) || !r_action_cells(u0, r->u0)) return @P@_REMOTE_OFF_GRID;
  /* The model's initial states: every slot at its declared value, slots of any value enumerated
     (then the valid ones kept). */
  for (i = 0; i < R_SLOTS; ++i) {
    if (R_INIT_KIND[i] != 3) continue;
    for (a = 0; a < R_SLOT_AXES[i]; ++a) combos *= R_AXIS_POINTS[R_SLOT_FIRST[i] + a];
  }
  for (combo = 0; combo < combos; ++combo) {
    uint32_t b[@P@_REMOTE_WORDS];
    uint64_t rest = combo;
    memset(b, 0, sizeof b);
    for (i = 0; i < R_SLOTS; ++i) {
      uint64_t value[16];
      for (a = 0; a < R_SLOT_AXES[i] && a < 16; ++a) {
        const unsigned ax = R_SLOT_FIRST[i] + a;
        switch (R_INIT_KIND[i]) {
          case 0: value[a] = r->x0[a]; break;
          case 1: value[a] = r->u0[a]; break;
          case 2: value[a] = R_INIT_CODE[ax]; break;
          default: value[a] = rest % R_AXIS_POINTS[ax]; rest /= R_AXIS_POINTS[ax]; break;
        }
      }
      r_put_slot(b, i, value);
    }
    if (!r_walk(b, R_VALID)) continue;
    if (r->count == @P@_REMOTE_CAPACITY) return @P@_REMOTE_FULL;
    memcpy(r->belief[r->count++], b, sizeof b);
  }
  return r->count ? 1 : @P@_REMOTE_CONTRADICTION;
}

int @p@_remote_step(@p@_remote* r, const @p@_packet* received, unsigned count, double action[@P@_REMOTE_ACTION_VALUES]) {
  unsigned i, j, kept = 0;
  int status = 1;
  /* What arrived. */
  for (i = 0; i < count; ++i) {
    const @p@_packet* p = &received[i];
    const uint64_t slot = p->taken_at % @P@_REMOTE_HISTORY;
    if (p->taken_at > r->step || p->taken_at + @P@_REMOTE_HISTORY <= r->step) continue; /* from the future, or too old */
    if (!r_cells(p->state, r->measured[slot])) return @P@_REMOTE_OFF_GRID;
    r->measured_at[slot] = p->taken_at + 1;
    if (p->taken_at + 1 > r->newest) r->newest = p->taken_at + 1;
    if (p->acknowledged && p->taken_at >= 1) {
      const uint64_t at = (p->taken_at - 1) % @P@_REMOTE_HISTORY;
      if (!r_action_cells(p->applied, r->applied[at])) return @P@_REMOTE_OFF_GRID;
      r->applied_at[at] = p->taken_at;
    }
  }
  /* The consistent states. */
  if (r->step > 0) {
    status = r_advance_belief(r);
  } else {
    for (i = 0; i < r->count; ++i) {
      if (r_observed(r, r->belief[i])) memcpy(r->belief[kept++], r->belief[i], sizeof r->belief[i]);
    }
    r->count = kept;
    if (!kept) status = @P@_REMOTE_CONTRADICTION;
  }
  if (status == 1) {
    /* The mode, then the first action in the policy's order that every consistent state admits. */
    int advances = 1;
    status = @P@_REMOTE_NO_ACTION;
    for (i = 0; i < r->count; ++i) {
      if (!r_walk(r->belief[i], R_DOMAIN)) break;
      if (!r_walk(r->belief[i], R_ADVANCE[r->mode])) advances = 0;
    }
    if (i == r->count) {
      unsigned mode = advances ? (r->mode + 1u) % R_MODES : r->mode;
      for (j = 0; j < R_ACTIONS && status != @P@_REMOTE_ACTION; ++j) {
        uint64_t candidate[@P@_REMOTE_ACTION_VALUES];
        r_unflat_action(R_ACTION_ORDER[j], candidate);
        for (i = 0; i < r->count; ++i) {
          uint32_t in[@P@_REMOTE_WORDS];
          memcpy(in, r->belief[i], sizeof in);
          r_put_action(in, candidate);
          if (!r_walk(in, R_PAIRS[mode])) break;
        }
        if (i == r->count) {
          unsigned a;
          uint64_t* sent = r->sent[r->step % @P@_REMOTE_HISTORY];
          for (a = 0; a < @P@_REMOTE_ACTION_VALUES; ++a) {
            sent[a] = candidate[a];
            action[a] = R_ACTION_ETA[a] * (double)candidate[a] + R_ACTION_FIRST[a];
          }
          r->mode = mode;
          status = @P@_REMOTE_ACTION;
        }
      }
    }
  }
  if (status != @P@_REMOTE_ACTION) {
    /* Nothing was sent: the actuator holds; the model's next state still follows some action,
       which the controller cannot know, so it cannot go on. */
    r->count = 0;
  }
  ++r->step;
  return status;
}
)";
  return remote_substitute(c, name);
}

}  // namespace sense::backends
