#include <sense/graph_export.hpp>
#include <sense/progress.hpp>

#include <fmt/format.h>

#include <map>

namespace sense {

GraphTooLarge::GraphTooLarge(const std::string& message, Count size, bool exact)
    : Error(message), size_(std::move(size)), exact_(exact) {}
GraphTooLarge::~GraphTooLarge() = default;

namespace {

class Builder {
 public:
  Builder(const GraphSource& source, ExportGraph& out) : source_(source), out_(out) {}

  // The vertex of `state`, added (decoded) when it is new.
  std::size_t vertex(const Element& state) {
    const auto [it, added] = index_.try_emplace(state, boost::num_vertices(out_.graph));
    if (added) {
      GraphState s;
      s.element = state;
      s.label = source_.state_text(state);
      s.values = source_.state_values(state);
      s.sets = source_.memberships(state);
      boost::add_vertex(std::move(s), out_.graph);
    }
    return it->second;
  }

 private:
  const GraphSource& source_;
  ExportGraph& out_;
  std::map<Element, std::size_t> index_;
};

}  // namespace

ExportGraph build_export_graph(const GraphSource& source, const GraphRequest& request) {
  ExportGraph out;
  out.state_components = source.state_components();
  out.input_components = source.input_components();
  for (const GraphSet& s : source.sets()) out.sets.push_back(s.name);
  Builder builder(source, out);
  StateGraph& g = out.graph;

  std::vector<std::size_t> depth;  // of each vertex: steps from the seeds
  if (request.start) {
    if (!source.contains(*request.start)) {
      throw Error(fmt::format("the start state {} is not a state of the model", source.state_text(*request.start)));
    }
    builder.vertex(*request.start);
  } else {
    // Exact sizes first: nothing is enumerated for a model over the limit.
    const Count transitions = source.transition_count(), states = source.state_count();
    if (!request.force && (transitions > request.limit || states > request.limit)) {
      const bool by_transitions = transitions > request.limit;
      throw GraphTooLarge(
          fmt::format("the model has {} {}, more than the limit of {}", (by_transitions ? transitions : states).str(),
                      by_transitions ? "transitions" : "states", request.limit),
          by_transitions ? transitions : states, true);
    }
    source.for_each_state([&](const Element& e) { builder.vertex(e); });
  }
  // FSM files need a state, and an empty graph is never what was asked for.
  if (boost::num_vertices(g) == 0)
    throw Error("nothing to export: the model has no state (an empty controller domain?)");
  g[0].initial = true;
  depth.assign(boost::num_vertices(g), 0);
  const std::size_t seeds = boost::num_vertices(g);

  std::uint64_t edges = 0;
  ProgressStage progress("export");
  // Vertices are numbered in discovery order, so walking them by number is a breadth-first search.
  for (std::size_t v = 0; v < boost::num_vertices(g); ++v) {
    if (progress.due())
      progress.update(v, fmt::format("{} of {} states explored, {} transitions", v, boost::num_vertices(g), edges));
    if (request.depth && depth[v] >= *request.depth) continue;
    const Element state = g[v].element;  // a copy: adding vertices may move the bundle
    // The seeds are states (the start was checked, whole models enumerate states), and so
    // are all successors in closed models; otherwise successors() checks.
    const bool known_state = v < seeds || source.closed();
    for (Successor& s : source.successors(state, known_state)) {
      const std::size_t w = builder.vertex(s.target);
      if (w == depth.size()) depth.push_back(depth[v] + 1);
      GraphEdge e;
      e.label = source.input_text(s.input);
      e.input = std::move(s.input);
      boost::add_edge(v, w, std::move(e), g);
      ++edges;
      const std::uint64_t size = std::max<std::uint64_t>(edges, boost::num_vertices(g));
      if (!request.force && size > request.limit) {
        throw GraphTooLarge(fmt::format("more than {} {} are reachable from {}{}", request.limit,
                                        edges > request.limit ? "transitions" : "states", g[0].label,
                                        request.depth ? fmt::format(" within {} steps", *request.depth) : ""),
                            Count(size), false);
      }
    }
  }
  return out;
}

}  // namespace sense
