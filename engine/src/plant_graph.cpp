#include <sense/error.hpp>
#include <sense/memory.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plant_graph.hpp>

#include "detail/bdd_walk.hpp"
#include "detail/space_codec.hpp"

#include <algorithm>
#include <limits>

namespace sense {

std::optional<std::vector<PlantGraph::Weight>> PlantGraph::forward(const std::vector<Weight>& v) const {
  std::vector<Weight> out(states, 0);
  for (std::uint64_t x = 0; x < states; ++x) {
    Weight sum = 0;
    for (std::uint64_t i = offsets[x]; i < offsets[x + 1]; ++i) {
      const Weight next = sum + v[targets[i]];
      if (next < sum) return std::nullopt;
      sum = next;
    }
    out[x] = sum;
  }
  return out;
}

bool PlantGraph::has_edge(std::uint64_t from, std::uint64_t to) const {
  const auto begin = targets.begin() + static_cast<long>(offsets[from]);
  const auto end = targets.begin() + static_cast<long>(offsets[from + 1]);
  return std::binary_search(begin, end, to);
}

std::shared_ptr<const PlantGraph> plant_graph(const PlantModel& plant) {
  if (plant.graph) return plant.graph;
  const Layout& l = *plant.layout;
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
  graph->in_state_set.assign(graph->states, false);
  std::vector<std::uint64_t> idx(d);
  plant.states.for_each([&](const Element& s) {
    graph->in_state_set[g.flat(s)] = true;
    return true;
  });
  plant.graph = graph;
  return graph;
}

}  // namespace sense
