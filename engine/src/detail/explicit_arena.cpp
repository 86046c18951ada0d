#include "detail/explicit_arena.hpp"

#include "detail/bdd_walk.hpp"
#include "detail/flat_diagram.hpp"
#include "detail/truth_table.hpp"

#include <sense/count.hpp>
#include <sense/error.hpp>

#include <fmt/format.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <bit>
#include <map>
#include <optional>
#include <set>
#include <thread>

namespace sense::detail {
namespace {

bool contains(const std::vector<std::size_t>& v, std::size_t x) { return std::find(v.begin(), v.end(), x) != v.end(); }

// Runs body(begin, end) over [0, n) in `threads` contiguous chunks.
template <class Body>
void in_parallel(std::size_t n, unsigned threads, Body&& body) {
  if (threads <= 1 || n < 4096) {
    body(std::size_t{0}, n);
    return;
  }
  std::vector<std::thread> pool;
  const std::size_t chunk = (n + threads - 1) / threads;
  for (unsigned t = 0; t < threads; ++t) {
    const std::size_t b = std::min(n, t * chunk), e = std::min(n, b + chunk);
    if (b < e) pool.emplace_back([&body, b, e] { body(b, e); });
  }
  for (std::thread& t : pool) t.join();
}

// For each value of a slot (its axes' indices, axis 0 fastest): its bits in the index of a
// truth table over the codec's variables; the slot's axes are the codec's components from `first`.
std::vector<std::uint64_t> index_bits(const SpaceCodec& codec, const Slot& slot, std::size_t first) {
  std::vector<std::uint64_t> out(slot.grid.points());
  for (std::uint64_t v = 0; v < out.size(); ++v) {
    std::uint64_t rest = v, bits = 0;
    for (std::size_t axis = 0; axis < slot.domains.size(); ++axis) {
      bits |= static_cast<std::uint64_t>(codec.key_part(first + axis, rest % slot.domains[axis].size));
      rest /= slot.domains[axis].size;
    }
    out[v] = bits;
  }
  return out;
}

// A slot's value (axis 0 fastest) from the axis indices of an Element starting at `at`, which moves on.
std::uint64_t slot_value(const Slot& slot, const Element& e, std::size_t& at) {
  std::uint64_t value = 0, radix = 1;
  for (std::size_t axis = 0; axis < slot.domains.size(); ++axis, ++at) {
    value += e[at] * radix;
    radix *= slot.domains[axis].size;
  }
  return value;
}

// The minterms of a BDD over a space whose slots' values weigh linearly in two sums (G's key
// from the current copies, the successor's part from the next ones): each variable adds its
// weights when it is 1, so a walk carries the sums instead of decoding every minterm (the
// product with an automaton gives G 10^8 transitions: 13 s decoded, a second this way).
// Minterms with a code off an axis's grid are reported apart (off_grid).
class LinearMinterms {
 public:
  // weights: per space slot copy, what one unit of its value adds to the key and to the part.
  LinearMinterms(const Layout& layout, const Space& space,
                 const std::vector<std::pair<std::uint64_t, std::uint64_t>>& weights) {
    std::vector<int> vars;
    struct Bit {
      int var;
      std::uint64_t key, part;
      std::size_t axis;
      std::uint64_t code;
    };
    std::vector<Bit> bits;
    for (std::size_t i = 0; i < space.size(); ++i) {
      const Slot& slot = layout.slot(space[i].slot);
      std::uint64_t radix = 1;
      for (const Domain& d : slot.domains) {
        const std::vector<int>& v = d.vars(space[i].copy);
        for (std::size_t j = 0; j < v.size(); ++j) {
          const std::uint64_t unit = radix << j;
          bits.push_back(
              {v[j], unit * weights[i].first, unit * weights[i].second, sizes_.size(), std::uint64_t{1} << j});
        }
        if (d.size < (std::uint64_t{1} << v.size())) ranged_.push_back(sizes_.size());
        sizes_.push_back(d.size);
        radix *= d.size;
      }
    }
    std::sort(bits.begin(), bits.end(),
              [](const Bit& a, const Bit& b) { return bdd_var2level(a.var) < bdd_var2level(b.var); });
    for (const Bit& b : bits) {
      level_.push_back(bdd_var2level(b.var));
      key_.push_back(b.key);
      part_.push_back(b.part);
      axis_.push_back(b.axis);
      code_.push_back(b.code);
    }
  }

  // visit(key, part) for each minterm on the grid, on `threads` threads (visit must allow
  // that); true when some minterm is off it.
  template <class Visit>
  bool for_each(const bdd& f, unsigned threads, Visit&& visit) {
    // A plain copy of f, each node with the position of its variable (BuDDy's accessors
    // are calls into the library: half the walk's time).
    const FlatDiagram flat(f);
    position_.assign(flat.size(), 0);
    for (std::uint32_t i = 2; i < position_.size(); ++i) {
      const int level = bdd_var2level(flat.node(i).var);
      position_[i] = static_cast<std::size_t>(std::find(level_.begin(), level_.end(), level) - level_.begin());
    }
    // The walks below the top variables' values, shared out among the threads (the walk is
    // bound by the visits' random writes, which the threads overlap).
    const std::size_t depth = threads > 1 ? std::min<std::size_t>(level_.size(), 6) : 0;
    std::vector<Walk> walks;
    std::vector<std::uint64_t> codes(sizes_.size(), 0);
    split(flat, flat.root(), 0, 0, 0, codes, depth, walks);
    std::atomic<std::size_t> next{0};
    std::atomic<bool> off_grid{false};
    auto work = [&] {
      bool off = false;
      for (std::size_t i; (i = next.fetch_add(1)) < walks.size();) {
        Walk& w = walks[i];
        walk(flat, w.node, w.p, w.key, w.part, w.codes, off, visit);
      }
      if (off) off_grid = true;
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads && walks.size() > 1; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    return off_grid;
  }

 private:
  struct Walk {
    std::uint32_t node;
    std::size_t p;
    std::uint64_t key, part;
    std::vector<std::uint64_t> codes;
  };
  // The walks from position `depth` on: as walk, down to there.
  void split(const FlatDiagram& flat, std::uint32_t node, std::size_t p, std::uint64_t key, std::uint64_t part,
             std::vector<std::uint64_t>& codes, std::size_t depth, std::vector<Walk>& walks) const {
    if (node == 0) return;
    if (p == depth) {
      walks.push_back({node, p, key, part, codes});
      return;
    }
    const std::size_t q = node == 1 ? level_.size() : position_[node];
    std::uint32_t low = node, high = node;
    if (p == q) {
      low = flat.node(node).low;
      high = flat.node(node).high;
    }
    split(flat, low, p + 1, key, part, codes, depth, walks);
    codes[axis_[p]] += code_[p];
    split(flat, high, p + 1, key + key_[p], part + part_[p], codes, depth, walks);
    codes[axis_[p]] -= code_[p];
  }

  template <class Visit>
  void walk(const FlatDiagram& flat, std::uint32_t node, std::size_t p, std::uint64_t key, std::uint64_t part,
            std::vector<std::uint64_t>& codes, bool& off_grid, Visit& visit) const {
    if (node == 0) return;
    const std::size_t n = level_.size();
    // The next variable the node tests (n at the leaf); the ones above it are free.
    const std::size_t q = node == 1 ? n : position_[node];
    if (p < q) {
      walk(flat, node, p + 1, key, part, codes, off_grid, visit);  // free variable p = 0
      codes[axis_[p]] += code_[p];
      walk(flat, node, p + 1, key + key_[p], part + part_[p], codes, off_grid, visit);
      codes[axis_[p]] -= code_[p];
      return;
    }
    if (q == n) {
      for (std::size_t a : ranged_) {
        if (codes[a] >= sizes_[a]) {
          off_grid = true;
          return;
        }
      }
      visit(key, part);
      return;
    }
    const FlatDiagram::Node& d = flat.node(node);
    walk(flat, d.low, q + 1, key, part, codes, off_grid, visit);
    codes[axis_[q]] += code_[q];
    walk(flat, d.high, q + 1, key + key_[q], part + part_[q], codes, off_grid, visit);
    codes[axis_[q]] -= code_[q];
  }

  std::vector<std::size_t> position_;  // per flat node
  std::vector<int> level_;
  std::vector<std::uint64_t> key_, part_, code_, sizes_;
  std::vector<std::size_t> axis_, ranged_;
};

// The slots of which f reads the current copy.
std::vector<std::size_t> current_slots_of(const bdd& f, const Layout& layout) {
  std::vector<std::size_t> out;
  const bdd support = bdd_support(f);
  for (bdd v = support; v != bddtrue && v != bddfalse; v = bdd_high(v)) {
    const Variable& var = layout.variables().at(static_cast<std::size_t>(bdd_var(v) - layout.first_variable()));
    if (var.copy == Copy::current && !contains(out, var.slot)) out.push_back(var.slot);
  }
  return out;
}

// Whether parts P_c give G on the grid as the arena plays them: G(s) = ⋃ P_c(s) where every
// P_c(s) is nonempty, and empty elsewhere.
bool union_of(const std::vector<bdd>& parts, const bdd& step, const bdd& fresh_cube, const bdd& on_grid) {
  bdd any = bddfalse, every = bddtrue;
  for (const bdd& p : parts) {
    any |= p;
    every &= bdd_exist(p, fresh_cube);
  }
  return (every & any & on_grid) == (step & on_grid);
}

// G as such parts, each reading fewer slots, or {G}. For each slot v that G reads, the part
// without v: where some v enables the state, the successors that every enabled v gives
// (∃v. E ∧ ∀v. (E → G) on v's grid, E = ∃ fresh'. G). For the window of rule information,
// y' ∈ F(y, w_i) for some i and every F(y, w_i) nonempty, the part without w_j is F(y, w_i)
// where the other w are enabled; the parts are split again until none splits, and kept only
// when they give G exactly.
std::vector<bdd> split_step(const bdd& step, const Layout& layout, const bdd& fresh_cube, const bdd& on_grid,
                            std::size_t depth = 0) {
  const std::vector<std::size_t> read = current_slots_of(step, layout);
  if (read.size() < 2 || depth > 8) return {step};
  const bdd enabled = bdd_exist(step, fresh_cube);
  std::vector<bdd> candidates;
  for (std::size_t v : read) {
    const SlotRef ref{v, Copy::current};
    const bdd cube = layout.cube({ref});
    const bdd part = bdd_exist(enabled, cube) & bdd_forall(step | !enabled | !layout.valid(ref), cube);
    if (part != bddfalse && std::find(candidates.begin(), candidates.end(), part) == candidates.end())
      candidates.push_back(part);
  }
  if (candidates.size() < 2 || !union_of(candidates, step, fresh_cube, on_grid)) return {step};
  std::vector<bdd> out;
  for (const bdd& c : candidates) {
    for (const bdd& p : split_step(c, layout, fresh_cube, on_grid, depth + 1)) {
      if (std::find(out.begin(), out.end(), p) == out.end()) out.push_back(p);
    }
  }
  if (out.size() > ExplicitArena::max_parts || !union_of(out, step, fresh_cube, on_grid)) return {step};
  return out;
}

// split_step on each value of the small slots in `modes` (rule information's warm-up phase:
// y' = y before the first measurement, the window after it), the parts of every value put
// side by side (a value with fewer parts repeats its last, which changes neither the union nor
// where every part has a successor); kept when every part reads fewer slots than G. They give G
// exactly: the values are disjoint and split_step checked each value's parts.
std::vector<bdd> parts_of(const bdd& step, const Layout& layout, const bdd& fresh_cube, const bdd& on_grid,
                          const std::vector<std::size_t>& modes) {
  std::vector<bdd> values{bddtrue};  // every assignment of the mode slots, as point BDDs
  Space mode_space;
  for (std::size_t s : modes) {
    std::vector<bdd> next;
    for (std::uint64_t k = 0; k < layout.slot(s).grid.points(); ++k) {
      const bdd point = layout.point({s, Copy::current}, std::vector<std::uint64_t>{k});
      for (const bdd& v : values) next.push_back(v & point);
    }
    values = std::move(next);
    mode_space.push_back({s, Copy::current});
  }
  if (values.size() > 64) return {step};
  const bdd mode_cube = layout.cube(mode_space);
  std::vector<std::pair<bdd, std::vector<bdd>>> per_value;
  std::size_t k = 1;
  for (const bdd& v : values) {
    const bdd cofactor = bdd_exist(step & v, mode_cube);
    per_value.emplace_back(v, split_step(cofactor, layout, fresh_cube, on_grid));
    k = std::max(k, per_value.back().second.size());
  }
  if (k < 2 || k > ExplicitArena::max_parts) return {step};
  std::vector<bdd> parts(k, bddfalse);
  for (const auto& [v, split] : per_value) {
    for (std::size_t c = 0; c < k; ++c) parts[c] |= v & split[std::min(c, split.size() - 1)];
  }
  const std::size_t read = current_slots_of(step, layout).size();
  for (const bdd& p : parts) {
    if (current_slots_of(p, layout).size() >= read) return {step};
  }
  return parts;
}

}  // namespace

namespace {

// Bit i for each i < n with ranks[i] − 1 below `below` (a rank of 0 wraps around: never below).
// Reads up to 15 entries past n: the rank arrays are padded.
std::uint64_t ranks_below(const std::uint16_t* ranks, std::uint64_t n, std::uint16_t below) {
  std::uint64_t out = 0;
#if defined(__SSE2__)
  // Sixteen at a time: SSE2 compares signed, so both sides move by 2^15.
  const __m128i one = _mm_set1_epi16(1), flip = _mm_set1_epi16(static_cast<short>(0x8000));
  const __m128i limit = _mm_xor_si128(_mm_set1_epi16(static_cast<short>(below)), flip);
  for (std::uint64_t i = 0; i < n; i += 16) {
    const __m128i* at = reinterpret_cast<const __m128i*>(ranks + i);
    const __m128i lo = _mm_xor_si128(_mm_sub_epi16(_mm_loadu_si128(at), one), flip);
    const __m128i hi = _mm_xor_si128(_mm_sub_epi16(_mm_loadu_si128(at + 1), one), flip);
    const __m128i bytes = _mm_packs_epi16(_mm_cmplt_epi16(lo, limit), _mm_cmplt_epi16(hi, limit));
    out |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm_movemask_epi8(bytes))) << i;
  }
  return n >= 64 ? out : out & ((std::uint64_t{1} << n) - 1);
#else
  for (std::uint64_t i = 0; i < n; ++i) out |= std::uint64_t{static_cast<std::uint16_t>(ranks[i] - 1) < below} << i;
  return out;
#endif
}

std::uint64_t count_bits(const ExplicitArena::Bits& a) {
  std::uint64_t n = 0;
  for (std::uint64_t w : a) {
    if (w) n += static_cast<std::uint64_t>(std::popcount(w));
  }
  return n;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
// The build targets baseline x86-64, where std::popcount is a library call; the fixed points
// count their sets every iteration (a tenth of a reach on a converter), so the CPU's
// instruction is used where it has one.
__attribute__((target("popcnt"))) std::uint64_t count_bits_popcnt(const ExplicitArena::Bits& a) {
  std::uint64_t n = 0;
  for (std::uint64_t w : a) n += static_cast<std::uint64_t>(__builtin_popcountll(w));
  return n;
}
#endif

}  // namespace

std::uint64_t count_of(const ExplicitArena::Bits& a) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  static const bool has_popcnt = __builtin_cpu_supports("popcnt");
  if (has_popcnt) return count_bits_popcnt(a);
#endif
  return count_bits(a);
}

std::unique_ptr<ExplicitArena> ExplicitArena::make(const Game& game, std::uint64_t max_bytes, std::string& why_not) {
  const NcsModel& m = game.model();
  const Layout& layout = *m.layout;
  std::vector<std::size_t> slots;  // the arena's state slots, in the game's order
  for (const SlotRef& r : game.state_space()) slots.push_back(r.slot);

  // Where each slot's next value comes from: the action, another slot, or G.
  std::optional<std::size_t> receiver;
  std::map<std::size_t, std::size_t> source;
  for (const auto& [from, to] : m.shift) {
    if (!contains(slots, to)) continue;
    if (from == m.input) {
      if (receiver) {
        why_not = "two slots copy the action";
        return nullptr;
      }
      receiver = to;
    } else if (contains(slots, from)) {
      source[to] = from;
    } else {
      why_not = fmt::format("slot {} copies a slot outside the arena", layout.slot(to).name);
      return nullptr;
    }
  }
  if (!receiver) {
    why_not = "no slot copies the action";
    return nullptr;
  }
  const Slot& receiver_slot = layout.slot(*receiver);
  if (receiver_slot.grid.points_approx() > 64) {
    why_not = fmt::format("the action has {} values (at most 64)", receiver_slot.grid.points_approx());
    return nullptr;
  }
  for (std::size_t f : m.fresh) {
    if (!contains(slots, f)) {
      why_not = fmt::format("fresh slot {} is outside the arena", layout.slot(f).name);
      return nullptr;
    }
  }
  for (std::size_t s : slots) {
    if (s != *receiver && !contains(m.fresh, s) && !source.count(s)) {
      why_not = fmt::format("slot {} is neither fresh nor a copy", layout.slot(s).name);
      return nullptr;
    }
  }
  // G without the slots it reads for their valid codes only (the action among them): the
  // arena holds grid points alone, where those constraints hold.
  bdd step = game.step();
  for (std::size_t s : current_slots_of(step, layout)) {
    const SlotRef ref{s, Copy::current};
    const bdd without = bdd_exist(step, layout.cube({ref}));
    if ((without & layout.valid(ref)) == step) step = without;
  }
  // G may tie the action to the state alone (u0 while no measurement has arrived): then it
  // is G' ∧ A(s, a), and the arena keeps A as a mask of actions per value of the slots it reads.
  // Where it ties the action to the successor (an actuator delay of 0: y' ∈ F(y, a)), the parts
  // that read it are keyed by it too, and each action is checked against its own successors.
  bdd admit = bddtrue;
  bool reads_action = false;
  {
    Space fresh_next;
    for (std::size_t f : m.fresh) fresh_next.push_back({f, Copy::next});
    const bdd input_cube = layout.cube({{m.input, Copy::current}});
    const bdd without = bdd_exist(step, input_cube);
    // Where G reads the action, enabled: the states and actions with a successor.
    const bdd enabled = without == step ? bddtrue : bdd_exist(step, layout.cube(fresh_next));
    if (without == step) {
      // G reads no action.
    } else if ((without & enabled) != step) {
      reads_action = true;
    } else {
      admit = enabled;
      // Only where some action is enabled does A matter: restricted to there it reads the few
      // slots that tie the action (rule information's warm-up phase), not every slot that
      // enables a state, whose minterms would be most of the arena's making.
      const bdd simpler = bdd_simplify(admit, bdd_exist(without, layout.cube(fresh_next)));
      if ((without & simpler) == step) admit = simpler;
      step = without;
    }
  }
  std::vector<std::size_t> admit_read;
  {
    const bdd support = bdd_support(admit);
    for (bdd v = support; v != bddtrue && v != bddfalse; v = bdd_high(v)) {
      const Variable& var = layout.variables().at(static_cast<std::size_t>(bdd_var(v) - layout.first_variable()));
      if (var.slot == m.input) continue;
      if (!contains(slots, var.slot)) {
        why_not = "G's admissible actions read a slot outside the arena";
        return nullptr;
      }
      if (!contains(admit_read, var.slot)) admit_read.push_back(var.slot);
    }
  }
  // The slots G reads.
  std::vector<std::size_t> read;
  {
    const bdd support = bdd_support(step);
    for (bdd v = support; v != bddtrue && v != bddfalse; v = bdd_high(v)) {
      const Variable& var = layout.variables().at(static_cast<std::size_t>(bdd_var(v) - layout.first_variable()));
      if (var.slot == m.input) continue;  // reads_action: keyed by it
      if (var.copy == Copy::next) {
        if (!contains(m.fresh, var.slot)) {
          why_not = "G constrains a slot that is not fresh";
          return nullptr;
        }
      } else if (!contains(slots, var.slot)) {
        why_not = "G reads a slot outside the arena";
        return nullptr;
      } else if (!contains(read, var.slot)) {
        read.push_back(var.slot);
      }
    }
  }

  std::unique_ptr<ExplicitArena> a(new ExplicitArena);
  const SpaceCodec codec(layout, game.state_space());
  a->table_vars_ = codec.sorted_vars();
  // G's parts (G itself when it does not split), each with the slots it reads in the arena's order.
  struct PartPlan {
    bdd step;
    Space space;  // the read slots' current copies, then the fresh next ones
    double keys = 1;
    std::map<std::size_t, std::uint64_t> key_stride;
  };
  std::vector<PartPlan> plans;
  {
    Space fresh_next, read_current;
    for (std::size_t f : m.fresh) fresh_next.push_back({f, Copy::next});
    for (std::size_t s : read) read_current.push_back({s, Copy::current});
    if (reads_action) read_current.push_back({m.input, Copy::current});
    // The mode slots: small one-axis slots G reads that hold no action (the warm-up phase).
    std::set<std::size_t> actions{*receiver};
    for (bool grown = true; grown;) {
      grown = false;
      for (const auto& [to, from] : source) {
        if (actions.count(from) && actions.insert(to).second) grown = true;
      }
    }
    std::vector<std::size_t> modes;
    for (std::size_t s : read) {
      const Slot& slot = layout.slot(s);
      if (!actions.count(s) && slot.domains.size() == 1 && slot.grid.points() <= 16) modes.push_back(s);
    }
    for (const bdd& part : parts_of(step, layout, layout.cube(fresh_next), layout.valid(read_current), modes)) {
      PartPlan plan;
      plan.step = part;
      const std::vector<std::size_t> part_read = current_slots_of(part, layout);
      std::uint64_t k = 1;
      for (std::size_t s : slots) {
        if (!contains(part_read, s)) continue;
        plan.space.push_back({s, Copy::current});
        plan.keys *= layout.slot(s).grid.points_approx();
        plan.key_stride[s] = k;
        k *= layout.slot(s).grid.points();
      }
      if (contains(part_read, m.input)) {
        plan.space.push_back({m.input, Copy::current});
        plan.keys *= layout.slot(m.input).grid.points_approx();
        plan.key_stride[m.input] = k;
      }
      for (const SlotRef& f : fresh_next) plan.space.push_back(f);
      plans.push_back(std::move(plan));
    }
  }
  // Sizes first: the words, the truth table of the conversions, G's keys and successors.
  double words = 1, keys = 0, transitions = 0;
  for (std::size_t s : slots) {
    if (s != *receiver) words *= layout.slot(s).grid.points_approx();
  }
  for (const PartPlan& plan : plans) {
    keys += plan.keys;
    transitions += count_minterms(plan.step, SpaceCodec(layout, plan.space).sorted_vars()).convert_to<double>();
  }
  const double table_bytes = std::ldexp(1.0, static_cast<int>(std::min<std::size_t>(a->table_vars_.size(), 60))) / 8;
  const double bytes = 8 * (6 * words + keys + transitions) + table_bytes;
  if (a->table_vars_.size() > 36 || bytes > static_cast<double>(max_bytes)) {
    why_not = fmt::format(
        "the explicit arena would need about {:.0f} MiB ({} state variables, {:.3g} words, "
        "{:.3g} transitions of G); the limit is {} MiB",
        bytes / 1048576, a->table_vars_.size(), words, transitions, max_bytes >> 20);
    return nullptr;
  }
  a->words_ = static_cast<std::size_t>(words);
  a->states_ = static_cast<std::uint64_t>(words) * receiver_slot.grid.points();

  // The digits: strides in the word (the other slots), in G's key (the read ones), and what
  // each slot's value adds to the word of a successor (the slots it is copied into).
  std::map<std::size_t, std::uint64_t> stride, admit_stride;
  {
    std::uint64_t w = 1, ak = 1;
    for (std::size_t s : slots) {
      const std::uint64_t points = layout.slot(s).grid.points();
      if (s != *receiver) {
        stride[s] = w;
        w *= points;
      }
      if (contains(admit_read, s)) {
        admit_stride[s] = ak;
        ak *= points;
      }
    }
    if (ak > (std::uint64_t{1} << 26)) {
      why_not = "G's admissible actions read too many states";
      return nullptr;
    }
    a->admit_.assign(ak, admit == bddtrue ? ~0ULL : 0);
  }
  const SpaceCodec pair_codec(layout, game.pair_space());
  a->pair_vars_ = pair_codec.sorted_vars();
  a->pairs_in_chunks_ = true;
  const std::vector<int> pair_pos = positions_by_level(a->pair_vars_);
  // A slot copy's pair-table bits and positions (the same slot order as the pair space).
  auto pair_side = [&](Digit& d, std::size_t slot_index, std::size_t first_component) {
    const Slot& slot = layout.slot(slot_index);
    for (const Domain& dom : slot.domains) {
      d.axis_sizes.push_back(dom.size);
      std::vector<int> positions;
      for (int v : dom.current) positions.push_back(pair_pos[static_cast<std::size_t>(bdd_var2level(v))]);
      for (std::size_t j = 1; j < positions.size(); ++j) {
        if (positions[j] > positions[j - 1]) a->pairs_in_chunks_ = false;  // bit j below bit j-1
      }
      d.pair_positions.push_back(std::move(positions));
    }
    d.pair_bits = index_bits(pair_codec, slot, first_component);
  };
  std::size_t component = 0;
  for (std::size_t s : slots) {
    Digit d;
    const Slot& slot = layout.slot(s);
    d.radix = slot.grid.points();
    for (std::size_t p = 0; p < plans.size(); ++p) {
      if (const auto it = plans[p].key_stride.find(s); it != plans[p].key_stride.end())
        d.key_coefficients[p] = it->second;
    }
    d.admit_coefficient = contains(admit_read, s) ? admit_stride[s] : 0;
    for (const auto& [to, from] : source) {
      if (from == s) d.successor_coefficient += stride[to];
    }
    d.table_bits = index_bits(codec, slot, component);
    d.stride = s == *receiver ? 0 : stride[s];
    pair_side(d, s, component);
    component += slot.domains.size();
    if (s == *receiver)
      a->receiver_ = std::move(d);
    else
      a->digits_.push_back(std::move(d));
  }

  {
    // The receiver's variables at the bottom of the table's: its values within one table word.
    std::set<int> receiver_vars;
    for (const Domain& d : receiver_slot.domains) receiver_vars.insert(d.current.begin(), d.current.end());
    const auto k = static_cast<int>(receiver_vars.size());
    bool bottom = k >= 1 && k <= 6;
    for (int i = 0; bottom && i < k; ++i)
      bottom = receiver_vars.count(a->table_vars_[a->table_vars_.size() - 1 - static_cast<std::size_t>(i)]) != 0;
    if (bottom) {
      a->receiver_field_bits_ = k;
      for (std::uint64_t r = 0; r < a->receiver_.radix; ++r) {
        const std::uint64_t at = a->receiver_.table_bits[r];
        for (std::uint64_t v = 0; v < 256; ++v) {
          if ((v >> (at & 7)) & 1) a->gather_[at >> 3][v] |= std::uint64_t{1} << r;
          if ((v >> (r & 7)) & 1) a->scatter_[r >> 3][v] |= std::uint64_t{1} << at;
        }
      }
    }
  }
  a->action_.radix = layout.slot(m.input).grid.points();
  pair_side(a->action_, m.input, component);
  for (std::size_t p = 0; p < plans.size(); ++p) {
    if (const auto it = plans[p].key_stride.find(m.input); it != plans[p].key_stride.end()) {
      a->action_.key_coefficients[p] = it->second;
      a->keyed_by_action_ = true;
    }
  }
  if (a->pair_vars_.size() > 60) a->pairs_in_chunks_ = false;

  if (admit != bddtrue) {
    Space a_space;
    for (std::size_t s : slots) {
      if (contains(admit_read, s)) a_space.push_back({s, Copy::current});
    }
    a_space.push_back({m.input, Copy::current});
    const SpaceCodec a_codec(layout, a_space);
    Element e;
    for_each_minterm(admit, a_codec.sorted_vars(), [&](const std::vector<std::uint8_t>& bits) {
      if (!a_codec.decode(bits, e)) return true;  // off the grid: no state of the arena
      std::uint64_t key = 0, action = 0;
      std::size_t at = 0;
      for (const SlotRef& r : a_space) {
        const std::uint64_t value = slot_value(layout.slot(r.slot), e, at);
        if (r.slot == m.input)
          action = value;
        else
          key += value * admit_stride[r.slot];
      }
      a->admit_[key] |= std::uint64_t{1} << action;
      return true;
    });
  }

  const unsigned threads = std::max(1u, std::min(8u, std::thread::hardware_concurrency()));
  // G explicitly: for each key of each part, its successors' fresh values as a part of the
  // successor's word. Two walks (count per key, then fill) instead of a list of edges to sort:
  // G can have 10^8.
  for (const PartPlan& plan : plans) {
    std::vector<std::pair<std::uint64_t, std::uint64_t>> weights;
    for (const SlotRef& r : plan.space) {
      weights.emplace_back(r.copy == Copy::current ? plan.key_stride.at(r.slot) : 0,
                           r.copy == Copy::next ? stride[r.slot] : 0);
    }
    LinearMinterms minterms(layout, plan.space, weights);
    Part part;
    const auto key_count = static_cast<std::size_t>(plan.keys);
    part.offsets.assign(key_count + 1, 0);
    const bool off_grid = minterms.for_each(plan.step, threads, [&](std::uint64_t key, std::uint64_t) {
      std::atomic_ref<std::uint64_t>(part.offsets[key + 1]).fetch_add(1, std::memory_order_relaxed);
    });
    if (off_grid) {
      // Exactness: a successor off the grid (a fresh code that is no point) would make pre false
      // where the BDD's ∀ sees it; only refuse when such a minterm has a state on the grid.
      Space current, next;
      for (const SlotRef& r : plan.space) (r.copy == Copy::current ? current : next).push_back(r);
      if ((plan.step & layout.valid(current) & !layout.valid(next)) != bddfalse) {
        why_not = "G has successors off the grid";
        return nullptr;
      }
    }
    for (std::size_t k = 0; k < key_count; ++k) part.offsets[k + 1] += part.offsets[k];
    part.succ.resize(part.offsets.back());
    std::vector<std::uint64_t> fill(part.offsets.begin(), part.offsets.end() - 1);
    // Each key's successors in the order the threads find them: the pre is a conjunction over them.
    minterms.for_each(plan.step, threads, [&](std::uint64_t key, std::uint64_t next) {
      part.succ[std::atomic_ref<std::uint64_t>(fill[key]).fetch_add(1, std::memory_order_relaxed)] = next;
    });
    a->parts_.push_back(std::move(part));
  }
  a->threads_ = threads;
  a->valid_ = a->from_bdd(game.valid());
  a->frontier_share_ = game.frontier_share();

  // G backwards, for the frontier of the fixed points (predecessors_of): each digit of a
  // successor's word is fresh (from G) or a copy of a digit of the state or of its receiver.
  {
    std::map<std::size_t, int> digit_of;
    for (std::size_t s : slots) {
      if (s != *receiver) digit_of[s] = static_cast<int>(digit_of.size());
    }
    Reverse rev;
    const std::size_t n = a->digits_.size();
    rev.copy_of.assign(n, Reverse::fresh);
    rev.fresh_weight.assign(n, 0);
    rev.copied.assign(n, 0);
    bool indexable = !reads_action;  // a part keyed by the action: not indexed (yet)
    for (const auto& [s, i] : digit_of) {
      const auto d = static_cast<std::size_t>(i);
      if (const auto it = source.find(s); it != source.end()) {
        if (contains(m.fresh, s)) indexable = false;
        if (it->second == *receiver) {
          rev.copy_of[d] = Reverse::receiver;
          rev.receiver_digit = rev.receiver_copied ? -1 : i;
          rev.receiver_copied = true;
        } else {
          rev.copy_of[d] = digit_of.at(it->second);
          rev.copied[static_cast<std::size_t>(rev.copy_of[d])] = 1;
        }
      } else {
        rev.fresh_weight[d] = rev.fresh_values;
        rev.fresh_values *= a->digits_[d].radix;
      }
    }
    // Per part: how a key reads each slot, and the lookups (fresh values × read-and-copied values).
    struct KeyDigit {
      int digit;  // or receiver
      std::uint64_t stride, radix;
    };
    std::vector<std::vector<KeyDigit>> key_digits(plans.size());
    std::vector<std::uint64_t> lookups(plans.size());
    double index_bytes = 0;
    for (std::size_t p = 0; p < plans.size(); ++p) {
      Reverse::PartIndex index;
      index.overlap_weight.assign(n, 0);
      std::vector<char> read(n, 0);
      std::uint64_t overlap = 1;
      for (std::size_t s : slots) {
        const auto it = plans[p].key_stride.find(s);
        if (it == plans[p].key_stride.end()) continue;
        const int digit = s == *receiver ? Reverse::receiver : digit_of.at(s);
        const std::uint64_t radix = layout.slot(s).grid.points();
        key_digits[p].push_back({digit, it->second, radix});
        const bool copied = digit == Reverse::receiver ? rev.receiver_copied
                                                       : rev.copied[static_cast<std::size_t>(digit)];
        if (digit >= 0) read[static_cast<std::size_t>(digit)] = 1;
        if (!copied) continue;
        (digit == Reverse::receiver ? index.receiver_overlap_weight
                                    : index.overlap_weight[static_cast<std::size_t>(digit)]) = overlap;
        overlap *= radix;
      }
      double free_values = 1;
      for (std::size_t d = 0; d < n; ++d) {
        if (read[d] || rev.copied[d]) continue;
        index.free.push_back(d);
        free_values *= static_cast<double>(a->digits_[d].radix);
      }
      lookups[p] = rev.fresh_values * overlap;
      // Beyond a few thousand predecessor words per entry the frontier marks more than the
      // whole pre reads.
      if (free_values > 4096 || static_cast<double>(rev.fresh_values) * static_cast<double>(overlap) > 1e9)
        indexable = false;
      index_bytes += 8 * (static_cast<double>(lookups[p]) + 1 + static_cast<double>(a->parts_[p].succ.size()));
      rev.parts.push_back(std::move(index));
    }
    if (indexable && bytes + index_bytes <= static_cast<double>(max_bytes)) {
      // The fresh index of a successor entry; with one fresh digit (the usual case) a quotient,
      // through the reciprocal (an integer division per transition is most of the making).
      std::vector<std::size_t> fresh_digits;
      for (std::size_t d = 0; d < n; ++d) {
        if (rev.copy_of[d] == Reverse::fresh) fresh_digits.push_back(d);
      }
      const std::uint64_t one_stride = fresh_digits.size() == 1 ? a->digits_[fresh_digits[0]].stride : 0;
      const double reciprocal = one_stride ? 1.0 / static_cast<double>(one_stride) : 0;
      auto fresh_index = [&](std::uint64_t entry) {
        if (one_stride) {
          auto q = static_cast<std::uint64_t>(static_cast<double>(entry) * reciprocal);
          while (q * one_stride > entry) --q;
          while ((q + 1) * one_stride <= entry) ++q;
          return q;
        }
        std::uint64_t f = 0;
        for (std::size_t d : fresh_digits)
          f += entry / a->digits_[d].stride % a->digits_[d].radix * rev.fresh_weight[d];
        return f;
      };
      for (std::size_t p = 0; p < plans.size(); ++p) {
        const Part& part = a->parts_[p];
        Reverse::PartIndex& index = rev.parts[p];
        const std::size_t keys = part.offsets.size() - 1;
        // Per key: its lookup's part from the read-and-copied slots, and its entry.
        std::vector<std::uint64_t> key_lookup(keys), key_entry(keys);
        const KeyDigit* read_receiver = nullptr;
        for (std::size_t k = 0; k < keys; ++k) {
          std::uint64_t lookup = 0, word = 0, r = Reverse::any_receiver;
          for (const KeyDigit& kd : key_digits[p]) {
            const std::uint64_t v = k / kd.stride % kd.radix;
            if (kd.digit == Reverse::receiver) {
              if (rev.receiver_copied)
                lookup += v * index.receiver_overlap_weight;
              else
                r = v;
            } else {
              const auto d = static_cast<std::size_t>(kd.digit);
              if (rev.copied[d])
                lookup += v * index.overlap_weight[d];
              else
                word += v * a->digits_[d].stride;
            }
          }
          key_lookup[k] = lookup * rev.fresh_values;
          key_entry[k] = word * 128 + r;
        }
        for (const KeyDigit& kd : key_digits[p]) {
          if (kd.digit == Reverse::receiver && !rev.receiver_copied) read_receiver = &kd;
        }
        index.offsets.assign(lookups[p] + 1, 0);
        in_parallel(keys, threads, [&](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) {
            for (std::uint64_t i = part.offsets[k]; i < part.offsets[k + 1]; ++i) {
              std::atomic_ref<std::uint64_t>(index.offsets[key_lookup[k] + fresh_index(part.succ[i]) + 1])
                  .fetch_add(1, std::memory_order_relaxed);
            }
          }
        });
        for (std::uint64_t l = 0; l < lookups[p]; ++l) index.offsets[l + 1] += index.offsets[l];
        index.entries.resize(part.succ.size());
        std::vector<std::uint64_t> fill(index.offsets.begin(), index.offsets.end() - 1);
        // The receiver innermost: the predecessors of one lookup that share a word (and differ
        // in the receiver) lie side by side, and predecessors_of marks them at once.
        // (Two threads interleave their entries in a list only where they fill it at once.)
        const std::uint64_t inner = read_receiver ? read_receiver->stride : 1;
        const std::uint64_t span = read_receiver ? read_receiver->radix : 1;
        in_parallel(keys / (inner * span), threads, [&](std::size_t b, std::size_t e) {
          for (std::uint64_t hi = b * inner * span; hi < e * inner * span; hi += inner * span) {
            for (std::uint64_t lo = 0; lo < inner; ++lo) {
              for (std::uint64_t r = 0; r < span; ++r) {
                const std::uint64_t k = hi + lo + r * inner;
                for (std::uint64_t i = part.offsets[k]; i < part.offsets[k + 1]; ++i) {
                  const std::uint64_t at =
                      std::atomic_ref<std::uint64_t>(fill[key_lookup[k] + fresh_index(part.succ[i])])
                          .fetch_add(1, std::memory_order_relaxed);
                  index.entries[at] = key_entry[k];
                }
              }
            }
          }
        });
      }
      const double valid_states = static_cast<double>(count_of(a->valid_));
      for (std::size_t p = 0; p < plans.size(); ++p) {
        const Reverse::PartIndex& index = rev.parts[p];
        double free_values = 1;
        for (std::size_t d : index.free) free_values *= static_cast<double>(a->digits_[d].radix);
        const auto entries = static_cast<double>(index.entries.size());
        rev.marks_per_word += entries / static_cast<double>(lookups[p]) * free_values;
        rev.pre_reads += valid_states * entries / static_cast<double>(a->parts_[p].offsets.size() - 1);
      }
      a->reverse_ = std::move(rev);
    }
  }
  return a;
}

template <class Visit>
void ExplicitArena::for_each_word(std::size_t begin, std::size_t end, Visit&& visit) const {
  // Digits of `begin`, then an odometer.
  std::vector<std::uint64_t> digit(digits_.size());
  std::uint64_t rest = begin;
  for (std::size_t i = 0; i < digits_.size(); ++i) {
    digit[i] = rest % digits_[i].radix;
    rest /= digits_[i].radix;
  }
  for (std::size_t w = begin; w < end; ++w) {
    Keys key{};
    std::uint64_t base = 0, table = 0, admit = 0;
    for (std::size_t i = 0; i < digits_.size(); ++i) {
      for (std::size_t p = 0; p < parts_.size(); ++p) key[p] += digit[i] * digits_[i].key_coefficients[p];
      base += digit[i] * digits_[i].successor_coefficient;
      admit += digit[i] * digits_[i].admit_coefficient;
      table |= digits_[i].table_bits[digit[i]];
    }
    visit(w, key, base, table, admit);
    for (std::size_t i = 0; i < digits_.size(); ++i) {
      if (++digit[i] < digits_[i].radix) break;
      digit[i] = 0;
    }
  }
}

ExplicitArena::Bits ExplicitArena::from_bdd(const bdd& states) const {
  const TruthTable t = truth_table_of(states, table_vars_);
  Bits out(words_, 0);
  in_parallel(words_, threads_, [&](std::size_t b, std::size_t e) {
    for_each_word(b, e, [&](std::size_t w, const Keys&, std::uint64_t, std::uint64_t table, std::uint64_t) {
      std::uint64_t word = 0;
      if (receiver_field_bits_) {
        const std::uint64_t field = t.words[table >> 6] >> (table & 63);
        for (int byte = 0; byte < (1 << receiver_field_bits_) / 8; ++byte)
          word |= gather_[byte][(field >> (8 * byte)) & 255];
        if (receiver_field_bits_ < 3) word |= gather_[0][field & ((1u << (1 << receiver_field_bits_)) - 1)];
      } else {
        for (std::uint64_t r = 0; r < receiver_.radix; ++r)
          word |= std::uint64_t{t.test(table | receiver_.table_bits[r])} << r;
      }
      out[w] = word;
    });
  });
  return out;
}

bdd ExplicitArena::to_bdd(const Bits& states) const {
  TruthTable t(table_vars_);
  // Words of the table are shared by neighbouring states: one thread.
  for_each_word(0, words_, [&](std::size_t w, const Keys&, std::uint64_t, std::uint64_t table, std::uint64_t) {
    if (!states[w]) return;
    if (receiver_field_bits_) {
      std::uint64_t field = 0;
      for (int byte = 0; byte < 8; ++byte) field |= scatter_[byte][(states[w] >> (8 * byte)) & 255];
      t.words[table >> 6] |= field << (table & 63);
      return;
    }
    for (std::uint64_t word = states[w]; word; word &= word - 1) {
      t.set(table | receiver_.table_bits[static_cast<std::size_t>(std::countr_zero(word))]);
    }
  });
  return bdd_of(t);
}

template <class ZWord>
std::uint64_t ExplicitArena::winning_actions_in(ZWord&& z_word, const Keys& key_w, std::uint64_t base_w,
                                                std::uint64_t admit_w, std::uint64_t r, std::uint64_t among) const {
  const std::uint64_t base = base_w + r * receiver_.successor_coefficient;
  std::uint64_t actions = among & admit_[admit_w + r * receiver_.admit_coefficient];
  for (std::size_t p = 0; p < parts_.size(); ++p) {
    const Part& part = parts_[p];
    const std::uint64_t key = key_w[p] + r * receiver_.key_coefficients[p];
    if (const std::uint64_t per_action = action_.key_coefficients[p]) {
      // The part reads the action: each action against its own successors, bit a of their words.
      if (action_.radix < 64) actions &= (std::uint64_t{1} << action_.radix) - 1;
      for (std::uint64_t left = actions; left; left &= left - 1) {
        const auto act = static_cast<std::uint64_t>(std::countr_zero(left));
        const std::uint64_t bit = std::uint64_t{1} << act;
        const std::uint64_t k = key + act * per_action;
        const std::uint64_t* s = part.succ.data() + part.offsets[k];
        const std::uint64_t* end = part.succ.data() + part.offsets[k + 1];
        bool wins = s != end;  // no successor in this part: not enabled
        for (; s != end && wins; ++s) wins = z_word(base + *s, bit) != 0;
        if (!wins) actions &= ~bit;
      }
      if (!actions) return 0;
      continue;
    }
    const std::uint64_t* s = part.succ.data() + part.offsets[key];
    const std::uint64_t* end = part.succ.data() + part.offsets[key + 1];
    if (s == end) return 0;  // no successor in this part: not enabled
    for (; s != end && actions; ++s) actions = z_word(base + *s, actions);
  }
  return actions;
}

std::uint64_t ExplicitArena::winning_actions(const Bits& z, const Keys& key_w, std::uint64_t base_w,
                                             std::uint64_t admit_w, std::uint64_t r, std::uint64_t among) const {
  return winning_actions_in([&z](std::uint64_t w, std::uint64_t among_here) { return z[w] & among_here; }, key_w,
                            base_w, admit_w, r, among);
}

std::uint64_t ExplicitArena::transitions() const noexcept {
  std::uint64_t n = 0;
  for (const Part& p : parts_) n += p.succ.size();
  return n;
}

void ExplicitArena::word_keys(std::size_t w, Keys& key, std::uint64_t& base, std::uint64_t& admit) const {
  key = Keys{};
  base = admit = 0;
  std::uint64_t rest = w;
  for (const Digit& d : digits_) {
    const std::uint64_t v = rest % d.radix;
    rest /= d.radix;
    for (std::size_t p = 0; p < parts_.size(); ++p) key[p] += v * d.key_coefficients[p];
    base += v * d.successor_coefficient;
    admit += v * d.admit_coefficient;
  }
}

std::optional<ExplicitArena::Bits> ExplicitArena::predecessors_of(const Bits& changed) const {
  if (!reverse_) return std::nullopt;
  const Reverse& rev = *reverse_;
  // The changed words, those that differ only in the digit that copies the receiver taken
  // together: their predecessors differ only in the receiver, one walk marks them all.
  struct Group {
    std::uint64_t word, receivers;  // receivers: 0 when the words are not grouped
  };
  std::vector<Group> groups;
  if (rev.receiver_digit >= 0) {
    const Digit& d = digits_[static_cast<std::size_t>(rev.receiver_digit)];
    for (std::uint64_t hi = 0; hi < words_; hi += d.stride * d.radix) {
      for (std::uint64_t lo = hi; lo < hi + d.stride; ++lo) {
        std::uint64_t receivers = 0;
        for (std::uint64_t v = 0; v < d.radix; ++v) receivers |= std::uint64_t{changed[lo + v * d.stride] != 0} << v;
        if (receivers) groups.push_back({lo, receivers});
      }
    }
  } else {
    for (std::size_t w = 0; w < words_; ++w) {
      if (changed[w]) groups.push_back({w, 0});
    }
  }
  if (static_cast<double>(groups.size()) * rev.marks_per_word > frontier_share_ * rev.pre_reads) return std::nullopt;
  const std::uint64_t all_receivers = receiver_.radix == 64 ? ~0ULL : (std::uint64_t{1} << receiver_.radix) - 1;
  Bits out(words_, 0);
  in_parallel(groups.size(), threads_, [&](std::size_t b, std::size_t e) {
    const std::size_t n = digits_.size();
    std::vector<std::uint64_t> need(n), at;
    std::vector<char> fixed(n);
    // Marks receivers `mask` of `word` with every value of the part's free digits.
    auto mark = [&](const Reverse::PartIndex& index, std::uint64_t word, std::uint64_t mask) {
      at.assign(index.free.size(), 0);
      for (;;) {
        std::atomic_ref<std::uint64_t>(out[word]).fetch_or(mask, std::memory_order_relaxed);
        std::size_t f = 0;
        for (; f < index.free.size(); ++f) {
          const Digit& d = digits_[index.free[f]];
          word += d.stride;
          if (++at[f] < d.radix) break;
          word -= d.stride * d.radix;
          at[f] = 0;
        }
        if (f == index.free.size()) return;
      }
    };
    for (std::size_t g = b; g < e; ++g) {
      // The successor word's digits: the fresh ones index G backwards, the copies fix digits
      // of the state (two copies of one digit must agree).
      std::uint64_t rest = groups[g].word, fresh = 0, base = 0, receiver = 0;
      bool consistent = true, receiver_fixed = false;
      std::fill(fixed.begin(), fixed.end(), 0);
      for (std::size_t d = 0; d < n; ++d) {
        const std::uint64_t v = rest % digits_[d].radix;
        rest /= digits_[d].radix;
        const int from = rev.copy_of[d];
        if (from == Reverse::fresh) {
          fresh += v * rev.fresh_weight[d];
        } else if (from == Reverse::receiver) {
          if (receiver_fixed && receiver != v) consistent = false;
          receiver_fixed = true;
          receiver = v;
        } else {
          const auto j = static_cast<std::size_t>(from);
          if (fixed[j] && need[j] != v) consistent = false;
          if (!fixed[j]) base += v * digits_[j].stride;
          fixed[j] = 1;
          need[j] = v;
        }
      }
      if (!consistent) continue;
      const std::uint64_t receivers = groups[g].receivers ? groups[g].receivers : std::uint64_t{1} << receiver;
      for (const Reverse::PartIndex& index : rev.parts) {
        std::uint64_t overlap = 0;
        for (std::size_t j = 0; j < n; ++j) overlap += need[j] * index.overlap_weight[j];
        // A grouped receiver read by the part: each of its values is a lookup of its own.
        for (std::uint64_t rs = index.receiver_overlap_weight ? receivers : 1; rs; rs &= rs - 1) {
          const auto r = static_cast<std::uint64_t>(std::countr_zero(rs));
          const std::uint64_t lookup =
              (overlap + (index.receiver_overlap_weight ? r * index.receiver_overlap_weight : 0)) * rev.fresh_values +
              fresh;
          const std::uint64_t fixed_receivers = index.receiver_overlap_weight ? std::uint64_t{1} << r : receivers;
          std::uint64_t last_word = ~0ULL, mask = 0;
          for (std::uint64_t i = index.offsets[lookup]; i < index.offsets[lookup + 1]; ++i) {
            const std::uint64_t entry = index.entries[i];
            const std::uint64_t word = base + (entry >> 7);
            const std::uint64_t code = entry & 127;
            const std::uint64_t m = receiver_fixed ? fixed_receivers
                : code == Reverse::any_receiver    ? all_receivers
                                                   : std::uint64_t{1} << code;
            if (word != last_word) {
              if (mask) mark(index, last_word, mask);
              last_word = word;
              mask = 0;
            }
            mask |= m;
          }
          if (mask) mark(index, last_word, mask);
        }
      }
    }
  });
  return out;
}

ExplicitArena::Bits ExplicitArena::pre_states(const Bits& z, const Bits* care) const {
  Bits out(words_, 0);
  // A sparse care set (a frontier): only its words, each decoded.
  if (care) {
    std::vector<std::size_t> touched;
    for (std::size_t w = 0; w < words_; ++w) {
      if ((*care)[w] & valid_[w]) touched.push_back(w);
    }
    if (static_cast<double>(touched.size()) <= frontier_share_ / 2 * static_cast<double>(words_)) {
      in_parallel(touched.size(), threads_, [&](std::size_t b, std::size_t e) {
        Keys key_w;
        std::uint64_t base_w, admit_w;
        for (std::size_t t = b; t < e; ++t) {
          const std::size_t w = touched[t];
          word_keys(w, key_w, base_w, admit_w);
          std::uint64_t won = 0;
          for (std::uint64_t todo = valid_[w] & (*care)[w]; todo; todo &= todo - 1) {
            const auto r = static_cast<std::uint64_t>(std::countr_zero(todo));
            if (winning_actions(z, key_w, base_w, admit_w, r, ~0ULL)) won |= std::uint64_t{1} << r;
          }
          out[w] = won;
        }
      });
      return out;
    }
  }
  in_parallel(words_, threads_, [&](std::size_t b, std::size_t e) {
    for_each_word(b, e,
                  [&](std::size_t w, const Keys& key_w, std::uint64_t base_w, std::uint64_t, std::uint64_t admit_w) {
                    std::uint64_t todo = valid_[w] & (care ? (*care)[w] : ~0ULL);
                    std::uint64_t won = 0;
                    for (; todo; todo &= todo - 1) {
                      const auto r = static_cast<std::uint64_t>(std::countr_zero(todo));
                      if (winning_actions(z, key_w, base_w, admit_w, r, ~0ULL)) won |= std::uint64_t{1} << r;
                    }
                    out[w] = won;
                  });
  });
  return out;
}

std::vector<std::uint64_t> ExplicitArena::values_within(const Digit& d, const std::vector<std::uint64_t>& lo,
                                                        const std::vector<std::uint64_t>& hi) {
  std::vector<std::uint64_t> out{0};
  std::uint64_t radix = 1;
  for (std::size_t axis = 0; axis < d.axis_sizes.size(); ++axis) {
    std::vector<std::uint64_t> next;
    for (std::uint64_t code = lo[axis]; code <= hi[axis]; ++code) {
      for (std::uint64_t v : out) next.push_back(v + code * radix);
    }
    out = std::move(next);
    radix *= d.axis_sizes[axis];
  }
  std::sort(out.begin(), out.end());
  return out;
}

template <class ActionsOf>
std::optional<bdd> ExplicitArena::pairs_of(const Bits& candidates, int chunk_variables, ActionsOf&& actions_of) const {
  if (!pairs_in_chunks_) return std::nullopt;
  const int n = static_cast<int>(pair_vars_.size());
  const int c = std::min(n, chunk_variables);
  const int top = n - c;
  const std::uint64_t local = c == 64 ? ~0ULL : (std::uint64_t{1} << c) - 1;
  // The code range of each axis of a slot in chunk p: its bits above position `top` are fixed.
  auto ranges = [&](const Digit& d, std::uint64_t p, std::vector<std::uint64_t>& lo, std::vector<std::uint64_t>& hi) {
    lo.assign(d.axis_sizes.size(), 0);
    hi.assign(d.axis_sizes.size(), 0);
    for (std::size_t axis = 0; axis < d.axis_sizes.size(); ++axis) {
      std::uint64_t fixed = 0, free = 0;
      const auto& pos = d.pair_positions[axis];
      for (std::size_t j = 0; j < pos.size(); ++j) {
        if (pos[j] < top)
          fixed |= ((p >> (top - 1 - pos[j])) & 1) << j;
        else
          free |= std::uint64_t{1} << j;
      }
      if (fixed >= d.axis_sizes[axis]) return false;
      lo[axis] = fixed;
      hi[axis] = std::min(fixed | free, d.axis_sizes[axis] - 1);
    }
    return true;
  };
  // The action's values at the bottom of the pair space, in their own order: the entries of one
  // state's actions are the bits of one word, set at once (a state has dozens of actions).
  bool actions_in_one_word = action_.radix <= 64 && c >= 6;
  for (std::uint64_t a = 0; a < action_.radix && actions_in_one_word; ++a)
    actions_in_one_word = action_.pair_bits[a] == a;
  std::vector<std::vector<std::uint64_t>> lists(digits_.size());
  std::vector<std::uint64_t> lo, hi;
  return bdd_of_chunks(pair_vars_, c, [&](std::uint64_t p, TableChunk& chunk) {
    for (std::size_t i = 0; i < digits_.size(); ++i) {
      if (!ranges(digits_[i], p, lo, hi)) return;
      lists[i] = values_within(digits_[i], lo, hi);
    }
    if (!ranges(receiver_, p, lo, hi)) return;
    std::uint64_t receivers = 0;
    for (std::uint64_t r : values_within(receiver_, lo, hi)) receivers |= std::uint64_t{1} << r;
    if (!ranges(action_, p, lo, hi)) return;
    std::uint64_t actions_here = 0;
    for (std::uint64_t v : values_within(action_, lo, hi)) actions_here |= std::uint64_t{1} << v;
    // An odometer over the chunk's values of the other slots.
    std::vector<std::size_t> at(digits_.size(), 0);
    for (;;) {
      std::uint64_t w = 0, base_w = 0, bits_w = 0, admit_w = 0;
      Keys key_w{};
      for (std::size_t i = 0; i < digits_.size(); ++i) {
        const std::uint64_t v = lists[i][at[i]];
        w += v * digits_[i].stride;
        admit_w += v * digits_[i].admit_coefficient;
        for (std::size_t p = 0; p < parts_.size(); ++p) key_w[p] += v * digits_[i].key_coefficients[p];
        base_w += v * digits_[i].successor_coefficient;
        bits_w |= digits_[i].pair_bits[v];
      }
      for (std::uint64_t todo = candidates[w] & receivers; todo; todo &= todo - 1) {
        const auto r = static_cast<std::uint64_t>(std::countr_zero(todo));
        std::uint64_t actions = actions_of(w, r, key_w, base_w, admit_w, actions_here);
        const std::uint64_t bits_s = bits_w | receiver_.pair_bits[r];
        if (actions_in_one_word) {
          if (actions) chunk.set_bits(bits_s & local, actions);
          continue;
        }
        for (; actions; actions &= actions - 1) {
          const std::uint64_t e = (bits_s | action_.pair_bits[static_cast<std::size_t>(std::countr_zero(actions))]) &
              local;
          chunk.set(e);
        }
      }
      std::size_t i = 0;
      for (; i < digits_.size(); ++i) {
        if (++at[i] < lists[i].size()) break;
        at[i] = 0;
      }
      if (i == digits_.size()) break;
    }
  });
}

std::optional<bdd> ExplicitArena::pairs(std::span<const Bits* const> z, std::span<const Bits* const> layers,
                                        int chunk_variables) const {
  Bits any_layer = valid_;  // the states that have pairs to give, at most
  {
    Bits in_layers(words_, 0);
    for (const Bits* l : layers) {
      for (std::size_t w = 0; w < words_; ++w) in_layers[w] |= (*l)[w];
    }
    for (std::size_t w = 0; w < words_; ++w) any_layer[w] &= in_layers[w];
  }
  return pairs_of(any_layer, chunk_variables,
                  [&](std::uint64_t w, std::uint64_t r, const Keys& key_w, std::uint64_t base_w, std::uint64_t admit_w,
                      std::uint64_t among) {
                    std::size_t k = 0;
                    while (!(((*layers[k])[w] >> r) & 1)) ++k;  // in one layer: any_layer says so
                    return winning_actions(*z[k], key_w, base_w, admit_w, r, among);
                  });
}

void ExplicitArena::set_ranks(Ranks& ranks, const Bits& states, std::uint16_t rank) const {
  const std::uint64_t radix = receiver_.radix;
  for (std::size_t w = 0; w < words_; ++w) {
    for (std::uint64_t todo = states[w]; todo; todo &= todo - 1)
      ranks[w * radix + static_cast<std::uint64_t>(std::countr_zero(todo))] = rank;
  }
}

std::optional<bdd> ExplicitArena::attractor_pairs(const Ranks& ranks, int chunk_variables) const {
  const std::uint64_t radix = receiver_.radix;
  Bits layered(words_, 0);  // the states of rank 2 and more
  for (std::size_t w = 0; w < words_; ++w) {
    std::uint64_t bits = 0;
    for (std::uint64_t r = 0; r < radix; ++r) bits |= std::uint64_t{ranks[w * radix + r] > 1} << r;
    layered[w] = bits & valid_[w];
  }
  return pairs_of(layered, chunk_variables,
                  [&](std::uint64_t w, std::uint64_t r, const Keys& key_w, std::uint64_t base_w, std::uint64_t admit_w,
                      std::uint64_t among) {
                    // Reached before: rank 1..k−1, that is rank − 1 below k − 1 (rank 0 wraps around).
                    const std::uint16_t below = static_cast<std::uint16_t>(ranks[w * radix + r] - 1);
                    auto reached_before = [&](std::uint64_t t, std::uint64_t among_here) {
                      return ranks_below(ranks.data() + t * radix, radix, below) & among_here;
                    };
                    return winning_actions_in(reached_before, key_w, base_w, admit_w, r, among);
                  });
}

}  // namespace sense::detail
