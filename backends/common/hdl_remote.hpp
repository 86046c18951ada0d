#pragma once
// The remote controller as a clocked HDL entity (backends `vhdl` and
// `verilog`), for models whose belief is always one state (RemoteController::
// not_one_state empty: the `information` rule, `prolonged` on a deterministic
// abstraction). Tracking one state needs no enumeration: each step the entity
// shifts the sent actions, takes a fresh slot from the measurement packet
// that reports it, deduces every other fresh bit from the last state and the
// action sent (the bit G allows, when only one value is allowed), checks the
// result against G, C and the observations, and feeds it to the controller's
// state-to-action netlist (docs/codegen.md, "The remote controller in HDL").
//
// This header holds what both HDLs share: the shape of the entity (bit
// ranges, the measurement buffer), a reference model of it in C++ (the exact
// register-transfer behaviour the HDL implements), and the trace its test
// bench replays, made from runs of the model itself and checked against the
// controller along the way.
#include "emit.hpp"

#include <sense/error.hpp>
#include <sense/plugin/backend.hpp>
#include <sense/remote_controller.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace sense::backends {

// Status codes of the entity's `status` output.
inline constexpr unsigned remote_action = 0;  // `action` holds the action to send
inline constexpr unsigned remote_no_action = 1;  // the state is outside the domain
inline constexpr unsigned remote_contradiction = 2;  // no state of the model explains what was received
inline constexpr unsigned remote_ambiguous = 3;  // a missing measurement leaves more than one state

inline constexpr std::size_t remote_instant_bits = 32;  // the entity's instant counter and packet time stamps

struct HdlRemote {
  const RemoteController* r = nullptr;
  const CodegenModel* m = nullptr;
  struct Range {
    std::size_t first = 0, bits = 0;
  };
  std::vector<Range> slots;  // per remote slot: its bits in the encoded state (contiguous)
  std::vector<std::optional<std::size_t>> fresh_first;  // per remote slot: its first fresh bit, if fresh
  std::size_t state_bits = 0, action_bits = 0, mode_bits = 0, plant_bits = 0;
  std::size_t buffer = 2, buffer_bits = 1;  // measurement buffer entries (a power of two >= 2)
  std::size_t sent_depth = 1;  // sent actions kept: hist[0] is the last one
  std::size_t tracking_outputs() const { return 2 * r->fresh_bits + 2; }
  std::size_t modes() const { return m->modes; }
  // Tracking-netlist outputs: can_be_one i at 2i, can_be_zero i at 2i+1, G at 2F, C at 2F+1.
};

// The shape of the entity, or why there is none.
inline std::optional<HdlRemote> hdl_remote_shape(const BackendRequest& q, std::string& why) {
  if (q.remote == nullptr) {
    why = "the controller's model declares no execution semantics";
    return std::nullopt;
  }
  const RemoteController& r = *q.remote;
  if (r.not_one_state) {
    why = *r.not_one_state;
    return std::nullopt;
  }
  if (r.tracking.outputs().empty()) {
    why = "the host built no one-state tracking";
    return std::nullopt;
  }
  if (r.fresh_bits == 0) {
    why = "the model has no fresh slot";
    return std::nullopt;
  }
  HdlRemote h;
  h.r = &r;
  h.m = &q.model;
  h.state_bits = r.state_bits;
  h.action_bits = r.action_bits;
  h.mode_bits = q.model.mode_bits;
  if (q.model.state_bits != r.state_bits || q.model.action_bits != r.action_bits) {
    throw Error("internal: the remote controller and the state-to-action functions encode different states",
                ErrorCategory::internal);
  }
  for (const RemoteSlot& s : r.slots) {
    HdlRemote::Range range{s.axes.empty() ? 0 : s.axes.front().first_bit, 0};
    for (const CodegenAxis& a : s.axes) {
      if (a.first_bit != range.first + range.bits)
        throw Error("internal: a slot's bits are not contiguous", ErrorCategory::internal);
      range.bits += static_cast<std::size_t>(a.bits);
    }
    h.slots.push_back(range);
  }
  h.fresh_first.assign(r.slots.size(), std::nullopt);
  for (const RemoteController::Fresh& f : r.fresh) h.fresh_first[f.slot] = f.first_bit;
  h.plant_bits = h.slots.at(r.plant_slot).bits;
  std::size_t oldest = 0;
  for (const RemoteObservation& o : r.observations) {
    if (o.kind == Observation::Kind::measurement) {
      oldest = std::max(oldest, static_cast<std::size_t>(o.age));
      if (h.slots[o.slot].bits != h.plant_bits) {
        why = fmt::format("the measured slot {} is not on the plant grid", r.slots[o.slot].name);
        return std::nullopt;
      }
      if (o.flag && h.slots[*o.flag].bits != 1) throw Error("internal: a packet flag of more than one bit");
    } else if (o.kind == Observation::Kind::sent_action) {
      if (o.age < 1) throw Error("internal: a sent action observed before it was sent", ErrorCategory::internal);
      h.sent_depth = std::max(h.sent_depth, static_cast<std::size_t>(o.age));
      if (h.slots[o.slot].bits != h.action_bits) throw Error("internal: a sent-action slot off the action grid");
    } else {
      why = "the model observes more than measurements and sent actions";
      return std::nullopt;
    }
  }
  while (h.buffer < oldest + 1) {
    h.buffer *= 2;
    ++h.buffer_bits;
  }
  for (const RemoteController::Shift& s : r.shift) {
    const std::size_t from = s.source ? h.slots[*s.source].bits : h.action_bits;
    if (from != h.slots[s.target].bits) throw Error("internal: a shift between slots of different widths");
  }
  for (std::size_t i = 0; i < r.slots.size(); ++i) {
    const RemoteInitial& init = r.initial[i];
    if (init.kind == InitialValue::Kind::plant_state && h.slots[i].bits != h.plant_bits)
      throw Error("internal: an initial plant-state slot off the plant grid");
    if (init.kind == InitialValue::Kind::initial_input && h.slots[i].bits != h.action_bits)
      throw Error("internal: an initial-input slot off the action grid");
  }
  return h;
}

// Where each slot of the candidate state comes from after the first instant.
struct SlotSource {
  enum class Kind { keep, slot, action, fresh } kind = Kind::keep;
  std::size_t slot = 0;  // Kind::slot: the source slot
  std::vector<std::size_t> measured_by;  // Kind::fresh: measurement observations reporting it, in order
  bool measured() const { return !measured_by.empty(); }
};

inline std::vector<SlotSource> slot_sources(const HdlRemote& h) {
  const RemoteController& r = *h.r;
  std::vector<SlotSource> out(r.slots.size());
  for (const RemoteController::Shift& sh : r.shift) {
    out[sh.target] = sh.source ? SlotSource{SlotSource::Kind::slot, *sh.source, {}}
                               : SlotSource{SlotSource::Kind::action, 0, {}};
  }
  for (std::size_t i = 0; i < r.slots.size(); ++i) {
    if (!h.fresh_first[i]) continue;
    out[i] = {SlotSource::Kind::fresh, 0, {}};
    for (std::size_t o = 0; o < r.observations.size(); ++o) {
      if (r.observations[o].kind == Observation::Kind::measurement && r.observations[o].slot == i)
        out[i].measured_by.push_back(o);
    }
  }
  return out;
}

// The constant bits of a slot's initial code, LSB first.
inline std::uint64_t initial_code(const HdlRemote& h, std::size_t slot) {
  const RemoteController& r = *h.r;
  std::uint64_t v = 0;
  std::size_t bit = 0;
  for (std::size_t a = 0; a < r.slots[slot].axes.size(); ++a) {
    v |= r.initial[slot].code.at(a) << bit;
    bit += static_cast<std::size_t>(r.slots[slot].axes[a].bits);
  }
  return v;
}

// The entity's shape for a request, or nothing: then the backend says why (the host already
// said so when the model declares no execution semantics or --no-remote was given).
inline std::optional<HdlRemote> hdl_remote_for(const BackendRequest& q) {
  if (q.remote == nullptr) return std::nullopt;
  std::string why;
  std::optional<HdlRemote> h = hdl_remote_shape(q, why);
  if (!h) {
    q.report("no clocked remote controller: " + why +
             "; its belief can hold several states, which the c and cpp backends track");
  }
  return h;
}

// The source of slot i's value at reset, in either HDL: the port x0 or u0, or its code as a
// literal of the slot's width (`literal(code, bits)`).
template <class Literal>
std::string initial_value(const HdlRemote& h, std::size_t i, const Literal& literal) {
  switch (h.r->initial[i].kind) {
    case InitialValue::Kind::plant_state: return "x0";
    case InitialValue::Kind::initial_input: return "u0";
    default: return literal(initial_code(h, i), h.slots[i].bits);
  }
}

inline std::uint64_t bits_value(const std::vector<bool>& b, std::size_t first, std::size_t count) {
  std::uint64_t v = 0;
  for (std::size_t j = 0; j < count; ++j) v |= static_cast<std::uint64_t>(b[first + j]) << j;
  return v;
}
inline void put_bits(std::vector<bool>& b, std::size_t first, std::size_t count, std::uint64_t v) {
  for (std::size_t j = 0; j < count; ++j) b[first + j] = ((v >> j) & 1) != 0;
}

// What the entity answers at one sampling instant.
struct RemoteAnswer {
  unsigned status = remote_action;
  std::uint64_t action = 0;  // encoded action bits
  std::uint64_t mode = 0;  // the mode register after the step
};

// The entity's registers and its step, bit for bit (the reference the test bench checks against).
class OneStateTracker {
 public:
  explicit OneStateTracker(const HdlRemote& h) : h_(h) {}

  void reset(std::uint64_t x0, std::uint64_t u0) {
    const RemoteController& r = *h_.r;
    s_.assign(h_.state_bits, false);
    for (std::size_t i = 0; i < r.slots.size(); ++i) {
      const RemoteInitial& init = r.initial[i];
      switch (init.kind) {
        case InitialValue::Kind::plant_state: put_bits(s_, h_.slots[i].first, h_.slots[i].bits, x0); break;
        case InitialValue::Kind::initial_input: put_bits(s_, h_.slots[i].first, h_.slots[i].bits, u0); break;
        case InitialValue::Kind::code: put_bits(s_, h_.slots[i].first, h_.slots[i].bits, initial_code(h_, i)); break;
        case InitialValue::Kind::any: throw Error("internal: a one-state model with a free initial slot");
      }
    }
    hist_.assign(h_.sent_depth, u0);
    k_ = 0;
    lost_ = false;
    mode_ = 0;
    buffer_.assign(h_.buffer, Entry{});
  }

  // A measurement packet: kept when taken at or before the current instant, within the buffer's reach.
  void packet(std::uint32_t taken_at, std::uint64_t cell) {
    if (taken_at <= k_ && k_ - taken_at < h_.buffer) buffer_[taken_at % h_.buffer] = {true, taken_at, cell};
  }

  RemoteAnswer sample() {
    const RemoteController& r = *h_.r;
    const std::size_t S = h_.state_bits, A = h_.action_bits;
    const std::uint64_t last = hist_[0];
    std::vector<bool> x(r.input_bits(), false);  // state, action, fresh
    std::copy(s_.begin(), s_.end(), x.begin());
    put_bits(x, S, A, last);
    // The candidate state.
    std::vector<bool> c = s_;
    bool ambiguous = false;
    if (k_ > 0) {
      for (const RemoteController::Shift& sh : r.shift) {
        const HdlRemote::Range to = h_.slots[sh.target];
        put_bits(c, to.first, to.bits, sh.source ? bits_value(s_, h_.slots[*sh.source].first, to.bits) : last);
      }
      // The measured slots first (from their packets, else deduced from the state and
      // action), then the hidden ones, whose deduction may read the measured next values.
      for (const bool measured_pass : {true, false}) {
        for (const RemoteController::Fresh& fr : r.fresh) {
          if (fr.measured != measured_pass) continue;
          const HdlRemote::Range range = h_.slots[fr.slot];
          if (const auto measured = measured_pass ? measurement_of(fr.slot) : std::nullopt) {
            put_bits(c, range.first, range.bits, *measured);
          } else {
            for (std::size_t j = 0; j < range.bits; ++j) {
              const std::size_t f = fr.first_bit + j;
              const bool one = r.tracking.evaluate(r.can_be_one[f], x), zero = r.tracking.evaluate(r.can_be_zero[f], x);
              if (one && zero) ambiguous = true;
              c[range.first + j] = one;
            }
          }
          if (measured_pass) {
            for (std::size_t j = 0; j < range.bits; ++j) x[S + A + fr.first_bit + j] = c[range.first + j];
          }
        }
      }
    }
    // Checks: G (after the first instant), C (always at the first, else unless closed), observations.
    bool ok = true;
    if (k_ > 0) {
      std::vector<bool> g = x;
      for (const RemoteController::Fresh& f : r.fresh) {
        const HdlRemote::Range range = h_.slots[f.slot];
        for (std::size_t j = 0; j < range.bits; ++j) g[S + A + f.first_bit + j] = c[range.first + j];
      }
      ok = r.tracking.evaluate(r.tracking_step, g);
    }
    std::vector<bool> cx(r.input_bits(), false);
    std::copy(c.begin(), c.end(), cx.begin());
    if (k_ == 0 || !r.closed) ok = ok && r.tracking.evaluate(r.tracking_valid, cx);
    for (const RemoteObservation& o : r.observations) {
      const HdlRemote::Range range = h_.slots[o.slot];
      const std::uint64_t value = bits_value(c, range.first, range.bits);
      if (o.kind == Observation::Kind::sent_action) {
        ok = ok && value == hist_[static_cast<std::size_t>(o.age) - 1];
        continue;
      }
      const std::uint64_t flag = o.flag ? bits_value(c, h_.slots[*o.flag].first, 1) : 0;
      if (k_ < static_cast<std::uint32_t>(o.age)) {
        ok = ok && (!o.flag || flag == 1);
      } else if (const auto measured = present(k_ - static_cast<std::uint32_t>(o.age))) {
        ok = ok && value == *measured && (!o.flag || flag == 0);
      }
    }
    // The controller on the candidate.
    const CodegenModel& m = *h_.m;
    auto netlist_input = [&](std::uint64_t mode) {
      std::vector<bool> in(m.input_bits(), false);
      std::copy(c.begin(), c.end(), in.begin());
      put_bits(in, S, m.mode_bits, mode);
      return in;
    };
    std::uint64_t next_mode = mode_;
    if (m.dynamic() && m.netlist.evaluate(m.netlist.output("advance").ref, netlist_input(mode_)))
      next_mode = (mode_ + 1) % m.modes;
    const std::vector<bool> acting = netlist_input(next_mode);
    std::uint64_t action = 0;
    for (std::size_t j = 0; j < A; ++j) {
      if (m.netlist.evaluate(m.netlist.output(fmt::format("a{}", j)).ref, acting)) action |= std::uint64_t{1} << j;
    }
    const bool valid = m.netlist.evaluate(m.netlist.output("valid").ref, acting);
    RemoteAnswer answer;
    answer.status = lost_ ? remote_contradiction
        : ambiguous       ? remote_ambiguous
        : !ok             ? remote_contradiction
        : !valid          ? remote_no_action
                          : remote_action;
    answer.action = action;
    if (answer.status == remote_action) {
      s_ = c;
      mode_ = next_mode;
      std::rotate(hist_.rbegin(), hist_.rbegin() + 1, hist_.rend());
      hist_[0] = action;
    } else {
      lost_ = true;
    }
    answer.mode = mode_;
    ++k_;
    return answer;
  }

  const std::vector<bool>& state() const { return s_; }

 private:
  struct Entry {
    bool ok = false;
    std::uint32_t at = 0;
    std::uint64_t cell = 0;
  };
  std::optional<std::uint64_t> present(std::uint32_t t) const {
    const Entry& e = buffer_[t % h_.buffer];
    return e.ok && e.at == t ? std::optional<std::uint64_t>(e.cell) : std::nullopt;
  }
  // The measurement a fresh slot takes at this instant, if one observation reports it.
  std::optional<std::uint64_t> measurement_of(std::size_t slot) const {
    for (const RemoteObservation& o : h_.r->observations) {
      if (o.kind != Observation::Kind::measurement || o.slot != slot || k_ < static_cast<std::uint32_t>(o.age))
        continue;
      if (const auto v = present(k_ - static_cast<std::uint32_t>(o.age))) return v;
    }
    return std::nullopt;
  }

  const HdlRemote& h_;
  std::vector<bool> s_;
  std::vector<std::uint64_t> hist_;
  std::uint32_t k_ = 0;
  bool lost_ = false;
  std::uint64_t mode_ = 0;
  std::vector<Entry> buffer_;
};

// The test bench's trace: one line per clock cycle, a binary string MSB first,
//   kind (2 bits) | payload, LSB aligned:
//   10 reset:  u0 (action bits) | x0 (plant bits)
//   01 packet: taken_at (32 bits) | cell (plant bits)
//   00 sample: mode (mode bits) | action (action bits) | status (2 bits), what the entity must answer
struct RemoteTrace {
  std::string lines;
  std::size_t cycles = 0, samples = 0, runs = 0, width = 0;
  std::size_t answered[4] = {0, 0, 0, 0};  // samples by expected status
};

inline std::size_t remote_trace_width(const HdlRemote& h) {
  return 2 +
      std::max({remote_instant_bits + h.plant_bits, h.plant_bits + h.action_bits, 2 + h.action_bits + h.mode_bits});
}

namespace detail {

// Every fresh assignment G allows from `in` (state and action set), up to `cap`.
inline void successors(const RemoteController& r, BooleanNetlist::Ref ref, std::vector<bool>& in,
                       std::vector<bool>& fixed, std::vector<std::vector<bool>>& out, std::size_t cap) {
  if (ref == BooleanNetlist::zero || out.size() >= cap) return;
  const std::size_t base = r.state_bits + r.action_bits;
  if (ref == BooleanNetlist::one) {
    std::vector<std::size_t> free;
    for (std::size_t i = 0; i < r.fresh_bits; ++i) {
      if (!fixed[i]) free.push_back(i);
    }
    for (std::uint64_t combo = 0; combo < (std::uint64_t{1} << std::min<std::size_t>(free.size(), 20)); ++combo) {
      if (out.size() >= cap) return;
      for (std::size_t i = 0; i < free.size(); ++i) in[base + free[i]] = ((combo >> i) & 1) != 0;
      out.push_back(std::vector<bool>(in.begin() + static_cast<std::ptrdiff_t>(base), in.end()));
    }
    return;
  }
  const BooleanNetlist::Node& n = r.netlist.node(ref);
  if (n.input < base) {
    successors(r, in[n.input] ? n.high : n.low, in, fixed, out, cap);
    return;
  }
  const std::size_t f = n.input - base;
  if (fixed[f]) {
    successors(r, in[n.input] ? n.high : n.low, in, fixed, out, cap);
    return;
  }
  fixed[f] = true;
  in[n.input] = false;
  successors(r, n.low, in, fixed, out, cap);
  in[n.input] = true;
  successors(r, n.high, in, fixed, out, cap);
  fixed[f] = false;
}

inline std::string trace_line(const HdlRemote& h, unsigned kind,
                              const std::vector<std::pair<std::uint64_t, std::size_t>>& fields) {
  std::vector<bool> bits(remote_trace_width(h), false);
  std::size_t at = 0;
  for (const auto& [value, count] : fields) {
    put_bits(bits, at, count, value);
    at += count;
  }
  bits[bits.size() - 2] = (kind & 1) != 0;
  bits[bits.size() - 1] = (kind & 2) != 0;
  return bit_string(bits) + "\n";
}

}  // namespace detail

// Runs of the model itself, their measurements delivered as packets, and what
// the entity must answer. Clean runs (every packet in time, some duplicates
// stale or from the future, which the entity ignores) must act at every
// instant with the controller's action at the model's state: the reference is
// checked on them. Then runs that lose packets and one run with a packet that
// contradicts the model, answered as the reference answers. Empty when no
// initial state of the domain was found.
inline RemoteTrace remote_trace(const HdlRemote& h, std::uint64_t seed, std::size_t instants) {
  const RemoteController& r = *h.r;
  const CodegenModel& m = *h.m;
  std::mt19937_64 rng(seed);
  RemoteTrace t;
  t.width = remote_trace_width(h);
  OneStateTracker tracker(h);
  const RemoteSlot& plant = r.slots[r.plant_slot];
  auto random_cell = [&] {
    std::uint64_t cell = 0;
    std::size_t bit = 0;
    for (const CodegenAxis& a : plant.axes) {
      cell |= std::uniform_int_distribution<std::uint64_t>(0, a.points - 1)(rng) << bit;
      bit += static_cast<std::size_t>(a.bits);
    }
    return cell;
  };
  auto random_action = [&] {
    std::uint64_t u = 0;
    for (const CodegenAxis& a : r.action_axes)
      u |= std::uniform_int_distribution<std::uint64_t>(0, a.points - 1)(rng) << a.first_bit;
    return u;
  };
  auto emit = [&](unsigned kind, const std::vector<std::pair<std::uint64_t, std::size_t>>& fields) {
    t.lines += detail::trace_line(h, kind, fields);
    ++t.cycles;
  };
  enum class Run { clean, lossy, contradicted };
  const std::vector<Run> runs{Run::clean, Run::clean, Run::clean,       Run::clean,
                              Run::lossy, Run::lossy, Run::contradicted};
  for (const Run kind : runs) {
    // An initial state the controller acts on.
    std::uint64_t x0 = 0, u0 = 0;
    bool found = false;
    for (int attempt = 0; attempt < 5000 && !found; ++attempt) {
      x0 = random_cell();
      u0 = random_action();
      tracker.reset(x0, u0);
      found = tracker.sample().status == remote_action;
    }
    if (!found) return {};
    // The model's run from it: its states, the controller's actions (ideal tracking), and
    // for each measurement observation the value it reports.
    std::vector<std::vector<bool>> states;
    {
      OneStateTracker ideal(h);
      ideal.reset(x0, u0);
      std::vector<bool> s = ideal.state();
      std::uint64_t mode = 0;
      for (std::size_t k = 0; k < instants; ++k) {
        // The controller's action at s (mode logic as in the entity).
        std::vector<bool> in(m.input_bits(), false);
        std::copy(s.begin(), s.end(), in.begin());
        put_bits(in, h.state_bits, m.mode_bits, mode);
        if (m.dynamic() && m.netlist.evaluate(m.netlist.output("advance").ref, in)) mode = (mode + 1) % m.modes;
        put_bits(in, h.state_bits, m.mode_bits, mode);
        if (!m.netlist.evaluate(m.netlist.output("valid").ref, in)) break;  // left the domain: end of the run
        states.push_back(s);
        std::uint64_t a = 0;
        for (std::size_t j = 0; j < h.action_bits; ++j) {
          if (m.netlist.evaluate(m.netlist.output(fmt::format("a{}", j)).ref, in)) a |= std::uint64_t{1} << j;
        }
        std::vector<bool> x(r.input_bits(), false);
        std::copy(s.begin(), s.end(), x.begin());
        put_bits(x, h.state_bits, h.action_bits, a);
        std::vector<bool> fixed(r.fresh_bits, false);
        std::vector<std::vector<bool>> next;
        detail::successors(r, r.step, x, fixed, next, 4096);
        std::shuffle(next.begin(), next.end(), rng);
        std::vector<bool> s2 = s;
        for (const RemoteController::Shift& sh : r.shift) {
          const HdlRemote::Range to = h.slots[sh.target];
          put_bits(s2, to.first, to.bits, sh.source ? bits_value(s, h.slots[*sh.source].first, to.bits) : a);
        }
        bool moved = false;
        for (const std::vector<bool>& f : next) {
          std::vector<bool> candidate = s2;
          for (const RemoteController::Fresh& fr : r.fresh) {
            const HdlRemote::Range range = h.slots[fr.slot];
            for (std::size_t j = 0; j < range.bits; ++j) candidate[range.first + j] = f[fr.first_bit + j];
          }
          std::vector<bool> cx(r.input_bits(), false);
          std::copy(candidate.begin(), candidate.end(), cx.begin());
          if (!r.closed && !r.tracking.evaluate(r.tracking_valid, cx)) continue;
          s = candidate;
          moved = true;
          break;
        }
        if (!moved) break;
      }
    }
    // The packets: the measurement taken at t reported at instant t + age arrives at an instant in [t, t + age].
    std::vector<std::vector<std::pair<std::uint32_t, std::uint64_t>>> arriving(states.size());
    for (std::size_t k = 0; k < states.size(); ++k) {
      for (const RemoteObservation& o : r.observations) {
        if (o.kind != Observation::Kind::measurement || k < static_cast<std::size_t>(o.age)) continue;
        const std::size_t taken = k - static_cast<std::size_t>(o.age);
        const std::uint64_t cell = bits_value(states[k], h.slots[o.slot].first, h.slots[o.slot].bits);
        if (kind == Run::lossy && std::uniform_int_distribution<int>(0, 99)(rng) < 15) continue;
        arriving[std::uniform_int_distribution<std::size_t>(taken, k)(rng)].push_back(
            {static_cast<std::uint32_t>(taken), cell});
      }
    }
    if (kind == Run::contradicted) {
      // The first packet after half the run reports a random cell (which the model
      // does not reach, unless the plant's image happens to hold it).
      const auto later = std::find_if(arriving.begin() + static_cast<std::ptrdiff_t>(states.size() / 2), arriving.end(),
                                      [](const auto& packets) { return !packets.empty(); });
      if (later != arriving.end()) later->front().second = random_cell();
    }
    // The cycles, with the reference's answers.
    emit(2, {{x0, h.plant_bits}, {u0, h.action_bits}});
    tracker.reset(x0, u0);
    for (std::size_t k = 0; k < states.size(); ++k) {
      if (kind == Run::clean && std::uniform_int_distribution<int>(0, 99)(rng) < 10) {
        // Stale (out of the buffer's reach) or future packets with any cell: ignored.
        const bool future = std::uniform_int_distribution<int>(0, 1)(rng) == 1;
        if (future || k >= h.buffer) {
          const auto at = static_cast<std::uint32_t>(future ? k + 1 : k - h.buffer);
          const std::uint64_t cell = random_cell();
          emit(1, {{cell, h.plant_bits}, {at, remote_instant_bits}});
          tracker.packet(at, cell);
        }
      }
      std::shuffle(arriving[k].begin(), arriving[k].end(), rng);
      for (const auto& [at, cell] : arriving[k]) {
        emit(1, {{cell, h.plant_bits}, {at, remote_instant_bits}});
        tracker.packet(at, cell);
      }
      const RemoteAnswer a = tracker.sample();
      if (kind == Run::clean && (a.status != remote_action || tracker.state() != states[k])) {
        throw Error(fmt::format("internal: the one-state remote controller loses the model's run at instant {} "
                                "(status {})",
                                k, a.status),
                    ErrorCategory::internal);
      }
      emit(0, {{a.status, 2}, {a.action, h.action_bits}, {a.mode, h.mode_bits}});
      ++t.samples;
      ++t.answered[a.status];
    }
    ++t.runs;
  }
  return t;
}

// The README's section on the clocked remote controller.
inline std::string hdl_remote_readme(const HdlRemote& h, const std::string& name, const std::string& ext,
                                     const RemoteTrace& t) {
  const RemoteController& r = *h.r;
  std::string s = "## The remote controller\n\n";
  s += fmt::format(
      "`{0}_remote.{1}` holds the complete remote controller as a clocked entity `{0}_remote`: the model's belief is\n"
      "always one state, which it keeps in a register. Ports:\n\n",
      name, ext);
  s += fmt::format(
      "- in: `clk`; `rst` (synchronous: instant 0, the initial state from `x0` ({0} bits: the plant cell, axis\n"
      "  indices LSB first) and `u0` ({1} bits, the encoded action the actuator applies first));\n"
      "- in: `pkt_valid`, `pkt_taken_at` ({2} bits, the sampling instant the measurement was taken at, counted from\n"
      "  0), `pkt_cell` ({0} bits): a measurement packet, stored at the rising edge (not while `sample` is high);\n"
      "  a packet from the future or more than {3} instants old is ignored;\n"
      "- in: `sample`: one sampling instant; at this rising edge the entity steps;\n"
      "- out: `action` ({1} bits), `status` (2 bits: 0 act, 1 outside the domain, 2 contradiction: no state of\n"
      "  the model explains what was received, 3 ambiguous: a measurement it needs is missing and the plant\n"
      "  does not determine it){4}; `instant`, the instant of the next sample. After a status other than 0 the\n"
      "  entity answers 2 until reset: the actuator holds and the model no longer knows its input.\n\n",
      h.plant_bits, h.action_bits, remote_instant_bits, h.buffer - 1,
      h.m->dynamic() ? fmt::format("; `mode` ({} bits), the mode register", h.mode_bits) : "");
  s += fmt::format(
      "Each step it shifts the sent actions, takes each fresh slot from the packet that reports it, deduces every\n"
      "other bit from the last state and the action sent, checks the state against the model's step (G){0} and\n"
      "what it observed, and drives the state-to-action netlist (entity `{1}`) with it. Quantising measurements\n"
      "(index = lround((v - first)/eta)) is the sensor side's job.\n\n",
      r.closed ? "" : ", its valid set (C)", name);
  s += fmt::format(
      "`tb_{0}_remote.{1}` replays `{0}_remote_trace.txt`: {2} runs of the model ({3} sampling instants, packets in\n"
      "any order, duplicates that are stale or from the future), of which some lose packets and one receives a\n"
      "packet the model cannot explain; every answer is compared ({4} act, {5} outside the domain, {6}\n"
      "contradiction, {7} ambiguous).\n\n",
      name, ext, t.runs, t.samples, t.answered[0], t.answered[1], t.answered[2], t.answered[3]);
  return s;
}

}  // namespace sense::backends
