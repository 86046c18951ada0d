#include <sense/abstraction.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/layout.hpp>
#include <sense/memory.hpp>
#include <sense/plant_boxes.hpp>
#include <sense/progress.hpp>

#include "detail/bdd_walk.hpp"
#include "detail/space_codec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <future>
#include <mutex>
#include <thread>

namespace sense {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string format_vector(const double* v, std::size_t n) {
  std::string out;
  for (std::size_t i = 0; i < n; ++i) out += (i ? ", " : "") + format_value(v[i]);
  return "(" + out + ")";
}

// Counts removed cells in index boxes in O(2^d) with a summed-area table.
class RemovedCounter {
 public:
  RemovedCounter(const Grid& g, const std::vector<bool>& removed) : d_(g.dimension()) {
    std::size_t size = 1;
    for (const Axis& a : g.axes()) {
      stride_.push_back(size);
      size *= a.points + 1;
    }
    require_memory(static_cast<double>(size) * sizeof(std::uint32_t), "the obstacle table");
    table_.assign(size, 0);
    std::vector<std::uint64_t> idx(d_);
    for (std::uint64_t id = 0; id < removed.size(); ++id) {
      if (!removed[id]) continue;
      g.unflat(id, idx);
      std::size_t at = 0;
      for (std::size_t i = 0; i < d_; ++i) at += (idx[i] + 1) * stride_[i];
      table_[at] = 1;
    }
    // Prefix sums along each axis in turn.
    for (std::size_t axis = 0; axis < d_; ++axis) {
      for (std::size_t at = 0; at < size; ++at) {
        const std::size_t coordinate = (at / stride_[axis]) % (g.axis(axis).points + 1);
        if (coordinate > 0) table_[at] += table_[at - stride_[axis]];
      }
    }
  }
  // Removed cells with lo_i <= idx_i <= hi_i.
  std::int64_t count(const std::uint32_t* lo, const std::uint32_t* hi) const {
    std::int64_t total = 0;
    for (std::uint32_t corner = 0; corner < (1u << d_); ++corner) {
      std::size_t at = 0;
      int lows = 0;
      for (std::size_t i = 0; i < d_; ++i) {
        if ((corner >> i) & 1) {
          at += (static_cast<std::size_t>(hi[i]) + 1) * stride_[i];
        } else {
          at += static_cast<std::size_t>(lo[i]) * stride_[i];
          ++lows;
        }
      }
      total += (lows % 2 ? -1 : 1) * static_cast<std::int64_t>(table_[at]);
    }
    return total;
  }

 private:
  std::size_t d_;
  std::vector<std::size_t> stride_;
  std::vector<std::uint32_t> table_;
};

// The successor boxes found by one thread: pairs in state order, each with
// 2d box bounds (lo then hi), and their number of successors.
struct Chunk {
  std::vector<std::uint64_t> states;
  std::vector<std::uint32_t> inputs;
  std::vector<std::uint32_t> boxes;
  std::uint64_t transitions = 0;
  bool deterministic = true;
};

struct FirstError {
  std::mutex mutex;
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  void set(std::exception_ptr e) {
    std::lock_guard lock(mutex);
    if (!error) error = e;
    failed = true;
  }
};

// The successor boxes of all threads, as the bulk constructions read them.
struct BoxSource {
  std::vector<Chunk>& chunks;
  const Grid& xg;
  const Grid& ug;
  unsigned threads;
  std::uint64_t transitions;
  std::uint64_t pairs;
};

// Fills keys[offset[t]..offset[t+1]) on thread t with `emit(chunk, out)` and
// sorts the whole array (each thread its part, then merges). `keys` is the caller's buffer,
// reused from slab to slab.
template <class Emit>
void parallel_keys(const BoxSource& src, const std::vector<std::uint64_t>& offset, std::vector<detail::Key>& keys,
                   const Emit& emit) {
  keys.resize(offset.back());
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < src.threads; ++t) {
    pool.emplace_back([&, t] {
      emit(src.chunks[t], keys.data() + offset[t]);
      std::sort(keys.data() + offset[t], keys.data() + offset[t + 1]);
    });
  }
  for (std::thread& th : pool) th.join();
  for (unsigned t = 1; t < src.threads; ++t) {
    std::inplace_merge(keys.begin(), keys.begin() + static_cast<long>(offset[t]),
                       keys.begin() + static_cast<long>(offset[t + 1]));
  }
}

// Key parts of each value of each axis of a slot copy, and of each flat input.
std::vector<std::vector<detail::Key>> axis_parts(const detail::SpaceCodec& codec, std::size_t first_component,
                                                 const Grid& g) {
  std::vector<std::vector<detail::Key>> out(g.dimension());
  for (std::size_t i = 0; i < g.dimension(); ++i) {
    out[i].resize(g.axis(i).points);
    for (std::uint64_t k = 0; k < g.axis(i).points; ++k) out[i][k] = codec.key_part(first_component + i, k);
  }
  return out;
}

std::vector<detail::Key> input_parts(const detail::SpaceCodec& codec, std::size_t first_component, const Grid& ug) {
  std::vector<detail::Key> out(ug.points(), 0);
  std::vector<std::uint64_t> idx(ug.dimension());
  for (std::uint64_t a = 0; a < ug.points(); ++a) {
    ug.unflat(a, idx);
    for (std::size_t j = 0; j < ug.dimension(); ++j) out[a] |= codec.key_part(first_component + j, idx[j]);
  }
  return out;
}

void require_key_width(const detail::SpaceCodec& codec) {
  if (codec.sorted_vars().size() > 128) {
    throw Error(fmt::format("the construction needs {} BDD variables in one key; at most 128 are supported",
                            codec.sorted_vars().size()),
                ErrorCategory::resource);
  }
}

// One key per transition (x, u, x'), every cell of every box enumerated.
bdd build_by_transitions(const BoxSource& src, const Layout& layout, std::vector<detail::Key>& keys) {
  const std::size_t d = src.xg.dimension(), m = src.ug.dimension();
  const detail::SpaceCodec codec(layout, {{0, Copy::current}, {1, Copy::current}, {0, Copy::next}});
  require_key_width(codec);
  require_memory(static_cast<double>(src.transitions) * sizeof(detail::Key) * 1.5,
                 fmt::format("building the BDD of {} transitions", src.transitions));
  const auto x_part = axis_parts(codec, 0, src.xg);
  const auto next_part = axis_parts(codec, d + m, src.xg);
  const auto u_part = input_parts(codec, d, src.ug);
  std::vector<std::uint64_t> offset(src.threads + 1, 0);
  for (unsigned t = 0; t < src.threads; ++t) offset[t + 1] = offset[t] + src.chunks[t].transitions;
  parallel_keys(src, offset, keys, [&](const Chunk& c, detail::Key* out) {
    std::vector<std::uint64_t> idx(d);
    std::vector<std::uint32_t> cell(d);
    for (std::size_t p = 0; p < c.states.size(); ++p) {
      src.xg.unflat(c.states[p], idx);
      detail::Key base = u_part[c.inputs[p]];
      for (std::size_t i = 0; i < d; ++i) base |= x_part[i][idx[i]];
      const std::uint32_t* lo = &c.boxes[p * 2 * d];
      const std::uint32_t* hi = lo + d;
      for (std::size_t i = 0; i < d; ++i) cell[i] = lo[i];
      while (true) {  // every cell of the box, odometer style
        detail::Key k = base;
        for (std::size_t i = 0; i < d; ++i) k |= next_part[i][cell[i]];
        *out++ = k;
        std::size_t i = 0;
        while (i < d && cell[i] == hi[i]) {
          cell[i] = lo[i];
          ++i;
        }
        if (i == d) break;
        ++cell[i];
      }
    }
  });
  return detail::build_from_sorted_keys(keys, codec.sorted_vars());
}

// One key per pair: F(x, u, x') = exists l, h. B(x, u, l, h) and l <= x' <= h,
// with the box bounds l and h as extra slots interleaved with x and x' bit by
// bit (x', x, l, h), so that the comparator is linear in the bits. Thousands
// of cells per box cost no more than one.
bdd build_by_bounds(const BoxSource& src, const Layout& plant, Context& context, std::vector<detail::Key>& keys) {
  const std::size_t d = src.xg.dimension(), m = src.ug.dimension();
  LayoutBuilder b;
  b.grid("X", src.xg).grid("U", src.ug);
  b.slot("x", "X", {"state", true}).slot("l", "X", {"state", false}).slot("h", "X", {"state", false});
  b.slot("u", "U", {"input", false});
  const auto work = b.build(context);
  const std::size_t x = 0, l = 1, h = 2, u = 3;
  const detail::SpaceCodec codec(*work,
                                 {{x, Copy::current}, {u, Copy::current}, {l, Copy::current}, {h, Copy::current}});
  require_key_width(codec);
  require_memory(static_cast<double>(src.pairs) * sizeof(detail::Key) * 1.5,
                 fmt::format("building the BDD of {} state-input pairs", src.pairs));
  const auto x_part = axis_parts(codec, 0, src.xg);
  const auto u_part = input_parts(codec, d, src.ug);
  const auto l_part = axis_parts(codec, d + m, src.xg);
  const auto h_part = axis_parts(codec, 2 * d + m, src.xg);
  std::vector<std::uint64_t> offset(src.threads + 1, 0);
  for (unsigned t = 0; t < src.threads; ++t) offset[t + 1] = offset[t] + src.chunks[t].states.size();
  parallel_keys(src, offset, keys, [&](const Chunk& c, detail::Key* out) {
    std::vector<std::uint64_t> idx(d);
    for (std::size_t p = 0; p < c.states.size(); ++p) {
      src.xg.unflat(c.states[p], idx);
      detail::Key k = u_part[c.inputs[p]];
      const std::uint32_t* lo = &c.boxes[p * 2 * d];
      const std::uint32_t* hi = lo + d;
      for (std::size_t i = 0; i < d; ++i) k |= x_part[i][idx[i]] | l_part[i][lo[i]] | h_part[i][hi[i]];
      *out++ = k;
    }
  });
  const bdd bounds = detail::build_from_sorted_keys(keys, codec.sorted_vars());

  // l_i <= x'_i <= h_i per axis, built from the least significant bit up.
  bdd within = bddtrue;
  for (std::size_t i = 0; i < d; ++i) {
    const Domain& dx = work->slot(x).domains[i];
    const Domain& dl = work->slot(l).domains[i];
    const Domain& dh = work->slot(h).domains[i];
    bdd l_le = bddtrue, le_h = bddtrue;
    for (int j = 0; j < dx.bits; ++j) {
      const bdd xn = bdd_ithvar(dx.next[j]), lv = bdd_ithvar(dl.current[j]), hv = bdd_ithvar(dh.current[j]);
      l_le = ((!lv) & xn) | (bdd_biimp(lv, xn) & l_le);
      le_h = ((!xn) & hv) | (bdd_biimp(xn, hv) & le_h);
    }
    within &= l_le & le_h;
  }
  const bdd joined = bdd_appex(bounds, within, bddop_and, work->cube({{l, Copy::current}, {h, Copy::current}}));

  // Onto the plant layout's variables: the relative order is the same, so the
  // renaming is a cheap relabelling.
  std::vector<int> from, to;
  for (const auto& [wf, pf] : std::vector<std::pair<SlotRef, SlotRef>>{{{x, Copy::current}, {0, Copy::current}},
                                                                       {{x, Copy::next}, {0, Copy::next}},
                                                                       {{u, Copy::current}, {1, Copy::current}}}) {
    const auto a = work->vars(wf), c = plant.vars(pf);
    from.insert(from.end(), a.begin(), a.end());
    to.insert(to.end(), c.begin(), c.end());
  }
  std::unique_ptr<bddPair, void (*)(bddPair*)> pair(bdd_newpair(), [](bddPair* q) { bdd_freepair(q); });
  bdd_setpairs(pair.get(), from.data(), to.data(), static_cast<int>(from.size()));
  return bdd_replace(joined, pair.get());
}

// The chunks' boxes as one table by state (the chunks cover increasing state
// ranges in thread order); frees each chunk once copied.
PlantBoxes successor_boxes(std::vector<Chunk>& chunks, const Grid& xg, const Grid& ug) {
  PlantBoxes b;
  for (const Axis& a : xg.axes()) b.extent.push_back(a.points);
  b.inputs = ug.points();
  std::uint64_t pairs = 0;
  for (const Chunk& c : chunks) pairs += c.states.size();
  b.offsets.assign(xg.points() + 1, 0);
  b.input.reserve(pairs);
  b.bounds.reserve(pairs * 2 * xg.dimension());
  for (Chunk& c : chunks) {
    for (std::uint64_t s : c.states) ++b.offsets[s + 1];
    b.input.insert(b.input.end(), c.inputs.begin(), c.inputs.end());
    b.bounds.insert(b.bounds.end(), c.boxes.begin(), c.boxes.end());
    c = Chunk{};
  }
  for (std::uint64_t s = 0; s < xg.points(); ++s) b.offsets[s + 1] += b.offsets[s];
  return b;
}

}  // namespace

std::shared_ptr<const Layout> plant_layout(const Grid& states, const Grid& inputs, Context& context) {
  LayoutBuilder b;
  b.grid("X", states).grid("U", inputs).slot("x", "X", {"state", true}).slot("u", "U", {"input", false});
  return b.build(context);
}

namespace {

// The sizes abstract_plant can hold, checked before any work; the pairs' memory up front.
// `abstracted`: the states whose pairs this run computes (all, or a shard's).
// `slab`: the states computed at once (slab_states).
void check_abstraction_sizes(const Plant& plant, const Grid& xg, const Grid& ug, const std::vector<bool>& removed,
                             std::uint64_t abstracted, std::uint64_t slab) {
  const std::size_t d = xg.dimension(), m = ug.dimension();
  if (plant.state_dimension() != d) {
    throw Error(fmt::format("the plant has {} state dimensions, the state grid {}", plant.state_dimension(), d));
  }
  if (plant.input_dimension() != m) {
    throw Error(fmt::format("the plant has {} input dimensions, the input grid {}", plant.input_dimension(), m));
  }
  if (d > 16) throw Error("plants of more than 16 state dimensions are not supported", ErrorCategory::resource);
  for (const Axis& a : xg.axes()) {
    if (a.points > UINT32_MAX)
      throw Error("state grid axes of more than 2^32 points are not supported", ErrorCategory::resource);
  }
  const std::uint64_t n_states = xg.points(), n_inputs = ug.points();
  if (n_inputs > UINT32_MAX) throw Error("more than 2^32 inputs are not supported", ErrorCategory::resource);
  // Memory before starting: at most every pair of a slab gets a box; with several slabs the
  // boxes of all pairs are kept encoded (a few bytes a pair: 4 counted, the section and its copy in the file).
  const double pair_bytes = 8 + 4 + 8.0 * static_cast<double>(d);
  const double at_once = static_cast<double>(std::min(abstracted, slab)) * static_cast<double>(n_inputs) * pair_bytes;
  const double encoded = abstracted > slab ? static_cast<double>(abstracted) * static_cast<double>(n_inputs) * 4 : 0;
  require_memory(at_once + encoded,
                 fmt::format("the successor boxes of {} states and {} inputs", abstracted, n_inputs));
  if (removed.size() != n_states) throw Error("internal: obstacle mask of the wrong size", ErrorCategory::internal);
}

// Inputs in user units and the reached radius per input (as in SCOTS, the growth bound
// depends on r and u only; zero for a deterministic plant).
struct InputTable {
  std::size_t d = 0, m = 0;  // state and input dimensions
  std::uint64_t count = 0;
  std::vector<double> values, radius;  // count × m, count × d
};
InputTable input_table(const Plant& plant, const Grid& xg, const Grid& ug) {
  const std::size_t d = xg.dimension(), m = ug.dimension();
  const std::uint64_t n_inputs = ug.points();
  InputTable t{d, m, n_inputs, std::vector<double>(n_inputs * m), std::vector<double>(n_inputs * d, 0.0)};
  std::vector<std::uint64_t> idx(m);
  for (std::uint64_t a = 0; a < n_inputs; ++a) {
    ug.unflat(a, idx);
    for (std::size_t j = 0; j < m; ++j) t.values[a * m + j] = ug.axis(j).value(idx[j]);
  }
  if (plant.deterministic()) return t;
  auto eval = plant.evaluator();
  std::vector<double> r0(d);
  for (std::size_t i = 0; i < d; ++i) r0[i] = xg.axis(i).radius();
  for (std::uint64_t a = 0; a < n_inputs; ++a) {
    eval->radius_post(r0.data(), &t.values[a * m], &t.radius[a * d]);
    for (std::size_t i = 0; i < d; ++i) {
      if (!std::isfinite(t.radius[a * d + i]) || t.radius[a * d + i] < 0) {
        throw Error(fmt::format("the plant's growth bound gives radius {} for input {}",
                                format_vector(&t.radius[a * d], d), format_vector(&t.values[a * m], m)));
      }
    }
  }
  return t;
}

// The successor boxes of the states [begin, end) into one chunk (emptied first, its capacity
// kept); `done` counts the states for the progress bar, and the work stops early once another
// thread failed. `eval`: the thread's evaluator, kept across slabs (a plant with passive axes
// remembers the stages of every plane in it: the aircraft's 478 k of them cost 3 s a slab).
void boxes_of_range(PlantEvaluator& eval, const Grid& xg, const InputTable& inputs, const std::vector<bool>& removed,
                    const RemovedCounter* obstacles, std::uint64_t begin, std::uint64_t end, Chunk& c,
                    std::atomic<std::uint64_t>& done, const FirstError& first_error) {
  const std::size_t d = inputs.d, m = inputs.m;
  const std::uint64_t n_inputs = inputs.count;
  c.states.clear();
  c.inputs.clear();
  c.boxes.clear();
  c.transitions = 0;
  c.deterministic = true;
  std::vector<std::uint64_t> idx(d);
  std::vector<double> x(d), next(d);
  std::uint32_t lo[16], hi[16];
  // Room for every pair up front (the memory checks count it): growing by doubling copied the
  // aircraft's tables several times. Untouched capacity costs no memory.
  const std::uint64_t at_most = (end - begin) * n_inputs;
  c.states.reserve(at_most);
  c.inputs.reserve(at_most);
  c.boxes.reserve(at_most * 2 * d);
  for (std::uint64_t s = begin; s < end; ++s) {
    if ((s & 1023) == 0) {
      if (first_error.failed) return;
      done.fetch_add(std::min<std::uint64_t>(1024, end - s), std::memory_order_relaxed);
    }
    if (removed[s]) continue;
    xg.unflat(s, idx);
    for (std::size_t i = 0; i < d; ++i) x[i] = xg.axis(i).value(idx[i]);
    for (std::uint64_t a = 0; a < n_inputs; ++a) {
      const double* u = &inputs.values[a * m];
      eval.post(x.data(), u, next.data());
      const double* r = &inputs.radius[a * d];
      bool inside = true;
      std::uint64_t cells = 1;
      for (std::size_t i = 0; i < d; ++i) {
        if (!std::isfinite(next[i])) {
          throw Error(fmt::format("the plant's dynamics give {} at state {} under input {}",
                                  format_vector(next.data(), d), format_vector(x.data(), d), format_vector(u, m)));
        }
        const Axis& ax = xg.axis(i);
        // SCOTS v0.2: lround((((x' -/+ r') -/+ z) - first)/eta), pair dropped outside the grid.
        const long l = std::lround((((next[i] - r[i]) - ax.z) - ax.first) / ax.eta);
        const long h = std::lround((((next[i] + r[i]) + ax.z) - ax.first) / ax.eta);
        if (l < 0 || h >= static_cast<long>(ax.points) || h < l) {
          inside = false;
          break;
        }
        lo[i] = static_cast<std::uint32_t>(l);
        hi[i] = static_cast<std::uint32_t>(h);
        cells *= static_cast<std::uint64_t>(h - l + 1);
      }
      if (!inside) continue;
      if (obstacles && obstacles->count(lo, hi) > 0) continue;  // the box touches a removed cell
      c.states.push_back(s);
      c.inputs.push_back(static_cast<std::uint32_t>(a));
      c.boxes.insert(c.boxes.end(), lo, lo + d);
      c.boxes.insert(c.boxes.end(), hi, hi + d);
      c.transitions += cells;
      if (cells != 1) c.deterministic = false;
    }
  }
}

// Explicit part: successor boxes of the states in `range`, threads over contiguous
// parts of it (thread t with evaluators[t]), with a progress bar. `chunks`: one per thread,
// refilled (the previous slab's buffers, so that their pages are not faulted in again).
void successor_chunks(std::vector<PlantEvaluatorPtr>& evaluators, const Grid& xg, const InputTable& inputs,
                      const std::vector<bool>& removed, const RemovedCounter* obstacles, StateRange range,
                      ProgressStage& progress, std::uint64_t done_before, std::vector<Chunk>& chunks) {
  const auto threads = static_cast<unsigned>(evaluators.size());
  const std::uint64_t n_states = range.last - range.first;
  chunks.resize(threads);
  std::atomic<std::uint64_t> done{0};
  FirstError first_error;
  std::mutex mutex;
  std::condition_variable all_done;
  unsigned finished = 0;
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      try {
        boxes_of_range(*evaluators[t], xg, inputs, removed, obstacles, range.first + n_states * t / threads,
                       range.first + n_states * (t + 1) / threads, chunks[t], done, first_error);
      } catch (...) {
        first_error.set(std::current_exception());
      }
      std::lock_guard lock(mutex);
      if (++finished == threads) all_done.notify_one();
    });
  }
  {
    std::unique_lock lock(mutex);
    while (!all_done.wait_for(lock, std::chrono::milliseconds(100), [&] { return finished == threads; })) {
      progress.update(done_before + done.load());
    }
  }
  for (std::thread& th : pool) th.join();
  if (first_error.error) std::rethrow_exception(first_error.error);
}

// Every grid point but the removed ones.
Set kept_states(const std::shared_ptr<const Layout>& layout, const Grid& xg, const std::vector<bool>& removed) {
  Set all = Set::all(layout, {{0, Copy::current}});
  if (std::find(removed.begin(), removed.end(), true) == removed.end()) return all;
  const std::size_t d = xg.dimension();
  const detail::SpaceCodec xcodec(*layout, {{0, Copy::current}});
  std::vector<detail::Key> removed_keys;
  std::vector<std::uint64_t> idx(d);
  for (std::uint64_t s = 0; s < xg.points(); ++s) {
    if (!removed[s]) continue;
    xg.unflat(s, idx);
    detail::Key k = 0;
    for (std::size_t i = 0; i < d; ++i) k |= xcodec.key_part(i, idx[i]);
    removed_keys.push_back(k);
  }
  std::sort(removed_keys.begin(), removed_keys.end());
  return all - Set(layout, {{0, Copy::current}}, detail::build_from_sorted_keys(removed_keys, xcodec.sorted_vars()));
}

// States per slab: whole blocks of the boxes section (plant_boxes.hpp), as many as fit in
// `budget` bytes at the worst case of a box per pair (its table entry and a construction key).
std::uint64_t slab_states(std::uint64_t states, std::uint64_t inputs, std::size_t d, std::uint64_t budget) {
  if (budget == 0) budget = std::uint64_t{1} << 30;
  const std::uint64_t block = box_block_states(states);
  const double per_state = static_cast<double>(inputs) * (8 + 4 + 8.0 * static_cast<double>(d) + 24);
  const auto blocks = static_cast<std::uint64_t>(static_cast<double>(budget) / per_state / static_cast<double>(block));
  return std::max<std::uint64_t>(1, blocks) * block;
}

// A slab's boxes into the section's encoder (chunks cover increasing state ranges in thread order).
void encode_chunks(const std::vector<Chunk>& chunks, std::size_t d, BoxesEncoder& encoder) {
  for (const Chunk& c : chunks) {
    for (std::size_t p = 0; p < c.states.size();) {
      std::size_t q = p;
      while (q < c.states.size() && c.states[q] == c.states[p]) ++q;
      encoder.add(c.states[p], &c.inputs[p], &c.boxes[p * 2 * d], q - p);
      p = q;
    }
  }
}

}  // namespace

StateRange shard_range(const std::vector<bool>& removed, unsigned index, unsigned count) {
  if (count == 0 || index >= count) {
    throw Error(fmt::format("internal: shard {} of {}", index, count), ErrorCategory::internal);
  }
  const std::uint64_t n = removed.size();
  const std::uint64_t kept = static_cast<std::uint64_t>(std::count(removed.begin(), removed.end(), false));
  // Balanced: shard i starts at the first state whose kept predecessors number at least
  // ceil(kept * i / count) (removed states at a border go to the shard before it).
  std::vector<std::uint64_t> starts(count + 1, n);
  starts[0] = 0;
  std::uint64_t seen = 0;
  unsigned next = 1;
  for (std::uint64_t s = 0; s < n && next < count; ++s) {
    if (removed[s]) continue;
    while (next < count && seen == (kept * next + count - 1) / count) starts[next++] = s;
    ++seen;
  }
  // Aligned: each start moved to the nearest block of the boxes section, when every part still
  // keeps a state; merge then copies every block as its shard stored it (plant_shards.hpp).
  const std::uint64_t block = box_block_states(n);
  std::vector<std::uint64_t> aligned = starts;
  for (unsigned i = 1; i < count; ++i) aligned[i] = std::min(n, (starts[i] + block / 2) / block * block);
  bool keeps = true;
  for (unsigned i = 0; i < count && keeps; ++i) {
    keeps = aligned[i] < aligned[i + 1] &&
        std::find(removed.begin() + static_cast<long>(aligned[i]), removed.begin() + static_cast<long>(aligned[i + 1]),
                  false) != removed.begin() + static_cast<long>(aligned[i + 1]);
  }
  const std::vector<std::uint64_t>& chosen = keeps ? aligned : starts;
  return {chosen[index], chosen[index + 1]};
}

PlantAbstraction abstract_plant(const Plant& plant, const Grid& xg, const Grid& ug, const std::vector<bool>& removed,
                                const AbstractionOptions& options, Context& context) {
  const auto start = Clock::now();
  if (options.shard && (options.shard->count == 0 || options.shard->index >= options.shard->count)) {
    throw Error(fmt::format("shard {}/{} does not exist: the index runs from 0 to the count minus one",
                            options.shard->index, options.shard->count),
                ErrorCategory::usage);
  }
  const std::uint64_t n_states = xg.points(), n_inputs = ug.points();
  // Sizes and memory before anything is allocated (a shard's part: about 1/count of the states).
  const std::uint64_t slab = slab_states(n_states, n_inputs, xg.dimension(), options.slab_bytes);
  check_abstraction_sizes(plant, xg, ug, removed,
                          options.shard ? (n_states + options.shard->count - 1) / options.shard->count : n_states,
                          slab);
  const std::uint64_t kept = static_cast<std::uint64_t>(std::count(removed.begin(), removed.end(), false));
  if (options.shard && options.shard->count > kept) {
    throw Error(fmt::format("{} shards of {} states: give at most one shard per state", options.shard->count, kept),
                ErrorCategory::usage);
  }
  const StateRange range = options.shard ? shard_range(removed, options.shard->index, options.shard->count)
                                         : StateRange{0, n_states};
  unsigned threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(
      std::min<std::uint64_t>(threads, std::max<std::uint64_t>(1, (range.last - range.first) / 64)));

  const InputTable inputs = input_table(plant, xg, ug);
  std::unique_ptr<RemovedCounter> obstacles;
  if (kept < n_states) obstacles = std::make_unique<RemovedCounter>(xg, removed);
  auto layout = plant_layout(xg, ug, context);
  ProgressStage progress("abstraction: successor boxes", range.last - range.first, options.progress);

  // Slabs of whole blocks of the boxes section, so that each encodes on its own and the
  // pairs of one slab only are in memory. One slab (every case study) keeps the boxes
  // materialized, as the later stages like them best.
  const bool slabbed = range.last - range.first > slab;
  std::optional<BoxesEncoder> encoder;
  std::shared_ptr<PlantBoxes> boxes;
  if (slabbed) {
    std::vector<std::uint64_t> extent;
    for (const Axis& a : xg.axes()) extent.push_back(a.points);
    encoder.emplace(std::move(extent), n_inputs);
  }
  bdd relation = bddfalse;
  std::uint64_t total = 0, pairs = 0;
  bool deterministic = true;
  double seconds_explicit = 0, seconds_bdd = 0;
  // Bulk part of one slab: its relation BDD, directly in the plant layout's order, joined to
  // the others; its boxes encoded (zlib) on another thread meanwhile, as BuDDy is single-threaded.
  std::vector<detail::Key> keys;  // the construction's keys, a buffer for every slab
  auto bulk = [&](std::vector<Chunk>& chunks) {
    const auto bdd_start = Clock::now();
    std::uint64_t slab_total = 0, slab_pairs = 0;
    for (const Chunk& c : chunks) {
      slab_total += c.transitions;
      slab_pairs += c.states.size();
      deterministic = deterministic && c.deterministic;
    }
    BulkConstruction method = options.construction;
    if (method == BulkConstruction::automatic) {
      // Enumerating the cells of the boxes costs a key per transition; the
      // bounds construction costs a key per pair and one relational product.
      method = slab_total > 2 * slab_pairs ? BulkConstruction::bounds : BulkConstruction::transitions;
    }
    std::future<void> encoding;
    if (slabbed) encoding = std::async(std::launch::async, [&] { encode_chunks(chunks, xg.dimension(), *encoder); });
    const BoxSource source{chunks, xg, ug, threads, slab_total, slab_pairs};
    const bdd part = method == BulkConstruction::bounds ? build_by_bounds(source, *layout, context, keys)
                                                        : build_by_transitions(source, *layout, keys);
    relation = slabbed ? relation | part : part;
    total += slab_total;
    pairs += slab_pairs;
    if (slabbed) {
      encoding.get();
    } else {
      boxes = std::make_shared<PlantBoxes>(successor_boxes(chunks, xg, ug));
    }
    seconds_bdd += since(bdd_start);
  };
  // One slab after the other: running slab k's bulk part beside the workers of slab k+1 was
  // slower on two cores (the aircraft: 94 s against 68 s; BuDDy and the workers compete for
  // the caches).
  std::vector<PlantEvaluatorPtr> evaluators;
  for (unsigned t = 0; t < threads; ++t) evaluators.push_back(plant.evaluator());
  std::vector<Chunk> chunks;
  for (std::uint64_t first = range.first; first < range.last;) {
    const std::uint64_t last = slabbed ? std::min(range.last, (first / slab + 1) * slab) : range.last;
    const auto slab_start = Clock::now();
    successor_chunks(evaluators, xg, inputs, removed, obstacles.get(), {first, last}, progress, first - range.first,
                     chunks);
    seconds_explicit += since(slab_start);
    bulk(chunks);
    first = last;
  }
  chunks = {};
  keys = {};
  if (slabbed) boxes = std::make_shared<PlantBoxes>(encoded_boxes(encoder->finish(), xg, ug, "the abstraction"));
  Set state_set = kept_states(layout, xg, removed);

  Relation transitions(layout, {0}, {1}, {0}, relation);
  AbstractionStats stats;
  stats.states = kept;
  stats.removed = n_states - kept;
  stats.inputs = n_inputs;
  stats.pairs = pairs;
  stats.transitions = Count(total);
  stats.deterministic = deterministic;
  stats.bdd_nodes = transitions.nodes();
  stats.threads = threads;
  stats.seconds_explicit = seconds_explicit;
  stats.seconds_bdd = seconds_bdd;
  stats.seconds = since(start);
  return PlantAbstraction{layout, std::move(transitions), std::move(state_set), stats, std::move(boxes), options.shard,
                          range};
}

}  // namespace sense
