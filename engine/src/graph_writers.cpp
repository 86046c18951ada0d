#include <sense/atomic_file.hpp>
#include <sense/error.hpp>
#include <sense/graph_writers.hpp>

// GCC 12 reports Boost's own edge iterator (a boost::optional inside) as maybe
// uninitialized when the writers walk edges(g): a false positive, silenced for
// this file only (the warning is issued where Boost's code is, hence before the includes).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <boost/graph/graphml.hpp>
#include <boost/graph/graphviz.hpp>
#include <boost/property_map/dynamic_property_map.hpp>
#include <boost/property_map/function_property_map.hpp>

#include <fmt/format.h>
#include <stdlib.h>

#include <cctype>
#include <ostream>
#include <sstream>
#include <system_error>

namespace sense {
namespace {

using Vertex = StateGraph::vertex_descriptor;
using Edge = StateGraph::edge_descriptor;

// Edges in the order of their source vertex, then of insertion (the order of
// boost::edges, without its iterator, which GCC 12 warns about spuriously).
template <class Visit>
void for_each_edge(const StateGraph& g, Visit visit) {
  for (std::size_t v = 0; v < boost::num_vertices(g); ++v) {
    for (const Edge& e : boost::make_iterator_range(boost::out_edges(v, g))) visit(e);
  }
}

// The attribute of a set: a plain identifier, which DOT attribute names must be
// (set names come from the problem file and may hold anything).
std::string set_property(const std::string& name) {
  std::string out = "in_";
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

// Node and edge data shared by the Graphviz and GraphML writers: the decoded
// label, whether the state is initial, and a flag per set (in_NAME). Flags are
// ints 0/1, not bools: Boost writes GraphML booleans as 0/1, which some readers
// take as false (Java's Boolean.parseBoolean, hence Gephi), while every reader
// parses an int.
void add_common_properties(boost::dynamic_properties& dp, const ExportGraph& graph) {
  const StateGraph& g = graph.graph;
  // Read-only maps: dynamic_properties would otherwise want to write into the const graph.
  dp.property("label", boost::make_function_property_map<Vertex, std::string>([&g](Vertex v) { return g[v].label; }));
  dp.property("initial",
              boost::make_function_property_map<Vertex, int>([&g](Vertex v) { return g[v].initial ? 1 : 0; }));
  for (std::size_t k = 0; k < graph.sets.size(); ++k) {
    dp.property(set_property(graph.sets[k]),
                boost::make_function_property_map<Vertex, int>([&g, k](Vertex v) { return g[v].sets[k] ? 1 : 0; }));
  }
  dp.property("label", boost::make_function_property_map<Edge, std::string>([&g](Edge e) { return g[e].label; }));
}

// Graphviz colours: obstacles dark, every other set its own colour (the first
// set a state belongs to wins), other states white; the initial state bold.
std::string fill_colour(const ExportGraph& graph, const GraphState& s) {
  static const char* palette[] = {"#8fd18f", "#8fb8e0", "#e0c98f", "#e09a8f", "#c59fe0", "#8fe0d8"};
  std::size_t colour = 0;
  for (std::size_t k = 0; k < graph.sets.size(); ++k) {
    const bool obstacle = graph.sets[k] == "obstacles";
    if (s.sets[k]) return obstacle ? "#888888" : palette[colour % std::size(palette)];
    if (!obstacle) ++colour;
  }
  return "#ffffff";
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// FSM values and labels are quoted and may not hold quotes (our values never do).
std::string fsm_quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) out += c == '"' ? '\'' : c;
  return out + "\"";
}

std::string render(const std::function<void(std::ostream&)>& write) {
  std::ostringstream out;
  write(out);
  return out.str();
}

// A temporary directory next to the output, removed unless released.
struct TemporaryDirectory {
  std::filesystem::path path;
  ~TemporaryDirectory() {
    if (path.empty()) return;
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

void write_csv_directory(const std::filesystem::path& path, const ExportGraph& graph) {
  // Both files are rendered before anything touches the disk.
  const std::string nodes = render([&](std::ostream& o) { write_csv_nodes(o, graph); });
  const std::string edges = render([&](std::ostream& o) { write_csv_edges(o, graph); });
  auto write_both = [&](const std::filesystem::path& dir) {
    write_file_atomically(dir / "nodes.csv", [&](std::ostream& o) { o << nodes; });
    write_file_atomically(dir / "edges.csv", [&](std::ostream& o) { o << edges; });
  };
  std::error_code ec;
  const std::filesystem::path target = std::filesystem::absolute(path, ec);
  if (ec || target.filename().empty())
    throw Error(fmt::format("cannot write '{}': not a directory name", path.string()));
  const auto status = std::filesystem::status(target, ec);
  if (std::filesystem::exists(status)) {
    if (!std::filesystem::is_directory(status)) {
      throw Error(
          fmt::format("cannot write '{}': the csv format writes a directory (nodes.csv, edges.csv), and this "
                      "is a file",
                      path.string()));
    }
    write_both(target);
    return;
  }
  // A new directory is filled under a temporary name, then renamed: it appears complete or not at all.
  TemporaryDirectory temp;
  std::string pattern = (target.parent_path() / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw Error(fmt::format("cannot write '{}': {}", path.string(), std::generic_category().message(errno)));
  }
  temp.path = pattern;
  write_both(temp.path);
  std::filesystem::permissions(temp.path,
                               std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
                                   std::filesystem::perms::group_exec | std::filesystem::perms::others_read |
                                   std::filesystem::perms::others_exec,
                               ec);
  std::filesystem::rename(temp.path, target, ec);
  if (ec) throw Error(fmt::format("cannot write '{}': {}", path.string(), ec.message()));
  temp.path.clear();
}

// The FSM format asks for alphanumeric parameter and domain names (issue 19, finding 13): the
// axis separator of "x1_0" and "X_0q" becomes 'a' (axis), giving "x1a0" and "Xa0q".
std::string fsm_name(std::string name) {
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = 'a';
  return name;
}

}  // namespace

GraphFormat graph_format_from(std::string_view name) {
  if (name == "fsm") return GraphFormat::fsm;
  if (name == "csv") return GraphFormat::csv;
  if (name == "dot") return GraphFormat::dot;
  if (name == "graphml") return GraphFormat::graphml;
  throw Error(fmt::format("unknown export format '{}' (known: fsm, csv, dot, graphml)", name), ErrorCategory::usage);
}

std::string_view to_string(GraphFormat format) {
  switch (format) {
    case GraphFormat::fsm: return "fsm";
    case GraphFormat::csv: return "csv";
    case GraphFormat::dot: return "dot";
    case GraphFormat::graphml: return "graphml";
  }
  return "?";
}

void write_fsm(std::ostream& out, const ExportGraph& graph) {
  const StateGraph& g = graph.graph;
  for (const GraphComponent& c : graph.state_components) {
    out << fsm_name(c.name) << '(' << c.values.size() << ") " << fsm_name(c.domain);
    for (const std::string& v : c.values) out << ' ' << fsm_quoted(v);
    out << '\n';
  }
  out << "---\n";
  for (std::size_t v = 0; v < boost::num_vertices(g); ++v) {
    const std::vector<std::uint32_t>& values = g[v].values;
    for (std::size_t i = 0; i < values.size(); ++i) out << (i ? " " : "") << values[i];
    out << '\n';
  }
  out << "---\n";
  // State numbers are 1-based: the n-th line of the states section; the first is initial.
  for_each_edge(g, [&](const Edge& e) {
    out << boost::source(e, g) + 1 << ' ' << boost::target(e, g) + 1 << ' ' << fsm_quoted(g[e].label) << '\n';
  });
}

void write_csv_nodes(std::ostream& out, const ExportGraph& graph) {
  const StateGraph& g = graph.graph;
  out << "id,label";
  for (const GraphComponent& c : graph.state_components) out << ',' << csv_field(c.name);
  out << ",initial";
  for (const std::string& s : graph.sets) out << ',' << csv_field(set_property(s));
  out << '\n';
  for (std::size_t v = 0; v < boost::num_vertices(g); ++v) {
    const GraphState& s = g[v];
    out << v << ',' << csv_field(s.label);
    for (std::size_t i = 0; i < s.values.size(); ++i)
      out << ',' << csv_field(graph.state_components[i].values.at(s.values[i]));
    out << ',' << (s.initial ? 1 : 0);
    for (bool in : s.sets) out << ',' << (in ? 1 : 0);
    out << '\n';
  }
}

void write_csv_edges(std::ostream& out, const ExportGraph& graph) {
  const StateGraph& g = graph.graph;
  out << "source,target,label";
  for (const GraphComponent& c : graph.input_components) out << ',' << csv_field(c.name);
  out << '\n';
  for_each_edge(g, [&](const Edge& e) {
    out << boost::source(e, g) << ',' << boost::target(e, g) << ',' << csv_field(g[e].label);
    const Element& input = g[e].input;
    for (std::size_t i = 0; i < input.size(); ++i)
      out << ',' << csv_field(graph.input_components[i].values.at(input[i]));
    out << '\n';
  });
}

void write_dot(std::ostream& out, const ExportGraph& graph) {
  const StateGraph& g = graph.graph;
  boost::dynamic_properties dp;
  dp.property("node_id", boost::get(boost::vertex_index, g));
  add_common_properties(dp, graph);
  dp.property("style",
              boost::make_function_property_map<Vertex, std::string>([](Vertex) { return std::string("filled"); }));
  dp.property("fillcolor", boost::make_function_property_map<Vertex, std::string>([&graph](Vertex v) {
                return fill_colour(graph, graph.graph[v]);
              }));
  dp.property("penwidth", boost::make_function_property_map<Vertex, std::string>([&g](Vertex v) {
                return std::string(g[v].initial ? "3" : "1");
              }));
  boost::write_graphviz_dp(out, g, dp);
}

void write_graphml_file(std::ostream& out, const ExportGraph& graph) {
  boost::dynamic_properties dp;
  add_common_properties(dp, graph);
  boost::write_graphml(out, graph.graph, dp, true);
}

void write_graph(const std::filesystem::path& path, GraphFormat format, const ExportGraph& graph) {
  switch (format) {
    case GraphFormat::fsm: return write_file_atomically(path, [&](std::ostream& o) { write_fsm(o, graph); });
    case GraphFormat::dot: return write_file_atomically(path, [&](std::ostream& o) { write_dot(o, graph); });
    case GraphFormat::graphml:
      return write_file_atomically(path, [&](std::ostream& o) { write_graphml_file(o, graph); });
    case GraphFormat::csv: return write_csv_directory(path, graph);
  }
}

}  // namespace sense
