#include <sense/error.hpp>
#include <sense/memory.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plant_boxes.hpp>
#include <sense/plant_graph.hpp>

#include "detail/bdd_walk.hpp"
#include "detail/space_codec.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <thread>

namespace sense {

namespace {

std::vector<bool> state_membership(const PlantModel& plant) {
  const Grid& g = plant.layout->slot(plant.layout->slot_index("x")).grid;
  std::vector<bool> in(g.points(), false);
  plant.states.for_each([&](const Element& s) {
    in[g.flat(s)] = true;
    return true;
  });
  return in;
}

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

// The corners of a box for inclusion-exclusion over d-dimensional prefix
// sums: 2^d flat indices with signs (corners below the grid dropped).
template <std::size_t D>
std::size_t box_corners(const std::vector<std::uint64_t>& stride, const std::uint32_t* lo, const std::uint32_t* hi,
                        std::size_t d, std::uint64_t* index, bool* negative) {
  const std::size_t dims = D ? D : d;
  std::size_t n = 1;
  index[0] = 0;
  negative[0] = false;
  for (std::size_t i = 0; i < dims; ++i) {
    const std::uint64_t up = hi[i] * stride[i];
    if (lo[i] == 0) {
      for (std::size_t k = 0; k < n; ++k) index[k] += up;
      continue;
    }
    const std::uint64_t down = (lo[i] - 1) * stride[i];
    for (std::size_t k = 0; k < n; ++k) {
      index[n + k] = index[k] + down;
      negative[n + k] = !negative[k];
      index[k] += up;
    }
    n *= 2;
  }
  return n;
}

bool same_box(const std::uint32_t* a, const std::uint32_t* b, std::size_t d) {
  return std::equal(a, a + 2 * d, b);
}

// Whether the state's boxes, in input order and without repeats, move
// monotonically along every axis: lower and upper bounds both non-decreasing
// or both non-increasing. Then B_i ∩ B_j ⊆ B_k for i < k < j, so the boxes
// holding a cell are consecutive and the union is Σ B_i - Σ (B_i ∩ B_i+1).
bool is_chain(const PlantBoxes& b, std::uint64_t begin, std::uint64_t end) {
  const std::size_t d = b.dimension();
  std::vector<int> direction(d, 0);
  std::uint64_t previous = begin;
  for (std::uint64_t p = begin + 1; p < end; ++p) {
    if (same_box(b.lo(p), b.lo(previous), d)) continue;
    for (std::size_t i = 0; i < d; ++i) {
      const int dl = (b.lo(p)[i] > b.lo(previous)[i]) - (b.lo(p)[i] < b.lo(previous)[i]);
      const int dh = (b.hi(p)[i] > b.hi(previous)[i]) - (b.hi(p)[i] < b.hi(previous)[i]);
      for (int step : {dl, dh}) {
        if (step == 0) continue;
        if (direction[i] == 0) direction[i] = step;
        if (direction[i] != step) return false;
      }
    }
    previous = p;
  }
  return true;
}

// Boxes beyond this dimension use cells: 2^d corners per box sum.
constexpr std::size_t max_corner_dimension = 10;
// Cells kept for states that are not chains, at most (8 bytes each).
constexpr std::uint64_t max_union_cells = std::uint64_t{1} << 27;

std::shared_ptr<PlantGraph> graph_from_boxes(const PlantModel& plant) {
  const PlantBoxes& b = *plant.boxes;
  const std::size_t d = b.dimension();
  auto graph = std::make_shared<PlantGraph>();
  graph->boxes = plant.boxes;
  graph->states = b.states();
  graph->degree.assign(graph->states, 0);
  graph->chain.assign(graph->states, true);
  graph->union_offsets.assign(graph->states + 1, 0);
  std::vector<std::uint64_t> stride(d, 1);
  for (std::size_t i = 1; i < d; ++i) stride[i] = stride[i - 1] * b.extent[i - 1];
  std::vector<std::uint64_t> cells;
  for (std::uint64_t x = 0; x < graph->states; ++x) {
    const std::uint64_t begin = b.offsets[x], end = b.offsets[x + 1];
    std::uint64_t degree = 0;
    for (std::uint64_t p = begin; p < end; ++p) degree += b.cells(p);
    graph->degree[x] = degree;
    if (d > max_corner_dimension || !is_chain(b, begin, end)) {
      graph->chain[x] = false;
      if (graph->union_cells.size() + degree > max_union_cells) return nullptr;
      cells.clear();
      std::vector<std::uint32_t> at(d);
      for (std::uint64_t p = begin; p < end; ++p) {
        const std::uint32_t* lo = b.lo(p);
        const std::uint32_t* hi = b.hi(p);
        std::copy(lo, lo + d, at.begin());
        while (true) {
          std::uint64_t flat = 0;
          for (std::size_t i = 0; i < d; ++i) flat += at[i] * stride[i];
          cells.push_back(flat);
          std::size_t i = 0;
          while (i < d && at[i] == hi[i]) at[i] = lo[i], ++i;
          if (i == d) break;
          ++at[i];
        }
      }
      std::sort(cells.begin(), cells.end());
      cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
      graph->union_cells.insert(graph->union_cells.end(), cells.begin(), cells.end());
    }
    graph->union_offsets[x + 1] = graph->union_cells.size();
  }
  return graph;
}

}  // namespace

namespace {

// (A v_k)[x] for K vectors at once: the box bookkeeping is shared and the
// prefix sums are interleaved, so one cache line serves every vector. Sums are
// modulo 2^128 (exact, see forward); D = 0 is any dimension.
template <std::size_t K, std::size_t D>
void forward_boxes(const PlantGraph& g, const std::vector<Weight>& prefix, const std::vector<std::uint64_t>& stride,
                   const std::array<const std::vector<Weight>*, K>& v, std::array<std::vector<Weight>, K>& out) {
  const PlantBoxes& b = *g.boxes;
  const std::size_t d = b.dimension();
  parallel_ranges(g.states, [&](std::uint64_t first, std::uint64_t last) {
    std::vector<std::uint32_t> meet(2 * d);
    std::vector<std::uint64_t> index(std::size_t{1} << d);
    std::unique_ptr<bool[]> negative(new bool[std::size_t{1} << d]);
    auto add_box = [&](const std::uint32_t* lo, const std::uint32_t* hi, bool subtract, std::array<Weight, K>& sum) {
      const std::size_t n = box_corners<D>(stride, lo, hi, d, index.data(), negative.get());
      for (std::size_t c = 0; c < n; ++c) {
        const Weight* p = &prefix[index[c] * K];
        const bool minus = negative[c] != subtract;
        for (std::size_t k = 0; k < K; ++k) sum[k] = minus ? sum[k] - p[k] : sum[k] + p[k];
      }
    };
    for (std::uint64_t x = first; x < last; ++x) {
      std::array<Weight, K> sum{};
      if (g.chain[x]) {
        const std::uint64_t begin = b.offsets[x], end = b.offsets[x + 1];
        std::uint64_t previous = begin;
        for (std::uint64_t p = begin; p < end; ++p) {
          if (p != begin && same_box(b.lo(p), b.lo(previous), d)) continue;
          add_box(b.lo(p), b.hi(p), false, sum);
          if (p != begin) {
            bool empty = false;
            for (std::size_t i = 0; i < d; ++i) {
              meet[i] = std::max(b.lo(p)[i], b.lo(previous)[i]);
              meet[d + i] = std::min(b.hi(p)[i], b.hi(previous)[i]);
              empty = empty || meet[i] > meet[d + i];
            }
            if (!empty) add_box(meet.data(), meet.data() + d, true, sum);
          }
          previous = p;
        }
      } else {
        for (std::uint64_t i = g.union_offsets[x]; i < g.union_offsets[x + 1]; ++i) {
          for (std::size_t k = 0; k < K; ++k) sum[k] += (*v[k])[g.union_cells[i]];
        }
      }
      for (std::size_t k = 0; k < K; ++k) out[k][x] = sum[k];
    }
  });
}

template <std::size_t K>
std::optional<std::array<std::vector<Weight>, K>> forward_all(const PlantGraph& g, const std::array<const std::vector<Weight>*, K>& v) {
  std::array<std::vector<Weight>, K> out;
  for (auto& o : out) o.assign(g.states, 0);
  if (!g.boxes) {
    for (std::size_t k = 0; k < K; ++k) {
      for (std::uint64_t x = 0; x < g.states; ++x) {
        Weight sum = 0;
        for (std::uint64_t i = g.offsets[x]; i < g.offsets[x + 1]; ++i) {
          const Weight next = sum + (*v[k])[g.targets[i]];
          if (next < sum) return std::nullopt;
          sum = next;
        }
        out[k][x] = sum;
      }
    }
    return out;
  }
  // Every entry of A·v is at most Σ v: when that fits, the modular sums are exact.
  for (std::size_t k = 0; k < K; ++k) {
    Weight total = 0;
    for (Weight w : *v[k]) {
      if (total + w < total) return std::nullopt;
      total += w;
    }
  }
  const PlantBoxes& b = *g.boxes;
  const std::size_t d = b.dimension();
  std::vector<std::uint64_t> stride(d, 1);
  for (std::size_t i = 1; i < d; ++i) stride[i] = stride[i - 1] * b.extent[i - 1];
  // Interleaved prefix sums: entry x of vector k at x * K + k.
  std::vector<Weight> prefix(g.states * K);
  for (std::uint64_t x = 0; x < g.states; ++x) {
    for (std::size_t k = 0; k < K; ++k) prefix[x * K + k] = (*v[k])[x];
  }
  for (std::size_t i = 0; i < d; ++i) {
    const std::uint64_t run = stride[i] * b.extent[i];
    for (std::uint64_t block = 0; block < g.states; block += run) {
      for (std::uint64_t x = block + stride[i]; x < block + run; ++x) {
        for (std::size_t k = 0; k < K; ++k) prefix[x * K + k] += prefix[(x - stride[i]) * K + k];
      }
    }
  }
  switch (d) {
    case 1: forward_boxes<K, 1>(g, prefix, stride, v, out); break;
    case 2: forward_boxes<K, 2>(g, prefix, stride, v, out); break;
    case 3: forward_boxes<K, 3>(g, prefix, stride, v, out); break;
    case 4: forward_boxes<K, 4>(g, prefix, stride, v, out); break;
    case 5: forward_boxes<K, 5>(g, prefix, stride, v, out); break;
    case 6: forward_boxes<K, 6>(g, prefix, stride, v, out); break;
    default: forward_boxes<K, 0>(g, prefix, stride, v, out); break;
  }
  return out;
}

}  // namespace

std::optional<std::vector<PlantGraph::Weight>> PlantGraph::forward(const std::vector<Weight>& v) const {
  auto out = forward_all<1>(*this, {&v});
  if (!out) return std::nullopt;
  return std::move((*out)[0]);
}

std::optional<std::pair<std::vector<PlantGraph::Weight>, std::vector<PlantGraph::Weight>>> PlantGraph::forward(
    const std::vector<Weight>& v, const std::vector<Weight>& w) const {
  auto out = forward_all<2>(*this, {&v, &w});
  if (!out) return std::nullopt;
  return std::make_pair(std::move((*out)[0]), std::move((*out)[1]));
}

bool PlantGraph::has_edge(std::uint64_t from, std::uint64_t to) const {
  if (!boxes) {
    const auto begin = targets.begin() + static_cast<long>(offsets[from]);
    const auto end = targets.begin() + static_cast<long>(offsets[from + 1]);
    return std::binary_search(begin, end, to);
  }
  const PlantBoxes& b = *boxes;
  std::vector<std::uint64_t> cell(b.dimension());
  for (std::size_t i = 0; i < b.dimension(); ++i) {
    cell[i] = to % b.extent[i];
    to /= b.extent[i];
  }
  for (std::uint64_t p = b.offsets[from]; p < b.offsets[from + 1]; ++p) {
    bool inside = true;
    for (std::size_t i = 0; i < b.dimension(); ++i) inside = inside && b.lo(p)[i] <= cell[i] && cell[i] <= b.hi(p)[i];
    if (inside) return true;
  }
  return false;
}

std::shared_ptr<const PlantGraph> plant_graph(const PlantModel& plant) {
  if (plant.graph) return plant.graph;
  const Layout& l = *plant.layout;
  if (plant.boxes) {
    if (auto graph = graph_from_boxes(plant)) {
      graph->in_state_set = state_membership(plant);
      plant.graph = graph;
      return plant.graph;
    }
  }
  const std::size_t x = l.slot_index("x"), u = l.slot_index("u");
  const Grid& g = l.slot(x).grid;
  const Count transitions = plant.transitions.count();
  // Enumerating F costs about 40 bytes and a few steps per transition: beyond
  // 2^28 transitions (or the memory) the rules count symbolically instead.
  if (transitions > Count(std::uint64_t{1} << 28)) return nullptr;
  const double n = static_cast<double>(transitions.convert_to<std::uint64_t>());
  try {
    require_memory(n * 24 + static_cast<double>(g.points()) * 32, "the explicit plant graph");
  } catch (const Error&) {
    return nullptr;
  }
  auto graph = std::make_shared<PlantGraph>();
  graph->states = g.points();
  graph->degree.assign(graph->states, 0);
  // Edges of F as (from, to) pairs, then a counting sort by source and a
  // sort of each (short) row: no global sort of millions of pairs.
  std::vector<std::uint64_t> from_of, to_of;
  from_of.reserve(static_cast<std::size_t>(n));
  to_of.reserve(static_cast<std::size_t>(n));
  const detail::SpaceCodec codec(l, plant.transitions.full_space());
  const std::size_t d = g.dimension(), m = l.slot(u).grid.dimension();
  Element e;
  detail::for_each_minterm(plant.transitions.function(), codec.sorted_vars(), [&](const std::vector<std::uint8_t>& bits) {
    if (codec.decode(bits, e)) {
      const std::uint64_t from = g.flat({e.data(), d});
      ++graph->degree[from];
      from_of.push_back(from);
      to_of.push_back(g.flat({e.data() + d + m, d}));
    }
    return true;
  });
  std::vector<std::uint64_t> start(graph->states + 1, 0);
  for (std::uint64_t f : from_of) ++start[f + 1];
  for (std::uint64_t i = 1; i <= graph->states; ++i) start[i] += start[i - 1];
  std::vector<std::uint64_t> rows(to_of.size());
  {
    std::vector<std::uint64_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < from_of.size(); ++i) rows[fill[from_of[i]]++] = to_of[i];
  }
  from_of = {};
  to_of = {};
  graph->offsets.assign(graph->states + 1, 0);
  graph->targets.reserve(rows.size());
  for (std::uint64_t x = 0; x < graph->states; ++x) {
    const auto begin = rows.begin() + static_cast<long>(start[x]), end = rows.begin() + static_cast<long>(start[x + 1]);
    std::sort(begin, end);
    const auto last = std::unique(begin, end);  // ∃u: one edge per target
    graph->targets.insert(graph->targets.end(), begin, last);
    graph->offsets[x + 1] = graph->targets.size();
  }
  graph->in_state_set = state_membership(plant);
  plant.graph = graph;
  return graph;
}

}  // namespace sense
