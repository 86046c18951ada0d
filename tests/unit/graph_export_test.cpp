// Graph exports read back by the test-side parsers of all four formats: the
// numbers of states and transitions equal the model's (or the symbolically
// computed reachable part's), and every edge decodes to a transition of the BDD
// relation (the plant's F, the NCS model's monolithic relation).
#include <sense/context.hpp>
#include <sense/controller.hpp>
#include <sense/error.hpp>
#include <sense/graph_export.hpp>
#include <sense/graph_writers.hpp>
#include <sense/ncs_model.hpp>
#include <sense/ncs_state.hpp>

#include "graph_parsers.hpp"
#include "ncs_util.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <random>
#include <set>
#include <sstream>

namespace sense {
namespace {

using test::ParsedGraph;

using test::small_plant;

// The four formats, written and read back.
std::vector<std::pair<std::string, ParsedGraph>> round_trips(const ExportGraph& graph) {
  auto text = [&](void (*write)(std::ostream&, const ExportGraph&)) {
    std::ostringstream out;
    write(out, graph);
    return out.str();
  };
  // FSM names are alphanumeric, as the format asks ("x1a0" for the component "x1_0"); checked
  // here, then the engine's names group the components by slot as in the other formats.
  test::ParsedGraph fsm = test::parse_fsm(text(write_fsm));
  EXPECT_EQ(fsm.components.size(), graph.state_components.size());
  for (std::size_t c = 0; c < fsm.components.size() && c < graph.state_components.size(); ++c) {
    std::string expected = graph.state_components[c].name;
    for (char& ch : expected)
      if (ch == '_') ch = 'a';
    EXPECT_EQ(fsm.components[c], expected);
    fsm.components[c] = graph.state_components[c].name;
  }
  return {{"fsm", fsm},
          {"csv", test::parse_csv(text(write_csv_nodes), text(write_csv_edges), graph.state_components.size())},
          {"dot", test::parse_dot(text(write_dot))},
          {"graphml", test::parse_graphml(text(write_graphml_file))}};
}

// State texts as explore reads them ("10,10/q/1,1"), from component values
// (FSM, CSV: slots are the component names up to "_axis") or from the label.
std::vector<std::string> state_texts(const ParsedGraph& g) {
  std::vector<std::string> out;
  if (g.values.empty()) {
    for (const auto& a : g.attributes) out.push_back(a.at("label"));
    return out;
  }
  for (const auto& values : g.values) {
    std::string text, slot;
    std::vector<std::string> group;
    auto flush = [&] {
      if (group.empty()) return;
      bool empty = true;
      std::string joined;
      for (const std::string& v : group) empty = empty && v == "q", joined += (joined.empty() ? "" : ",") + v;
      text += (text.empty() ? "" : "/") + (empty ? std::string("q") : joined);
      group.clear();
    };
    for (std::size_t c = 0; c < values.size(); ++c) {
      const std::string& name = g.components[c];
      const std::size_t us = name.rfind('_');
      const std::string s = us == std::string::npos ? name : name.substr(0, us);
      if (s != slot) flush(), slot = s;
      group.push_back(values[c]);
    }
    flush();
    out.push_back(text);
  }
  return out;
}

Element grid_point(const Grid& grid, const std::string& text) {
  std::vector<double> v;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) v.push_back(std::stod(item));
  const auto idx = grid.indices_of(v);
  if (!idx) throw std::runtime_error("not a grid point: " + text);
  return *idx;
}

Element concat(Element a, const Element& b, const Element& c) {
  a.insert(a.end(), b.begin(), b.end());
  a.insert(a.end(), c.begin(), c.end());
  return a;
}

// Every format: `states` distinct states, `transitions` edges, each one in `relation`
// (an element of the full space: state, input, successor).
void expect_graph(const ExportGraph& graph, const Count& states, const Count& transitions,
                  const std::function<Element(const std::string&)>& decode_state, const Grid& input_grid,
                  const Set& relation) {
  for (const auto& [format, g] : round_trips(graph)) {
    SCOPED_TRACE(format);
    const std::vector<std::string> texts = state_texts(g);
    EXPECT_EQ(Count(texts.size()), states);
    EXPECT_EQ(Count(g.edges.size()), transitions);
    EXPECT_EQ(std::set<std::string>(texts.begin(), texts.end()).size(), texts.size()) << "a state appears twice";
    std::vector<Element> decoded;
    for (const std::string& t : texts) decoded.push_back(decode_state(t));
    for (const test::ParsedEdge& e : g.edges) {
      const Element full = concat(decoded.at(e.from), grid_point(input_grid, e.label), decoded.at(e.to));
      ASSERT_TRUE(relation.contains(full)) << texts[e.from] << " --" << e.label << "--> " << texts[e.to];
    }
  }
}

TEST(GraphExport, WholePlantInEveryFormat) {
  const PlantModel plant = small_plant(7, {4, 3}, {3});
  const std::uint64_t lo[] = {0, 0}, hi[] = {1, 2};
  const Set left = Set::box(plant.layout, {plant.layout->ref("x")}, lo, hi);
  const GraphSource source = GraphSource::plant(plant, {{"left side", left}});
  const ExportGraph graph = build_export_graph(source, {});
  const Grid& xg = plant.layout->slot(0).grid;
  expect_graph(
      graph, plant.states.count(), plant.transitions.count(), [&](const std::string& t) { return grid_point(xg, t); },
      plant.layout->slot(1).grid, plant.transitions.as_set());
  // Set flags are attributes named as identifiers.
  for (const auto& [format, g] : round_trips(graph)) {
    if (format == "fsm") continue;
    std::size_t inside = 0;
    for (const auto& a : g.attributes) inside += a.at("in_left_side") == "1";
    EXPECT_EQ(Count(inside), left.count()) << format;
  }
  // Vertex i is the i-th state in lexicographic order; set memberships match the set.
  const std::vector<Element> states = plant.states.elements();
  ASSERT_EQ(boost::num_vertices(graph.graph), states.size());
  for (std::size_t v = 0; v < states.size(); ++v) {
    EXPECT_EQ(graph.graph[v].element, states[v]);
    EXPECT_EQ(graph.graph[v].sets.at(0), left.contains(states[v]));
    EXPECT_EQ(graph.graph[v].initial, v == 0);
  }
}

TEST(GraphExport, FsmHeaderFollowsTheFormat) {
  const PlantModel plant = small_plant(3, {3}, {2});
  std::ostringstream out;
  write_fsm(out, build_export_graph(GraphSource::plant(plant, {}), {}));
  EXPECT_EQ(out.str().substr(0, out.str().find('\n')), "x(3) X \"0\" \"1\" \"2\"");
}

// The reachable part of an NCS model from its initial state (channels empty),
// against the fixed point of images on the monolithic relation.
void expect_reachable_part(const PlantModel& plant, const NcsModel& m) {
  // The first x0 whose initial state leads somewhere (a random plant may block u0 early).
  const GraphSource source = GraphSource::ncs(m, {});
  std::optional<Set> found;
  for (const Element& x0 : plant.states.elements()) {
    const Set init = m.initial(x0, {1});
    ASSERT_EQ(init.count(), 1);
    GraphRequest probe;
    probe.start = init.elements().at(0);
    if (boost::num_vertices(build_export_graph(source, probe).graph) > 3) {
      found = init;
      break;
    }
  }
  ASSERT_TRUE(found) << "no initial state with a reachable part of 4 states or more";
  const Set init = *found;
  const Element start = init.elements().at(0);

  const Relation r = m.relation();
  Set reach = init;
  for (Set previous = Set::empty(m.layout, m.state_space()); !(previous == reach);) {
    previous = reach;
    reach = reach | r.image(reach);
  }
  const Set monolithic = r.as_set();
  const Count transitions = Set(m.layout, m.full_space(), monolithic.function() & reach.function()).count();

  GraphRequest request;
  request.start = start;
  const ExportGraph graph = build_export_graph(source, request);
  const NcsStateCodec codec(m.layout, m);
  expect_graph(
      graph, reach.count(), transitions, [&](const std::string& t) { return codec.parse(t); },
      m.layout->slot(m.input).grid, monolithic);
  EXPECT_EQ(graph.graph[0].element, start);
  // The q slot x2: its components take the extra value "q" (the last of the domain).
  EXPECT_EQ(graph.state_components.at(1).name, "x2");
  EXPECT_EQ(graph.state_components.at(1).values.back(), "q");
  EXPECT_EQ(graph.state_components.at(1).values.size(), 6u);
}

TEST(GraphExport, ReachablePartOfAnNcsModel) {
  const PlantModel plant = small_plant(11, {5}, {2});
  expect_reachable_part(plant, test::expand(plant, "prolonged", test::constant(2, 2), std::vector<std::uint64_t>{1}));
}

// Delay slots (time-varying rule) are state components like the others.
TEST(GraphExport, ReachablePartOfATimeVaryingModel) {
  const PlantModel plant = small_plant(19, {5}, {2});
  const NcsModel m = test::expand(plant, "time_varying", {1, 2, 1, 2}, std::vector<std::uint64_t>{1});
  ASSERT_FALSE(m.slots_with(SlotRole::delay_code).empty());
  expect_reachable_part(plant, m);
}

// SENSE-compatible models hold codes that are no grid points: refused.
TEST(GraphExport, RawCodeModelsAreRefused) {
  const PlantModel plant = small_plant(3, {4}, {2});
  const NcsModel m =
      test::expand(plant, "prolonged", test::constant(2, 2), std::nullopt, {{"compat", std::string("sense")}});
  ASSERT_TRUE(m.raw_codes);
  EXPECT_NE(test::message_of([&] { GraphSource::ncs(m, {}); }).find("compat=sense"), std::string::npos);
}

TEST(GraphExport, WholeNcsModelCountsAreTheModels) {
  const PlantModel plant = small_plant(5, {4}, {2});
  const NcsModel m = test::expand(plant, "prolonged", test::constant(2, 1));
  const ExportGraph graph = build_export_graph(GraphSource::ncs(m, {}), {});
  const NcsStateCodec codec(m.layout, m);
  expect_graph(
      graph, m.states(), m.transitions(), [&](const std::string& t) { return codec.parse(t); },
      m.layout->slot(m.input).grid, m.relation().as_set());
}

// A controller that admits input 0 only: the closed loop has exactly the model's
// transitions under input 0 from the domain.
TEST(GraphExport, ClosedLoopKeepsTheAdmissibleActionsOnly) {
  const PlantModel plant = small_plant(13, {4}, {2});
  const NcsModel m = test::expand(plant, "prolonged", test::constant(2, 1));
  Controller c;
  c.layout = m.layout;
  c.state = m.state_space();
  c.input = m.input;
  const std::uint64_t zero[] = {0};
  const bdd action0 = m.layout->point({m.input, Copy::current}, zero);
  c.domain = m.valid();
  c.modes = {{"", action0, bddfalse}};
  const ExportGraph graph = build_export_graph(GraphSource::closed_loop(m, c, {}), {});
  const Set allowed(m.layout, m.full_space(), m.monolithic() & action0);
  const NcsStateCodec codec(m.layout, m);
  expect_graph(
      graph, m.states(), allowed.count(), [&](const std::string& t) { return codec.parse(t); },
      m.layout->slot(m.input).grid, allowed);
  // An empty domain leaves nothing to draw: an error, not an empty (invalid FSM) file.
  c.domain = bddfalse;
  EXPECT_NE(
      test::message_of([&] { build_export_graph(GraphSource::closed_loop(m, c, {}), {}); }).find("nothing to export"),
      std::string::npos);
}

// Mode-product states follow the controller's mode logic: in mode k at s the
// acting mode is effective_mode(s, k), the action one of its pairs, the
// successor's mode the acting one.
TEST(GraphExport, ClosedLoopWithModeProductStates) {
  const PlantModel plant = small_plant(17, {4}, {2});
  const NcsModel m = test::expand(plant, "prolonged", test::constant(2, 1));
  Controller c;
  c.layout = m.layout;
  c.state = m.state_space();
  c.input = m.input;
  c.domain = m.valid();
  const std::uint64_t zero[] = {0}, one[] = {1}, lo[] = {0}, mid[] = {1}, hi[] = {3};
  const SlotRef x1{m.plant_state, Copy::current};
  c.modes = {{"A", m.layout->point({m.input, Copy::current}, zero), m.layout->box(x1, lo, mid)},
             {"B", m.layout->point({m.input, Copy::current}, one), m.layout->box(x1, hi, hi)}};
  const GraphSource source = GraphSource::closed_loop(m, c, {}, GraphSource::Modes::product);
  EXPECT_EQ(source.modes(), 2u);
  const ExportGraph graph = build_export_graph(source, {});
  const StateGraph& g = graph.graph;
  EXPECT_EQ(Count(boost::num_vertices(g)), m.states() * 2);
  EXPECT_EQ(Count(boost::num_vertices(g)), source.state_count());
  const Set monolithic = m.relation().as_set();
  Count expected = 0;
  std::size_t advancing = 0;
  for (std::size_t v = 0; v < boost::num_vertices(g); ++v) {
    const Element& e = g[v].element;
    const Element s(e.begin(), e.end() - 1);
    const std::size_t acting = c.effective_mode(s, e.back());
    advancing += acting != e.back();
    const bdd from = Set::point(m.layout, m.state_space(), s).function() & c.modes[acting].pairs;
    expected += Set(m.layout, m.full_space(), monolithic.function() & from).count();
    EXPECT_EQ(g[v].label.substr(g[v].label.size() - 7), " mode " + std::to_string(e.back()));
  }
  EXPECT_GT(advancing, 0u);  // both advance sets hold states
  EXPECT_EQ(Count(boost::num_edges(g)), expected);
  EXPECT_EQ(Count(boost::num_edges(g)), source.transition_count());
  for (std::size_t v = 0; v < boost::num_vertices(g); ++v) {
    for (const auto& edge : boost::make_iterator_range(boost::out_edges(v, g))) {
      const Element& from = g[v].element;
      const Element& to = g[boost::target(edge, g)].element;
      const std::size_t acting = c.effective_mode(Element(from.begin(), from.end() - 1), from.back());
      EXPECT_EQ(to.back(), acting);
      EXPECT_EQ(g[edge].input, (Element{acting}));  // mode k admits input k only
      const Element full =
          concat(Element(from.begin(), from.end() - 1), g[edge].input, Element(to.begin(), to.end() - 1));
      EXPECT_TRUE(monolithic.contains(full));
    }
  }
  // The mode is the FSM's last parameter.
  std::ostringstream out;
  write_fsm(out, graph);
  const ParsedGraph fsm = test::parse_fsm(out.str());
  EXPECT_EQ(fsm.components.back(), "mode");
  EXPECT_EQ(fsm.values.size(), boost::num_vertices(g));
  EXPECT_EQ(fsm.edges.size(), boost::num_edges(g));
}

TEST(GraphExport, LimitsAndBadStarts) {
  const PlantModel plant = small_plant(7, {4, 3}, {3});
  const GraphSource source = GraphSource::plant(plant, {});
  GraphRequest request;
  request.limit = 5;
  try {
    build_export_graph(source, request);
    FAIL() << "no error";
  } catch (const GraphTooLarge& e) {
    EXPECT_TRUE(e.exact());
    EXPECT_EQ(e.size(), plant.transitions.count());
  }
  request.force = true;
  EXPECT_EQ(Count(boost::num_edges(build_export_graph(source, request).graph)), plant.transitions.count());

  request = {};
  request.limit = 1;
  for (const Element& s : plant.states.elements()) {
    if (!request.start && !source.successors(s).empty()) request.start = s;
  }
  request.depth = 0;  // depth 0: the start state alone, within any limit
  EXPECT_EQ(boost::num_vertices(build_export_graph(source, request).graph), 1u);
  request.depth.reset();
  EXPECT_THROW(build_export_graph(source, request), GraphTooLarge);

  request = {};
  request.start = Element{2, 1};  // the removed state (flat 6 = 2 + 4 * 1)
  EXPECT_FALSE(plant.states.contains(*request.start));
  EXPECT_NE(test::message_of([&] { build_export_graph(source, request); }).find("is not a state of the model"),
            std::string::npos);
}

TEST(GraphExport, OutputIsDeterministic) {
  const PlantModel plant = small_plant(9, {3, 3}, {2});
  const NcsModel m = test::expand(plant, "prolonged", test::constant(2, 2));
  std::string first;
  for (int i = 0; i < 2; ++i) {
    std::ostringstream out;
    write_dot(out, build_export_graph(GraphSource::ncs(m, {}), {}));
    if (i == 0)
      first = out.str();
    else
      EXPECT_EQ(out.str(), first);
  }
}

TEST(GraphExport, FormatNames) {
  EXPECT_EQ(graph_format_from("graphml"), GraphFormat::graphml);
  EXPECT_EQ(to_string(GraphFormat::fsm), "fsm");
  try {
    graph_format_from("svg");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.category(), ErrorCategory::usage);
    EXPECT_NE(std::string(e.what()).find("fsm, csv, dot, graphml"), std::string::npos);
  }
}

}  // namespace
}  // namespace sense
