#pragma once
// The explicit graph of an export: a Boost.Graph adjacency list whose vertices
// are states (decoded, with their set memberships) and whose edges are
// transitions labelled with their input, built from a GraphSource.
//
// Order (golden files depend on it): without a start state, vertex i is the
// i-th state of the model in lexicographic order of its grid indices; with one,
// the start state is vertex 0 and the others follow in breadth-first order.
// Edges follow their source vertex, each vertex's in lexicographic order of
// (input, successor). Vertex 0 is the initial state either way.
#include <sense/count.hpp>
#include <sense/error.hpp>
#include <sense/export.hpp>
#include <sense/graph_source.hpp>
#include <sense/set.hpp>

#include <boost/graph/adjacency_list.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sense {

struct GraphState {
  Element element;  // grid indices over the source's state space
  std::string label;  // e.g. "10,10/q/1,1/1,1"
  std::vector<std::uint32_t> values;  // per state component, an index into its values
  std::vector<bool> sets;  // membership in ExportGraph::sets, in order
  bool initial = false;
};

struct GraphEdge {
  Element input;  // input-grid indices
  std::string label;  // e.g. "1,-1"
};

// vecS edges: parallel edges (same ends, other inputs) are kept, as an LTS needs.
using StateGraph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS, GraphState, GraphEdge>;

struct ExportGraph {
  StateGraph graph;
  std::vector<GraphComponent> state_components;
  std::vector<GraphComponent> input_components;
  std::vector<std::string> sets;  // names of the sets of GraphState::sets
};

struct GraphRequest {
  std::optional<Element> start;  // only the part reachable from this state
  std::optional<std::size_t> depth;  // only states within this many steps of the start
  std::uint64_t limit = 100000;  // at most this many transitions (and states) ...
  bool force = false;  // ... unless forced
};

// The graph has more transitions or states than the request's limit. Thrown
// before anything is enumerated for whole models (exact counts from the BDDs),
// and as soon as the exploration passes the limit for reachable parts.
class SENSE_API GraphTooLarge : public Error {
 public:
  GraphTooLarge(const std::string& message, Count size, bool exact);
  ~GraphTooLarge() override;
  const Count& size() const noexcept { return size_; }  // the count, or the number explored when passing the limit
  bool exact() const noexcept { return exact_; }

 private:
  Count size_;
  bool exact_;
};

// Throws sense::Error if the start state is not a state of the model, and
// GraphTooLarge (see above) unless the request forces.
SENSE_API ExportGraph build_export_graph(const GraphSource& source, const GraphRequest& request);

}  // namespace sense
