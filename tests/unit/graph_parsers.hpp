#pragma once
// Readers of the four export formats, written for the tests from the formats'
// specifications (not from our writers): each checks the grammar strictly and
// returns the states (as value texts per component, or labels) and the edges.
// Engine-free, so that the CLI tests use them too.
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace sense::test {

struct ParsedEdge {
  std::size_t from = 0, to = 0;  // 0-based
  std::string label;
};

struct ParsedGraph {
  std::vector<std::string> components;  // FSM parameters / CSV columns (empty for DOT, GraphML)
  std::vector<std::vector<std::string>> values;  // per state, per component: the value text (FSM, CSV)
  std::vector<std::map<std::string, std::string>> attributes;  // per state (CSV columns, DOT, GraphML)
  std::vector<ParsedEdge> edges;
};

inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  if (text.empty() || text.back() != '\n') throw std::runtime_error("the text does not end with a newline");
  return out;
}

// mCRL2 / StateVis FSM: parameters `name(n) sort "v1" ... "vn"`, `---`, one line of
// n 0-based value indices per state (state 1 initial), `---`, `from to "label"`
// with 1-based state numbers.
inline ParsedGraph parse_fsm(const std::string& text) {
  const std::vector<std::string> lines = lines_of(text);
  ParsedGraph g;
  std::vector<std::vector<std::string>> domains;
  std::size_t i = 0;
  // Names are alphanumeric (the format's own words; issue 19, finding 13).
  const std::regex parameter(R"re(^([A-Za-z0-9]+)\(([0-9]+)\) ([A-Za-z0-9]+)((?: "[^"]*")*)$)re");
  const std::regex quoted("\"([^\"]*)\"");
  for (; i < lines.size() && lines[i] != "---"; ++i) {
    std::smatch m;
    if (!std::regex_match(lines[i], m, parameter)) throw std::runtime_error("bad parameter line: " + lines[i]);
    g.components.push_back(m[1]);
    std::vector<std::string> values;
    const std::string list = m[4];
    for (auto it = std::sregex_iterator(list.begin(), list.end(), quoted); it != std::sregex_iterator(); ++it) {
      values.push_back((*it)[1]);
    }
    if (values.size() != std::stoul(m[2])) throw std::runtime_error("cardinality differs from the values: " + lines[i]);
    domains.push_back(values);
  }
  if (i == lines.size()) throw std::runtime_error("no state section");
  for (++i; i < lines.size() && lines[i] != "---"; ++i) {
    std::istringstream in(lines[i]);
    std::vector<std::string> state;
    for (std::string word; in >> word;) {
      if (!std::regex_match(word, std::regex("0|[1-9][0-9]*")))
        throw std::runtime_error("bad value index: " + lines[i]);
      const std::size_t k = std::stoul(word), c = state.size();
      if (c >= domains.size() || k >= domains[c].size())
        throw std::runtime_error("value index out of range: " + lines[i]);
      state.push_back(domains[c][k]);
    }
    if (state.size() != domains.size())
      throw std::runtime_error("a state line without a value per parameter: " + lines[i]);
    g.values.push_back(state);
  }
  if (i == lines.size()) throw std::runtime_error("no transition section");
  if (g.values.empty()) throw std::runtime_error("no state");
  const std::regex transition("^(0|[1-9][0-9]*) (0|[1-9][0-9]*) \"([^\"]*)\"$");
  for (++i; i < lines.size(); ++i) {
    std::smatch m;
    if (!std::regex_match(lines[i], m, transition)) throw std::runtime_error("bad transition line: " + lines[i]);
    const std::size_t from = std::stoul(m[1]), to = std::stoul(m[2]);
    if (from < 1 || to < 1 || from > g.values.size() || to > g.values.size()) {
      throw std::runtime_error("a transition between unknown states: " + lines[i]);
    }
    g.edges.push_back({from - 1, to - 1, m[3]});
  }
  return g;
}

// RFC 4180 fields: quoted when they hold commas or quotes, "" for a quote.
inline std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        out.back() += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        out.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  if (quoted) throw std::runtime_error("an unterminated quote: " + line);
  return out;
}

// nodes.csv: id,label,components...,initial,in_SET...; edges.csv: source,target,label,inputs...
// `components` is how many component columns follow the label.
inline ParsedGraph parse_csv(const std::string& nodes, const std::string& edges, std::size_t components) {
  ParsedGraph g;
  const std::vector<std::string> n = lines_of(nodes), e = lines_of(edges);
  if (n.empty() || e.empty()) throw std::runtime_error("a file without its header");
  const std::vector<std::string> header = csv_fields(n[0]);
  if (header.size() < 3 + components || header[0] != "id" || header[1] != "label")
    throw std::runtime_error("bad nodes header");
  g.components.assign(header.begin() + 2, header.begin() + 2 + static_cast<std::ptrdiff_t>(components));
  for (std::size_t i = 1; i < n.size(); ++i) {
    const std::vector<std::string> f = csv_fields(n[i]);
    if (f.size() != header.size()) throw std::runtime_error("a node row of another width: " + n[i]);
    if (f[0] != std::to_string(i - 1)) throw std::runtime_error("node ids are not 0, 1, ...: " + n[i]);
    g.values.emplace_back(f.begin() + 2, f.begin() + 2 + static_cast<std::ptrdiff_t>(components));
    std::map<std::string, std::string> attributes;
    for (std::size_t k = 1; k < f.size(); ++k) attributes[header[k]] = f[k];
    g.attributes.push_back(attributes);
  }
  const std::vector<std::string> eh = csv_fields(e[0]);
  if (eh.size() < 3 || eh[0] != "source" || eh[1] != "target" || eh[2] != "label")
    throw std::runtime_error("bad edges header");
  for (std::size_t i = 1; i < e.size(); ++i) {
    const std::vector<std::string> f = csv_fields(e[i]);
    if (f.size() != eh.size()) throw std::runtime_error("an edge row of another width: " + e[i]);
    const std::size_t from = std::stoul(f[0]), to = std::stoul(f[1]);
    if (from >= g.values.size() || to >= g.values.size())
      throw std::runtime_error("an edge between unknown nodes: " + e[i]);
    g.edges.push_back({from, to, f[2]});
  }
  return g;
}

// Graphviz attribute lists `a=b, c="d e"` (the subset of the DOT grammar our files use).
inline std::map<std::string, std::string> dot_attributes(const std::string& list) {
  std::map<std::string, std::string> out;
  std::size_t i = 0;
  while (i < list.size()) {
    const std::size_t eq = list.find('=', i);
    if (eq == std::string::npos) throw std::runtime_error("bad attribute list: " + list);
    const std::string key = list.substr(i, eq - i);
    std::string value;
    i = eq + 1;
    if (i < list.size() && list[i] == '"') {
      for (++i; i < list.size() && list[i] != '"'; ++i) {
        if (list[i] == '\\' && i + 1 < list.size()) ++i;
        value += list[i];
      }
      if (i == list.size()) throw std::runtime_error("an unterminated quote: " + list);
      ++i;
    } else {
      while (i < list.size() && list[i] != ',') value += list[i++];
    }
    out[key] = value;
    if (i < list.size() && list[i] == ',') ++i;
    while (i < list.size() && list[i] == ' ') ++i;
  }
  return out;
}

// A digraph with one statement per line: `ID [attrs];` and `ID->ID [attrs];`.
inline ParsedGraph parse_dot(const std::string& text) {
  const std::vector<std::string> lines = lines_of(text);
  if (lines.size() < 2 || lines.front() != "digraph G {" || lines.back() != "}")
    throw std::runtime_error("not a digraph");
  ParsedGraph g;
  std::map<std::string, std::size_t> ids;
  const std::regex node(R"re(^([0-9]+) \[(.*)\];$)re"), edge(R"re(^([0-9]+)->([0-9]+) *\[(.*)\];$)re");
  for (std::size_t i = 1; i + 1 < lines.size(); ++i) {
    std::smatch m;
    if (std::regex_match(lines[i], m, node)) {
      if (!ids.emplace(m[1], g.attributes.size()).second) throw std::runtime_error("a node twice: " + lines[i]);
      g.attributes.push_back(dot_attributes(m[2]));
    } else if (std::regex_match(lines[i], m, edge)) {
      if (!ids.count(m[1]) || !ids.count(m[2])) throw std::runtime_error("an edge between unknown nodes: " + lines[i]);
      g.edges.push_back({ids.at(m[1]), ids.at(m[2]), dot_attributes(m[3])["label"]});
    } else {
      throw std::runtime_error("bad statement: " + lines[i]);
    }
  }
  return g;
}

inline std::string xml_text(std::string s) {
  const std::pair<const char*, const char*> entities[] = {
      {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&apos;", "'"}, {"&amp;", "&"}};
  for (const auto& [from, to] : entities) {
    for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + 1))
      s.replace(at, std::string(from).size(), to);
  }
  return s;
}

// GraphML: <key> declarations, then <node id> and <edge source target> elements with <data key> children.
inline ParsedGraph parse_graphml(const std::string& text) {
  ParsedGraph g;
  std::map<std::string, std::pair<std::string, std::string>> keys;  // id -> (for, name)
  std::map<std::string, std::size_t> ids;
  const std::regex key(R"re(<key id="([^"]+)" for="(node|edge)" attr.name="([^"]+)" attr.type="([^"]+)" */>)re");
  const std::regex node(R"re(<node id="([^"]+)">)re"),
      edge(R"re(<edge id="[^"]+" source="([^"]+)" target="([^"]+)">)re");
  const std::regex data(R"re(<data key="([^"]+)">([^<]*)</data>)re");
  if (text.find("<graphml") == std::string::npos || text.find("</graphml>") == std::string::npos)
    throw std::runtime_error("not GraphML");
  enum { none, in_node, in_edge } where = none;
  for (const std::string& line : lines_of(text)) {
    std::smatch m;
    if (std::regex_search(line, m, key)) {
      keys[m[1]] = {m[2], m[3]};
    } else if (std::regex_search(line, m, node)) {
      if (!ids.emplace(m[1], g.attributes.size()).second) throw std::runtime_error("a node twice: " + line);
      g.attributes.emplace_back();
      where = in_node;
    } else if (std::regex_search(line, m, edge)) {
      if (!ids.count(m[1]) || !ids.count(m[2])) throw std::runtime_error("an edge between unknown nodes: " + line);
      g.edges.push_back({ids.at(m[1]), ids.at(m[2]), ""});
      where = in_edge;
    } else if (std::regex_search(line, m, data)) {
      const auto& [owner, name] = keys.at(m[1]);
      if (where == in_node && owner == "node")
        g.attributes.back()[name] = xml_text(m[2]);
      else if (where == in_edge && owner == "edge" && name == "label")
        g.edges.back().label = xml_text(m[2]);
      else
        throw std::runtime_error("data outside its element: " + line);
    } else if (line.find("</node>") != std::string::npos || line.find("</edge>") != std::string::npos) {
      where = none;
    }
  }
  return g;
}

}  // namespace sense::test
