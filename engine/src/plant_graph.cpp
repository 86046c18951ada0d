#include <sense/error.hpp>
#include <sense/memory.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plant_graph.hpp>

#include "detail/bdd_walk.hpp"
#include "detail/space_codec.hpp"

#include <algorithm>
#include <limits>

namespace sense {

std::vector<Count> PlantGraph::forward(const std::vector<Count>& v) const {
  std::vector<Count> out(states, 0);
  for (std::uint64_t x = 0; x < states; ++x) {
    for (std::uint64_t i = offsets[x]; i < offsets[x + 1]; ++i) out[x] += v[targets[i]];
  }
  return out;
}

std::vector<Count> PlantGraph::backward(const std::vector<Count>& v) const {
  std::vector<Count> out(states, 0);
  for (std::uint64_t x = 0; x < states; ++x) {
    if (v[x] == 0) continue;
    for (std::uint64_t i = offsets[x]; i < offsets[x + 1]; ++i) out[targets[i]] += v[x];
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
  std::vector<std::pair<std::uint64_t, std::uint64_t>> edges;
  edges.reserve(static_cast<std::size_t>(n));
  const detail::SpaceCodec codec(l, plant.transitions.full_space());
  const std::size_t d = g.dimension(), m = l.slot(u).grid.dimension();
  Element e;
  detail::for_each_minterm(plant.transitions.function(), codec.sorted_vars(), [&](const std::vector<std::uint8_t>& bits) {
    if (codec.decode(bits, e)) {
      const std::uint64_t from = g.flat({e.data(), d}), to = g.flat({e.data() + d + m, d});
      ++graph->degree[from];
      edges.emplace_back(from, to);
    }
    return true;
  });
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  graph->offsets.assign(graph->states + 1, 0);
  graph->targets.reserve(edges.size());
  for (const auto& [from, to] : edges) {
    ++graph->offsets[from + 1];
    graph->targets.push_back(to);
  }
  for (std::uint64_t i = 1; i <= graph->states; ++i) graph->offsets[i] += graph->offsets[i - 1];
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
