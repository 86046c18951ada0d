#include "detail/box_terms.hpp"

#include <sense/plant_boxes.hpp>

#include <algorithm>
#include <array>
#include <exception>
#include <map>
#include <mutex>
#include <thread>

namespace sense {

namespace {

using Weight = PlantGraph::Weight;

// Runs body(begin, end) over [0, n) on the hardware threads.
template <class Body>
void parallel_ranges(std::uint64_t n, const Body& body) {
  const unsigned threads = static_cast<unsigned>(
      std::min<std::uint64_t>(std::max(1u, std::thread::hardware_concurrency()), std::max<std::uint64_t>(1, n / 4096)));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back([&, t] { body(n * t / threads, n * (t + 1) / threads); });
  body(0, n / threads);
  for (std::thread& th : pool) th.join();
}

bool same_box(const std::uint32_t* a, const std::uint32_t* b, std::size_t d) {
  for (std::size_t i = 0; i < 2 * d; ++i) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

// Whether box ∪ merged is a box, and if so makes merged that box: when they
// differ on one axis at most and their intervals there overlap or touch.
// Consecutive boxes of a chain mostly do (a step of the input moves the box
// along one axis): the run then counts as one box, and its intersections
// inside the run never become terms.
bool merges_into(const std::uint32_t* box, std::uint32_t* merged, std::size_t d) {
  std::size_t axis = d;
  for (std::size_t i = 0; i < d; ++i) {
    if (box[i] == merged[i] && box[d + i] == merged[d + i]) continue;
    if (axis != d) return false;
    axis = i;
  }
  if (axis == d) return true;
  if (box[axis] > merged[d + axis] + 1 || box[d + axis] + 1 < merged[axis]) return false;
  merged[axis] = std::min(merged[axis], box[axis]);
  merged[d + axis] = std::max(merged[d + axis], box[d + axis]);
  return true;
}

// Beyond this dimension boxes use cells: 2^d corners per rare term.
constexpr std::size_t max_corner_dimension = 10;

// Lower and upper bounds both non-decreasing or both non-increasing along
// every axis, repeats skipped (see box_terms.hpp); `bounds` holds n boxes of
// d <= max_corner_dimension axes.
bool is_chain(const std::uint32_t* bounds, std::size_t n, std::size_t d) {
  std::array<int, max_corner_dimension> direction{};
  const std::uint32_t* previous = bounds;
  for (std::size_t k = 1; k < n; ++k) {
    const std::uint32_t* box = bounds + k * 2 * d;
    if (same_box(box, previous, d)) continue;
    for (std::size_t i = 0; i < 2 * d; ++i) {
      const int step = (box[i] > previous[i]) - (box[i] < previous[i]);
      int& dir = direction[i % d];
      if (step == 0) continue;
      if (dir == 0) dir = step;
      if (dir != step) return false;
    }
    previous = box;
  }
  return true;
}

// Cells kept for states that are not chains, at most (4 bytes each).
constexpr std::uint64_t max_union_cells = std::uint64_t{1} << 28;

// The 2^d corner offsets of a shape from a term's corner: added (even number
// of lower corners) and subtracted.
void shape_corners(const BoxTerms& t, const std::vector<std::uint32_t>& widths, std::vector<std::uint64_t>& added,
                   std::vector<std::uint64_t>& subtracted) {
  const std::size_t d = widths.size();
  added.clear();
  subtracted.clear();
  for (std::size_t mask = 0; mask < (std::size_t{1} << d); ++mask) {
    std::uint64_t offset = 0;
    bool negative = false;
    for (std::size_t i = 0; i < d; ++i) {
      if (mask & (std::size_t{1} << i)) {
        negative = !negative;
      } else {
        offset += widths[i] * t.padded_stride[i];
      }
    }
    (negative ? subtracted : added).push_back(offset);
  }
}

// The K sums of one box from K interleaved prefix tables (entry x of table k at x·K + k).
template <std::size_t K, class T>
void box_sums(const T* prefix, std::uint64_t corner, const std::vector<std::uint64_t>& added,
              const std::vector<std::uint64_t>& subtracted, T* sum) {
  for (std::size_t k = 0; k < K; ++k) sum[k] = 0;
  for (std::uint64_t o : added) {
    for (std::size_t k = 0; k < K; ++k) sum[k] += prefix[(corner + o) * K + k];
  }
  for (std::uint64_t o : subtracted) {
    for (std::size_t k = 0; k < K; ++k) sum[k] -= prefix[(corner + o) * K + k];
  }
}

// visit(x, at) for every state x in order, at its padded position Σ (c_i + 1) padded_stride_i.
template <class Visit>
void for_each_padded_cell(const BoxTerms& t, const Visit& visit) {
  const std::size_t d = t.extent.size();
  std::vector<std::uint64_t> cell(d, 0);
  std::uint64_t at = 0;
  for (std::size_t i = 0; i < d; ++i) at += t.padded_stride[i];
  for (std::uint64_t x = 0; x < t.states; ++x) {
    visit(x, at);
    for (std::size_t i = 0; i < d; ++i) {
      at += t.padded_stride[i];
      if (++cell[i] < t.extent[i]) break;
      at -= t.extent[i] * t.padded_stride[i];
      cell[i] = 0;
    }
  }
}

// Interleaved prefix sums of the K vectors on the padded grid: v at (c + 1),
// zeros on the lower layers.
template <std::size_t K, class T>
void padded_prefix(const BoxTerms& t, const std::vector<const std::vector<Weight>*>& v, std::vector<T>& prefix) {
  const std::size_t d = t.extent.size();
  prefix.assign(t.padded * K, 0);
  for_each_padded_cell(t, [&](std::uint64_t x, std::uint64_t at) {
    for (std::size_t k = 0; k < K; ++k) prefix[at * K + k] = static_cast<T>((*v[k])[x]);
  });
  for (std::size_t i = 0; i < d; ++i) {
    const std::uint64_t s = t.padded_stride[i] * K, run = s * (t.extent[i] + 1);
    for (std::uint64_t block = 0; block < t.padded * K; block += run) {
      for (std::uint64_t x = block + s; x < block + run; ++x) prefix[x] += prefix[x - s];
    }
  }
}

// The sums over the box of these widths at every position, one axis at a
// time: along axis i, J(x) = J(x + w_i e_i) - J(x) turns sums over (.., x]
// into sums over (x, x + w_i] (d passes of one subtraction each, where the
// corners cost 2^d lookups per position). Starting from the prefix sums, the
// result at a term's corner is its box sum. Positions whose box leaves the
// grid get meaningless values (or none) and are never read: a pass reads
// only positions that share their coordinate on the axes done before.
template <std::size_t K, class T>
const T* window_sums(const BoxTerms& t, const std::vector<T>& prefix, const std::vector<std::uint32_t>& widths,
                     std::vector<T>& a, std::vector<T>& b) {
  a.resize(t.padded * K);
  b.resize(t.padded * K);
  const T* in = prefix.data();
  T* out = a.data();
  for (std::size_t i = 0; i < widths.size(); ++i) {
    const std::uint64_t shift = widths[i] * t.padded_stride[i] * K;
    parallel_ranges(t.padded * K - shift, [&](std::uint64_t first, std::uint64_t last) {
      for (std::uint64_t x = first; x < last; ++x) out[x] = in[x + shift] - in[x];
    });
    in = out;
    out = out == a.data() ? b.data() : a.data();
  }
  return in;
}

// body(p) for p in [0, n), each on one thread; the threads share the p.
template <class Body>
void parallel_parts(std::size_t n, const Body& body) {
  const std::size_t threads = std::min<std::size_t>(std::max(1u, std::thread::hardware_concurrency()), n);
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (std::size_t p = t; p < n; p += threads) body(p);
    });
  }
  for (std::size_t p = 0; p < n; p += std::max<std::size_t>(threads, 1)) body(p);
  for (std::thread& th : pool) th.join();
}

template <std::size_t K, class T>
void forward_groups(const BoxTerms& t, const std::vector<const std::vector<Weight>*>& v,
                    std::vector<std::vector<Weight>>& out) {
  // Kept between calls (one call at a time): the tables are large, and fresh
  // pages cost more than the sums.
  static std::mutex busy;
  const std::lock_guard lock(busy);
  static std::vector<T> prefix, sums, spare;
  padded_prefix<K, T>(t, v, prefix);
  std::vector<std::uint64_t> added, subtracted;
  for (const BoxTerms::Group& g : t.groups) {
    shape_corners(t, g.widths, added, subtracted);
    const bool window = windowed(t, g);
    const T* window_sum = window ? window_sums<K, T>(t, prefix, g.widths, sums, spare) : nullptr;
    // A part's terms belong to its own states: one thread each, no two write the same entry.
    parallel_parts(g.parts.size(), [&](std::size_t p) {
      T local[K];
      for (int minus = 0; minus < 2; ++minus) {
        (minus ? g.parts[p].minus : g.parts[p].plus).for_each([&](const BoxTerms::Term& term) {
          const T* sum = local;
          if (window) {
            sum = &window_sum[term.corner * K];
          } else {
            box_sums<K, T>(prefix.data(), term.corner, added, subtracted, local);
          }
          for (std::size_t k = 0; k < K; ++k) {
            Weight& target = out[k][term.state];
            target = minus ? target - static_cast<Weight>(sum[k]) : target + static_cast<Weight>(sum[k]);
          }
        });
      }
    });
  }
}

// ---- Aᵀ p (push): out[y] = Σ_x p[x] [y ∈ U(x)] ----
//
// The transpose of the product above: a term adds ±p[state] at the 2^d
// corners of its box in a difference table D, and suffix sums over D (the
// transpose of the prefix sums) give every cell's total. A frequent shape
// puts its terms' values at their corners only, in an impulse table, and
// the transposed axis passes (out[y] = in[y - s] - in[y]) spread each to its
// 2^d corners. Each thread takes whole groups with tables of its own; their
// D are added before the suffix sums.

template <class T>
struct PushTables {
  std::vector<T> impulse, scratch, difference;
};

// The value a term pushes: ±p[state], or ±1 for p = 1.
template <class T>
T pushed(const T* p, const BoxTerms::Term& term, bool minus) {
  const T value = p ? p[term.state] : T(1);
  return minus ? T(0) - value : value;
}

template <class T>
void push_group(const BoxTerms& t, const BoxTerms::Group& g, const T* p, PushTables<T>& tables) {
  T* d = tables.difference.data();
  if (!windowed(t, g)) {
    std::vector<std::uint64_t> added, subtracted;
    shape_corners(t, g.widths, added, subtracted);
    for (const BoxTerms::Part& part : g.parts) {
      for (int minus = 0; minus < 2; ++minus) {
        (minus ? part.minus : part.plus).for_each([&](const BoxTerms::Term& term) {
          const T value = pushed(p, term, minus != 0);
          for (std::uint64_t o : added) d[term.corner + o] += value;
          for (std::uint64_t o : subtracted) d[term.corner + o] -= value;
        });
      }
    }
    return;
  }
  std::fill(tables.impulse.begin(), tables.impulse.end(), T(0));
  T* impulse = tables.impulse.data();
  for (const BoxTerms::Part& part : g.parts) {
    for (int minus = 0; minus < 2; ++minus) {
      (minus ? part.minus : part.plus).for_each([&](const BoxTerms::Term& term) {
        impulse[term.corner] += pushed(p, term, minus != 0);
      });
    }
  }
  // Values move only up from corners whose boxes fit: nothing leaves the table.
  T* in = impulse;
  T* out = tables.scratch.data();
  const std::size_t axes = g.widths.size();
  for (std::size_t i = 0; i < axes; ++i) {
    const std::uint64_t shift = g.widths[i] * t.padded_stride[i];
    const bool last = i + 1 == axes;
    T* target = last ? d : out;
    for (std::uint64_t y = 0; y < std::min(shift, t.padded); ++y) target[y] = last ? target[y] - in[y] : T(0) - in[y];
    for (std::uint64_t y = shift; y < t.padded; ++y) {
      const T v = in[y - shift] - in[y];
      target[y] = last ? target[y] + v : v;
    }
    std::swap(in, out);
  }
}

template <class T>
void backward_groups(const BoxTerms& t, const T* p, std::vector<T>& out) {
  static std::mutex busy;  // the tables are kept between calls: fresh pages cost more than the sums
  const std::lock_guard lock(busy);
  static std::vector<PushTables<T>> tables;
  const std::size_t threads = std::min<std::size_t>(std::max(1u, std::thread::hardware_concurrency()),
                                                    std::max<std::size_t>(1, t.groups.size()));
  tables.resize(threads);
  // The largest groups first, each to the thread with the fewest terms so far.
  std::vector<std::size_t> order(t.groups.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return t.groups[a].size() > t.groups[b].size(); });
  std::vector<std::vector<std::size_t>> mine(threads);
  std::vector<std::size_t> load(threads, 0);
  for (std::size_t k : order) {
    const auto least = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    mine[least].push_back(k);
    load[least] += t.groups[k].size() + (windowed(t, t.groups[k]) ? t.padded : 0);
  }
  parallel_parts(threads, [&](std::size_t j) {
    PushTables<T>& own = tables[j];
    own.difference.assign(t.padded, T(0));
    bool any_window = false;
    for (std::size_t k : mine[j]) any_window = any_window || windowed(t, t.groups[k]);
    if (any_window) {
      own.impulse.resize(t.padded);
      own.scratch.resize(t.padded);
    }
    for (std::size_t k : mine[j]) push_group(t, t.groups[k], p, own);
  });
  std::vector<T>& d = tables[0].difference;
  for (std::size_t j = 1; j < threads; ++j) {
    const T* other = tables[j].difference.data();
    parallel_ranges(t.padded, [&](std::uint64_t first, std::uint64_t last) {
      for (std::uint64_t y = first; y < last; ++y) d[y] += other[y];
    });
  }
  // Suffix sums along every axis: cell c then holds Σ over the boxes that contain it, at Σ (c_i + 1) stride_i.
  const std::size_t axes = t.extent.size();
  for (std::size_t i = 0; i < axes; ++i) {
    const std::uint64_t stride = t.padded_stride[i], run = stride * (t.extent[i] + 1);
    parallel_ranges(t.padded / run, [&](std::uint64_t first, std::uint64_t last) {
      for (std::uint64_t block = first * run; block < last * run; block += run) {
        for (std::uint64_t y = block + run - stride; y-- > block;) d[y] += d[y + stride];
      }
    });
  }
  for_each_padded_cell(t, [&](std::uint64_t x, std::uint64_t at) { out[x] += d[at]; });
}

template <class T>
void forward_dispatch(const BoxTerms& t, const std::vector<const std::vector<Weight>*>& v,
                      std::vector<std::vector<Weight>>& out) {
  const std::size_t k_count = v.size();
  if (k_count == 1) {
    forward_groups<1, T>(t, v, out);
  } else if (k_count == 2) {
    forward_groups<2, T>(t, v, out);
  } else {
    for (std::size_t k = 0; k < k_count; ++k) {
      std::vector<std::vector<Weight>> one(1, std::move(out[k]));
      forward_groups<1, T>(t, {v[k]}, one);
      out[k] = std::move(one[0]);
    }
  }
}

}  // namespace

// One build range's terms, before the ranges are joined.
struct RangeGroup {
  std::vector<std::uint32_t> widths;
  BoxTerms::Part terms;
};

struct RangeTerms {
  std::vector<RangeGroup> groups;
  std::vector<std::uint32_t> union_cells;
  Wide cells = 0;
  bool too_many = false;
};

// The terms of the states [first, last): groups of their own (state order),
// the cells of non-chain states, and Σ cells; deg and the per-state cell
// counts (in union_offsets[x + 1]) are written directly.
void build_range(const PlantBoxes& b, BoxTerms& t, std::uint64_t first, std::uint64_t last,
                 std::vector<std::uint64_t>& degree, RangeTerms& part) {
  const std::size_t d = b.dimension();
  std::map<std::vector<std::uint32_t>, std::size_t> group_of;
  // Shapes packed into one word when they fit (the usual case): group k has packed_keys[k].
  std::vector<std::uint64_t> packed_keys;
  const unsigned width_bits = d ? static_cast<unsigned>(64 / d) : 64;
  bool packable = d <= 64;
  for (std::uint64_t e : t.extent) packable = packable && (width_bits >= 64 || e < (std::uint64_t{1} << width_bits));
  std::vector<std::uint32_t> widths(d), last_widths[2];
  std::uint64_t last_key[2] = {0, 0};
  bool have_last[2] = {false, false};
  std::size_t last_group[2] = {0, 0};
  auto add = [&](std::uint64_t state, const std::uint32_t* lo, const std::uint32_t* hi, int minus) {
    std::uint64_t corner = 0, key = 0;
    for (std::size_t i = 0; i < d; ++i) {
      widths[i] = hi[i] - lo[i] + 1;
      corner += lo[i] * t.padded_stride[i];  // the padded position of lo - 1
      if (packable) key |= static_cast<std::uint64_t>(widths[i]) << (i * width_bits);
    }
    // Consecutive terms mostly share their shape: remember the last one of each sign.
    const bool same = have_last[minus] && (packable ? key == last_key[minus] : widths == last_widths[minus]);
    if (!same) {
      have_last[minus] = true;
      std::size_t id = part.groups.size();
      if (packable) {
        // Few shapes (Inver: 19): a scan of their keys beats hashing.
        const auto known = std::find(packed_keys.begin(), packed_keys.end(), key);
        if (known != packed_keys.end()) {
          id = static_cast<std::size_t>(known - packed_keys.begin());
        } else {
          packed_keys.push_back(key);
        }
        last_key[minus] = key;
      } else {
        id = group_of.try_emplace(widths, id).first->second;
        last_widths[minus] = widths;
      }
      if (id == part.groups.size()) part.groups.push_back({widths, {}});
      last_group[minus] = id;
    }
    BoxTerms::Part& g = part.groups[last_group[minus]].terms;
    (minus ? g.minus : g.plus).push_back({static_cast<std::uint32_t>(state), static_cast<std::uint32_t>(corner)});
  };

  std::vector<std::uint32_t> cells, at(d), meet(2 * d);
  std::array<std::uint32_t, 2 * max_corner_dimension> merged{}, done{};
  b.for_each_state(
      [&](std::uint64_t x, const std::uint32_t*, const std::uint32_t* boxes, std::size_t n) {
        std::uint64_t total = 0;
        for (std::size_t k = 0; k < n; ++k) total += box_cells(boxes + k * 2 * d, d);
        degree[x] = total;
        part.cells += total;
        if (n == 0) return true;
        if (d <= max_corner_dimension && is_chain(boxes, n, d)) {
          // The chain's runs that are boxes merge first (see merges_into), with
          // fewer terms (Inver: 10.2 M -> 3.5 M). The merged boxes are a chain
          // again: a run's union is its bounding box, whose bounds along each
          // axis are its first box's and its last's, so they move the same way.
          std::copy(boxes, boxes + 2 * d, merged.begin());
          bool have_done = false;
          auto finish = [&] {
            add(x, merged.data(), merged.data() + d, 0);
            if (have_done) {
              bool empty = false;
              for (std::size_t i = 0; i < d; ++i) {
                meet[i] = std::max(merged[i], done[i]);
                meet[d + i] = std::min(merged[d + i], done[d + i]);
                empty = empty || meet[i] > meet[d + i];
              }
              if (!empty) add(x, meet.data(), meet.data() + d, 1);
            }
            done = merged;
            have_done = true;
          };
          for (std::size_t k = 1; k < n; ++k) {
            const std::uint32_t* box = boxes + k * 2 * d;
            if (merges_into(box, merged.data(), d)) continue;
            finish();
            std::copy(box, box + 2 * d, merged.begin());
          }
          finish();
        } else {
          if (part.union_cells.size() + total > max_union_cells) {
            part.too_many = true;
            return false;
          }
          cells.clear();
          for (std::size_t k = 0; k < n; ++k) {
            const std::uint32_t* lo = boxes + k * 2 * d;
            const std::uint32_t* hi = lo + d;
            std::copy(lo, lo + d, at.begin());
            while (true) {
              std::uint64_t flat = 0;
              for (std::size_t i = 0; i < d; ++i) flat += at[i] * t.stride[i];
              cells.push_back(static_cast<std::uint32_t>(flat));
              std::size_t i = 0;
              while (i < d && at[i] == hi[i]) at[i] = lo[i], ++i;
              if (i == d) break;
              ++at[i];
            }
          }
          std::sort(cells.begin(), cells.end());
          cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
          part.union_cells.insert(part.union_cells.end(), cells.begin(), cells.end());
          t.union_offsets[x + 1] = cells.size();
        }
        return true;
      },
      first, last);
}

std::optional<BoxTerms> box_terms(const PlantBoxes& b, std::vector<std::uint64_t>& degree, Count& transitions) {
  const std::size_t d = b.dimension();
  BoxTerms t;
  t.extent = b.extent;
  t.states = b.states();
  if (t.states >= (std::uint64_t{1} << 32)) return std::nullopt;
  t.stride.assign(d, 1);
  t.padded_stride.assign(d, 1);
  for (std::size_t i = 1; i < d; ++i) {
    t.stride[i] = t.stride[i - 1] * t.extent[i - 1];
    t.padded_stride[i] = t.padded_stride[i - 1] * (t.extent[i - 1] + 1);
  }
  t.padded = d ? t.padded_stride[d - 1] * (t.extent[d - 1] + 1) : 1;
  if (t.padded >= (std::uint64_t{1} << 32)) return std::nullopt;
  degree.assign(t.states, 0);
  t.union_offsets.assign(t.states + 1, 0);

  // Threads take ranges of states that start on block boundaries; each builds
  // its own groups, merged in range order so that every group stays in state order.
  const std::uint64_t grain = b.range_granularity();
  const unsigned threads = static_cast<unsigned>(
      std::min<std::uint64_t>(std::max(1u, std::thread::hardware_concurrency()),
                              std::max<std::uint64_t>(1, t.states / std::max<std::uint64_t>(grain, 4096))));
  std::vector<RangeTerms> parts(threads);
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(threads);
  for (unsigned k = 0; k < threads; ++k) {
    const std::uint64_t blocks = (t.states + grain - 1) / grain;
    const std::uint64_t first = blocks * k / threads * grain,
                        last = std::min(t.states, blocks * (k + 1) / threads * grain);
    auto work = [&, k, first, last] {
      try {
        build_range(b, t, first, last, degree, parts[k]);
      } catch (...) {
        errors[k] = std::current_exception();
      }
    };
    if (k + 1 < threads) {
      pool.emplace_back(work);
    } else {
      work();
    }
  }
  for (std::thread& th : pool) th.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  Wide total_cells = 0;
  std::map<std::vector<std::uint32_t>, std::size_t> group_of;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    RangeTerms& part = parts[p];
    if (part.too_many || t.union_cells.size() + part.union_cells.size() > max_union_cells) return std::nullopt;
    total_cells += part.cells;
    t.union_cells.insert(t.union_cells.end(), part.union_cells.begin(), part.union_cells.end());
    for (RangeGroup& g : part.groups) {
      const auto [it, added] = group_of.try_emplace(g.widths, t.groups.size());
      if (added) t.groups.push_back({g.widths, std::vector<BoxTerms::Part>(parts.size())});
      t.groups[it->second].parts[p] = std::move(g.terms);
    }
    part = RangeTerms{};
  }
  // union_offsets[x + 1] holds the cell count of state x: make it offsets.
  for (std::uint64_t x = 0; x < t.states; ++x) t.union_offsets[x + 1] += t.union_offsets[x];
  transitions = count_of(total_cells);
  return t;
}

bool windowed(const BoxTerms& t, const BoxTerms::Group& g) {
  return static_cast<double>(g.size()) > t.window_cost * static_cast<double>(t.padded);
}

bool forward_terms(const BoxTerms& t, const std::vector<const std::vector<Weight>*>& v,
                   std::vector<std::vector<Weight>>& out) {
  // Every entry of A·v is at most Σ v: when that fits the type, the modular sums are exact.
  bool narrow = true;  // every Σ v[k] < 2^64
  for (const auto* vk : v) {
    Weight total = 0;
    for (Weight w : *vk) {
      if (total + w < total) return false;
      total += w;
    }
    narrow = narrow && (total >> 64) == 0;
  }
  const std::size_t k_count = v.size();
  out.assign(k_count, std::vector<Weight>(t.states, 0));
  parallel_ranges(t.states, [&](std::uint64_t first, std::uint64_t last) {
    for (std::size_t k = 0; k < k_count; ++k) {
      for (std::uint64_t x = first; x < last; ++x) {
        Weight sum = 0;
        for (std::uint64_t i = t.union_offsets[x]; i < t.union_offsets[x + 1]; ++i) sum += (*v[k])[t.union_cells[i]];
        out[k][x] = sum;
      }
    }
  });
  if (t.groups.empty()) return true;
  if (narrow) {
    forward_dispatch<std::uint64_t>(t, v, out);
  } else {
    forward_dispatch<Weight>(t, v, out);
  }
  return true;
}

template <class T>
void backward_terms(const BoxTerms& t, const std::vector<T>* p, std::vector<T>& out) {
  out.assign(t.states, T(0));
  // States whose boxes are no chain push to the cells of their union.
  for (std::uint64_t x = 0; x < t.states; ++x) {
    const T value = p ? (*p)[x] : T(1);
    for (std::uint64_t i = t.union_offsets[x]; i < t.union_offsets[x + 1]; ++i) out[t.union_cells[i]] += value;
  }
  if (!t.groups.empty()) backward_groups<T>(t, p ? p->data() : nullptr, out);
}

template SENSE_API void backward_terms<std::uint64_t>(const BoxTerms&, const std::vector<std::uint64_t>*,
                                                      std::vector<std::uint64_t>&);
template SENSE_API void backward_terms<Weight>(const BoxTerms&, const std::vector<Weight>*, std::vector<Weight>&);

}  // namespace sense
