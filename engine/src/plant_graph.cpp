#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/memory.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plant_boxes.hpp>
#include <sense/plant_graph.hpp>

#include "detail/bdd_walk.hpp"
#include "detail/box_terms.hpp"
#include "detail/space_codec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <future>
#include <limits>

namespace sense {

namespace {

// Enumerates the smaller of the state set and its complement (usually the
// obstacles, often nothing): elements cost a microsecond each.
std::vector<bool> state_membership(const PlantModel& plant) {
  const Grid& g = plant.layout->slot(plant.layout->slot_index("x")).grid;
  const Set removed = plant.states.complement();
  const bool by_removed = removed.count() < plant.states.count();
  std::vector<bool> in(g.points(), by_removed);
  (by_removed ? removed : plant.states).for_each([&](const Element& s) {
    in[g.flat(s)] = !by_removed;
    return true;
  });
  return in;
}

using Weight = PlantGraph::Weight;

// Σ p, or nothing beyond 2^128.
template <class P>
std::optional<Wide> checked_total(const std::vector<P>& p) {
  Wide total = 0;
  for (P v : p) {
    if (total + v < total) return std::nullopt;
    total += v;
  }
  return total;
}

// No BDD work in here: it may run beside the rule's (prefetch_plant_graph).
std::shared_ptr<PlantGraph> graph_from_boxes(const std::shared_ptr<const PlantBoxes>& boxes,
                                             std::vector<bool> in_state_set) {
  const auto start = std::chrono::steady_clock::now();
  auto graph = std::make_shared<PlantGraph>();
  auto terms = box_terms(*boxes, graph->degree, graph->transitions);
  if (!terms) return nullptr;
  log::detail(fmt::format("plant graph: terms of {} pairs in {:.3f} s", boxes->pairs(),
                          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
  graph->in_state_set = std::move(in_state_set);
  graph->boxes = boxes;
  graph->states = terms->states;
  graph->terms = std::make_shared<const BoxTerms>(std::move(*terms));
  return graph;
}

template <std::size_t K>
std::optional<std::array<std::vector<Weight>, K>> forward_all(const PlantGraph& g,
                                                              const std::array<const std::vector<Weight>*, K>& v) {
  std::array<std::vector<Weight>, K> out;
  if (!g.boxes) {
    for (auto& o : out) o.assign(g.states, 0);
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
  std::vector<const std::vector<Weight>*> in(v.begin(), v.end());
  std::vector<std::vector<Weight>> result;
  if (!forward_terms(*g.terms, in, result)) return std::nullopt;
  for (std::size_t k = 0; k < K; ++k) out[k] = std::move(result[k]);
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

std::optional<Count> PlantGraph::total(const std::vector<Weight>& v) {
  const auto sum = checked_total(v);
  if (!sum) return std::nullopt;
  return count_of(*sum);
}

namespace {

// Σ p[x] v[x] exactly: 128-bit partial sums while the products fit.
template <class P, class V>
Count dot(const std::vector<P>& p, const V& v) {
  Count total = 0;
  Wide part = 0;
  for (std::size_t x = 0; x < p.size(); ++x) {
    const Wide a = p[x], b = static_cast<Wide>(v[x]);
    if (a == 0 || b == 0) continue;
    if ((a >> 64) != 0 || (b >> 64) != 0) {
      total += count_of(a) * count_of(b);
      continue;
    }
    const Wide product = a * b;
    if (part + product < part) {
      total += count_of(part);
      part = 0;
    }
    part += product;
  }
  return total + count_of(part);
}

}  // namespace

std::optional<std::vector<std::pair<Count, Count>>> PlantGraph::chain_sums(std::size_t steps) const {
  std::vector<std::pair<Count, Count>> out;
  if (!terms) {
    std::vector<Weight> w(degree.begin(), degree.end()), s(in_state_set.begin(), in_state_set.end());
    for (std::size_t k = 0; k <= steps; ++k) {
      const auto tw = total(w), ts = total(s);
      if (!tw || !ts) return std::nullopt;
      out.emplace_back(*tw, *ts);
      if (k == steps) break;
      auto next = forward(w, s);
      if (!next) return std::nullopt;
      w = std::move(next->first);
      s = std::move(next->second);
    }
    return out;
  }
  // p_k = (Aᵀ)^k 1 in 64 bits while Σ p_k < 2^64 (every entry of Aᵀ p is at most Σ p), then in 128.
  std::vector<std::uint64_t> narrow, narrow_next;
  std::vector<Weight> wide, wide_next;
  bool ones = true, is_wide = false;
  for (std::size_t k = 0; k <= steps; ++k) {
    if (ones) {
      const auto deg = checked_total(degree);
      if (!deg) return std::nullopt;
      out.emplace_back(count_of(*deg),
                       Count(static_cast<std::uint64_t>(std::count(in_state_set.begin(), in_state_set.end(), true))));
    } else if (is_wide) {
      out.emplace_back(dot(wide, degree), dot(wide, in_state_set));
    } else {
      out.emplace_back(dot(narrow, degree), dot(narrow, in_state_set));
    }
    if (k == steps) break;
    if (ones) {
      backward_terms<std::uint64_t>(*terms, nullptr, narrow);
      ones = false;
      continue;
    }
    if (!is_wide) {
      const auto sum = checked_total(narrow);
      if (sum && (*sum >> 64) == 0) {
        backward_terms<std::uint64_t>(*terms, &narrow, narrow_next);
        std::swap(narrow, narrow_next);
        continue;
      }
      wide.assign(narrow.begin(), narrow.end());
      is_wide = true;
    }
    if (!checked_total(wide)) return std::nullopt;
    backward_terms<Weight>(*terms, &wide, wide_next);
    std::swap(wide, wide_next);
  }
  return out;
}

bool PlantGraph::has_edge(std::uint64_t from, std::uint64_t to) const {
  if (!boxes) {
    const auto begin = targets.begin() + static_cast<long>(offsets[from]);
    const auto end = targets.begin() + static_cast<long>(offsets[from + 1]);
    return std::binary_search(begin, end, to);
  }
  const std::size_t d = boxes->dimension();
  std::vector<std::uint64_t> cell(d);
  for (std::size_t i = 0; i < d; ++i) {
    cell[i] = to % boxes->extent[i];
    to /= boxes->extent[i];
  }
  bool found = false;
  boxes->for_each_state([&](std::uint64_t x, const std::uint32_t*, const std::uint32_t* bounds, std::size_t n) {
    if (x < from) return true;
    for (std::size_t k = 0; k < n && !found; ++k) {
      bool inside = true;
      for (std::size_t i = 0; i < d; ++i)
        inside = inside && bounds[k * 2 * d + i] <= cell[i] && cell[i] <= bounds[k * 2 * d + d + i];
      found = inside;
    }
    return false;
  });
  return found;
}

void prefetch_plant_graph(const PlantModel& plant) {
  if (plant.graph || plant.pending_graph.valid() || !plant.boxes) return;
  plant.pending_graph = std::async(std::launch::async, [boxes = plant.boxes, in = state_membership(plant)]() mutable {
                          return std::shared_ptr<const PlantGraph>(graph_from_boxes(boxes, std::move(in)));
                        }).share();
}

namespace {

// The boxes must hold F's transitions (a plant file's section against its relation).
std::shared_ptr<const PlantGraph> checked(const PlantModel& plant, std::shared_ptr<const PlantGraph> graph) {
  const Count relation = plant.transitions.count();
  if (graph->transitions != relation) {
    const std::string source = graph->boxes->source.empty() ? std::string("the plant")
                                                            : "'" + graph->boxes->source + "'";
    throw Error(fmt::format("{} is corrupted: its successor boxes hold {} transitions, its relation {}", source,
                            to_string(graph->transitions), to_string(relation)));
  }
  plant.graph = graph;
  return graph;
}

}  // namespace

std::shared_ptr<const PlantGraph> plant_graph(const PlantModel& plant) {
  if (plant.graph) return plant.graph;
  const Layout& l = *plant.layout;
  if (plant.pending_graph.valid()) {
    const auto pending = std::move(plant.pending_graph);
    plant.pending_graph = {};
    if (auto graph = pending.get()) return checked(plant, std::move(graph));
  } else if (plant.boxes) {
    if (auto graph = graph_from_boxes(plant.boxes, state_membership(plant))) return checked(plant, std::move(graph));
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
  detail::for_each_minterm(plant.transitions.function(), codec.sorted_vars(),
                           [&](const std::vector<std::uint8_t>& bits) {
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
  graph->transitions = transitions;
  plant.graph = graph;
  return graph;
}

}  // namespace sense
