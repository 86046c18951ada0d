#include <sense/error.hpp>
#include <sense/hoa.hpp>
#include <sense/log.hpp>
#include <sense/ltl.hpp>
#include <sense/memory.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>
#include <sense/ncs_model.hpp>

#include "detail/bdd_walk.hpp"
#include "detail/parser_errors.hpp"
#include "detail/space_codec.hpp"
#include "detail/text_file.hpp"

#include <fmt/format.h>
#include <muParser.h>

#include <cctype>

#include <algorithm>

#include <cmath>
#include <toml++/toml.h>

#include <tuple>
#include <sstream>

namespace sense {
namespace {

// A set's `where`: one expression over the cell centre x0.., the spacing eta0.. and the
// measurement error z0.. of each axis, true where non-zero.
class CellCondition {
 public:
  CellCondition(const std::string& expr, std::size_t dims) : values_(3 * dims, 0.5) {
    for (std::size_t i = 0; i < dims; ++i) {
      parser_.DefineVar("x" + std::to_string(i), &values_[i]);
      parser_.DefineVar("eta" + std::to_string(i), &values_[dims + i]);
      parser_.DefineVar("z" + std::to_string(i), &values_[2 * dims + i]);
    }
    parser_.SetExpr(expr);
  }
  double* x() { return values_.data(); }
  double* eta() { return values_.data() + values_.size() / 3; }
  double* z() { return values_.data() + 2 * values_.size() / 3; }
  bool holds() const { return parser_.Eval() != 0; }

 private:
  std::vector<double> values_;
  mu::Parser parser_;
};

// Parses (and evaluates once) a condition; an error names the position.
void check_condition(const std::string& expr, std::size_t dims) {
  try {
    CellCondition c(expr, dims);
    (void)c.holds();
  } catch (const mu::Parser::exception_type& e) {
    throw Error(detail::parser_error_text(e, expr));
  }
}

// Reads typed values out of a TOML table, with messages that name the file and key.
class Reader {
 public:
  Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw Error(fmt::format("{}: {}: {}", file_, key, what));
  }

  double number(const toml::node& n, const std::string& key) const {
    if (const auto v = n.value<double>()) return *v;  // integers convert too
    fail(key, "expected a number");
  }

  std::vector<double> numbers(const toml::node* n, const std::string& key) const {
    if (!n) fail(key, "missing");
    const toml::array* a = n->as_array();
    if (!a) fail(key, "expected an array of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < a->size(); ++i) out.push_back(number(*a->get(i), fmt::format("{}[{}]", key, i)));
    return out;
  }

  std::string text(const toml::node* n, const std::string& key) const {
    if (!n) fail(key, "missing");
    if (const auto v = n->value<std::string>()) return *v;
    fail(key, "expected a string");
  }

  std::vector<std::string> texts(const toml::node* n, const std::string& key) const {
    if (!n) fail(key, "missing");
    const toml::array* a = n->as_array();
    if (!a) fail(key, "expected an array of strings");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < a->size(); ++i) out.push_back(text(a->get(i), fmt::format("{}[{}]", key, i)));
    return out;
  }

  Grid grid(const toml::table* t, const std::string& key) const {
    if (!t) fail(key, "missing table");
    for (const auto& [k, v] : *t) {
      const std::string name(k.str());
      if (name != "lb" && name != "ub" && name != "eta" && name != "z") {
        fail(key + "." + name, "unknown key (expected lb, ub, eta, z)");
      }
    }
    const auto lb = numbers(t->get("lb"), key + ".lb");
    const auto ub = numbers(t->get("ub"), key + ".ub");
    const auto eta = numbers(t->get("eta"), key + ".eta");
    const auto z = t->contains("z") ? numbers(t->get("z"), key + ".z") : std::vector<double>{};
    try {
      return Grid::from_bounds(lb, ub, eta, z);
    } catch (const Error& e) {
      fail(key, e.what());
    }
  }

  Box box(const toml::node* n, const std::string& key, std::size_t dims) const {
    const toml::array* a = n ? n->as_array() : nullptr;
    if (!a) fail(key, "expected a box [[lo, hi], ...]");
    if (a->size() != dims)
      fail(key, fmt::format("the box has {} intervals, the state grid {} dimensions", a->size(), dims));
    Box b;
    for (std::size_t i = 0; i < a->size(); ++i) {
      const auto iv = numbers(a->get(i), fmt::format("{}[{}]", key, i));
      if (iv.size() != 2) fail(fmt::format("{}[{}]", key, i), "an interval is [lo, hi]");
      if (iv[1] < iv[0]) fail(fmt::format("{}[{}]", key, i), fmt::format("hi {} is below lo {}", iv[1], iv[0]));
      b.intervals.emplace_back(iv[0], iv[1]);
    }
    return b;
  }

  NamedSet named_set(const toml::table& t, const std::string& key, std::string name, std::size_t dims) const {
    NamedSet s;
    s.name = std::move(name);
    for (const auto& [k, v] : t) {
      const std::string field(k.str());
      if (field != "box" && field != "boxes" && field != "mode" && field != "name" && field != "where") {
        fail(key + "." + field, "unknown key (expected box, boxes, mode, where)");
      }
    }
    if (t.contains("where")) {
      s.where = text(t.get("where"), key + ".where");
      try {
        check_condition(s.where, dims);
      } catch (const Error& e) {
        fail(key + ".where", e.what());
      }
    }
    if (t.contains("box")) s.boxes.push_back(box(t.get("box"), key + ".box", dims));
    if (const toml::array* many = t["boxes"].as_array()) {
      for (std::size_t i = 0; i < many->size(); ++i)
        s.boxes.push_back(box(many->get(i), fmt::format("{}.boxes[{}]", key, i), dims));
    } else if (t.contains("boxes")) {
      fail(key + ".boxes", "expected an array of boxes");
    }
    if (s.boxes.empty() && s.where.empty()) fail(key, "a set needs 'box', 'boxes' or 'where'");
    if (t.contains("mode")) {
      const std::string mode = text(t.get("mode"), key + ".mode");
      if (mode == "outer")
        s.mode = BoxMode::outer;
      else if (mode == "inner")
        s.mode = BoxMode::inner;
      else
        fail(key + ".mode", "expected \"outer\" or \"inner\"");
    }
    return s;
  }

  OptionValue option(const toml::node& n, const std::string& key) const {
    if (const auto v = n.as_integer()) return static_cast<std::int64_t>(v->get());
    if (const auto v = n.as_floating_point()) return v->get();
    if (const auto v = n.as_boolean()) return v->get();
    if (const auto v = n.as_string()) return v->get();
    if (n.is_array()) return numbers(&n, key);
    fail(key, "unsupported option value");
  }

 private:
  std::string file_;
};

void parse_pipeline(const toml::table& root, const Reader& r, Problem& p) {
  PipelineSpec& s = p.pipeline;
  if (const toml::node* d = root.get("delays")) {
    const std::string what = fmt::format("{}: delays", p.file.string());
    const char* expected =
        "expected [N, M] (whole sampling periods), a string \"Nmin:Nmax,Mmin:Mmax\" or "
        "{ sc = [min, max], ca = [min, max] }";
    auto whole = [&](double v) {
      if (v != std::floor(v) || std::abs(v) > 1e6) r.fail("delays", expected);
      return static_cast<int>(v);
    };
    if (d->as_array()) {
      const std::vector<double> v = r.numbers(d, "delays");
      if (v.size() != 2) r.fail("delays", expected);
      s.delays = checked_delay_bounds({whole(v[0]), whole(v[0])}, {whole(v[1]), whole(v[1])}, what);
    } else if (const toml::table* t = d->as_table()) {
      std::pair<int, int> sc, ca;
      for (const auto& [key, value] : *t) {
        const std::vector<double> v = r.numbers(&value, "delays");
        if (v.size() != 2 || (key.str() != "sc" && key.str() != "ca")) r.fail("delays", expected);
        (key.str() == "sc" ? sc : ca) = {whole(v[0]), whole(v[1])};
      }
      if (!t->contains("sc") || !t->contains("ca")) r.fail("delays", expected);
      s.delays = checked_delay_bounds(sc, ca, what);
    } else {
      s.delays = parse_delay_bounds(r.text(d, "delays"), what);
    }
  }
  if (const toml::node* rule = root.get("rule")) {
    if (const toml::table* t = rule->as_table()) {
      for (const auto& [k, v] : *t) {
        if (k.str() != "name" && k.str() != "options")
          r.fail("rule." + std::string(k.str()), "unknown key (name, options)");
      }
      s.rule = r.text(t->get("name"), "rule.name");
      if (const toml::table* o = (*t)["options"].as_table()) {
        for (const auto& [k, v] : *o)
          s.rule_options[std::string(k.str())] = r.option(v, "rule.options." + std::string(k.str()));
      }
    } else {
      s.rule = r.text(rule, "rule");
    }
  }
  if (const toml::node* init = root.get("initial")) {
    const toml::table* t = init->as_table();
    if (!t) r.fail("initial", "expected a table { state = [...], input = [...] }");
    for (const auto& [k, v] : *t) {
      if (k.str() != "state" && k.str() != "input")
        r.fail("initial." + std::string(k.str()), "unknown key (state, input)");
    }
    if (t->contains("state")) s.initial_state = r.numbers(t->get("state"), "initial.state");
    if (t->contains("input")) s.initial_input = r.numbers(t->get("input"), "initial.input");
    if (s.initial_state && s.initial_state->size() != p.states.dimension()) {
      r.fail("initial.state",
             fmt::format("has {} values, the state grid has {} dimensions", s.initial_state->size(),
                         p.states.dimension()));
    }
    if (s.initial_input && s.initial_input->size() != p.inputs.dimension()) {
      r.fail("initial.input",
             fmt::format("has {} values, the input grid has {} dimensions", s.initial_input->size(),
                         p.inputs.dimension()));
    }
  }
  if (const toml::node* spec = root.get("spec")) {
    const toml::table* t = spec->as_table();
    if (!t) r.fail("spec", "expected a table { name = \"...\", targets = [...] }");
    for (const auto& [k, v] : *t) {
      const std::string key(k.str());
      if (key != "name" && key != "targets" && key != "avoid" && key != "safe" && key != "options" && key != "ltl" &&
          key != "hoa") {
        r.fail("spec." + key, "unknown key (name, targets, avoid, safe, options, ltl, hoa)");
      }
    }
    if (t->contains("ltl") || t->contains("hoa")) {
      // An automaton specification: its propositions are the sets it names.
      if (t->contains("ltl") && t->contains("hoa")) r.fail("spec", "give ltl or hoa, not both");
      if (t->contains("targets")) r.fail("spec.targets", "an ltl or hoa specification names its sets itself");
      if (t->contains("options")) r.fail("spec.options", "an ltl or hoa specification has no options");
      const bool ltl = t->contains("ltl");
      s.spec = ltl ? ltl_specification : automaton_specification;
      if (t->contains("name") && r.text(t->get("name"), "spec.name") != s.spec)
        r.fail("spec.name", fmt::format("must be '{}' (or left out) with spec.{}", s.spec, ltl ? "ltl" : "hoa"));
      std::vector<std::string> propositions;
      if (ltl) {
        s.formula = r.text(t->get("ltl"), "spec.ltl");
        try {
          propositions = propositions_of(parse_ltl(s.formula));
        } catch (const Error& e) {
          r.fail("spec.ltl", e.what());
        }
      } else {
        s.hoa_file = r.text(t->get("hoa"), "spec.hoa");
        if (s.hoa_file.is_relative()) s.hoa_file = p.file.parent_path() / s.hoa_file;
        try {
          propositions = load_hoa(s.hoa_file).propositions();
        } catch (const Error& e) {
          r.fail("spec.hoa", e.what());
        }
      }
      for (const std::string& n : propositions) {
        if (!p.find_set(n))
          r.fail(ltl ? "spec.ltl" : "spec.hoa",
                 fmt::format("names the proposition '{}', which [sets] does not define", n));
      }
    } else {
      s.spec = r.text(t->get("name"), "spec.name");
    }
    if (t->contains("targets")) s.targets = r.texts(t->get("targets"), "spec.targets");
    if (t->contains("avoid")) s.avoid = r.texts(t->get("avoid"), "spec.avoid");
    if (t->contains("safe")) s.safe = r.text(t->get("safe"), "spec.safe");
    if (const toml::table* o = (*t)["options"].as_table()) {
      for (const auto& [k, v] : *o)
        s.spec_options[std::string(k.str())] = r.option(v, "spec.options." + std::string(k.str()));
    }
    std::vector<std::string> names = s.targets;
    names.insert(names.end(), s.avoid.begin(), s.avoid.end());
    if (s.safe) names.push_back(*s.safe);
    for (const std::string& n : names) {
      if (!p.find_set(n)) r.fail("spec", fmt::format("names the set '{}', which [sets] does not define", n));
    }
  }
}

}  // namespace

const NamedSet* Problem::find_set(std::string_view name) const {
  for (const NamedSet& s : sets) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

HostSpecification host_specification(std::string_view spec) noexcept {
  if (spec == ltl_specification) return HostSpecification::ltl;
  if (spec == automaton_specification) return HostSpecification::automaton;
  return HostSpecification::none;
}

Problem parse_problem(std::string_view text, const std::filesystem::path& name) {
  const std::string file = name.string();
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw Error(fmt::format("{}:{}:{}: {}", file, e.source().begin.line, e.source().begin.column, e.description()));
  }
  const Reader r(file);
  Problem p;
  p.file = name;
  static const char* known[] = {"name",   "description", "tau",        "nint",       "plant",  "states",
                                "inputs", "obstacles",   "sets",       "initial",    "delays", "rule",
                                "spec",   "synthesis",   "simulation", "disturbance"};
  for (const auto& [k, v] : root) {
    if (std::find(std::begin(known), std::end(known), k.str()) == std::end(known)) {
      r.fail(std::string(k.str()), "unknown key");
    }
  }
  p.name = root.contains("name") ? r.text(root.get("name"), "name") : name.stem().string();
  // The name becomes a path (`run` without -o writes out/<name>): one plain file name only.
  const bool control =
      std::any_of(p.name.begin(), p.name.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20; });
  if (p.name.empty() || p.name == "." || p.name == ".." || p.name.find_first_of("/\\") != std::string::npos ||
      control) {
    r.fail("name",
           fmt::format("'{}' is not a plain file name (no '/', no '..', not empty): it names the output "
                       "folder out/<name>",
                       p.name));
  }
  if (root.contains("description")) p.description = r.text(root.get("description"), "description");
  if (!root.contains("tau")) r.fail("tau", "missing (the sampling period)");
  p.sampling.tau = r.number(*root.get("tau"), "tau");
  if (!(p.sampling.tau > 0)) r.fail("tau", "must be positive");
  if (root.contains("nint")) {
    // value_exact: value<int64_t> converts a float too, and one beyond the range of int64 is
    // undefined behaviour inside toml++ (`nint = 2.7e27`, found by fuzz_problem).
    const auto n = root["nint"].value_exact<std::int64_t>();
    if (!n || *n < 1 || *n > 1000000) r.fail("nint", "expected a positive integer (RK4 sub-steps)");
    p.sampling.nint = static_cast<int>(*n);
  }
  p.states = r.grid(root["states"].as_table(), "states");
  p.inputs = r.grid(root["inputs"].as_table(), "inputs");
  if (const toml::node* d = root.get("disturbance")) {
    const toml::table* t = d->as_table();
    if (!t) r.fail("disturbance", "expected a table { w = [...] }");
    for (const auto& [k, v] : *t) {
      if (k.str() != "w") r.fail("disturbance." + std::string(k.str()), "unknown key (w)");
    }
    p.sampling.disturbance = r.numbers(t->get("w"), "disturbance.w");
    if (p.sampling.disturbance.size() != p.states.dimension()) {
      r.fail("disturbance.w",
             fmt::format("has {} values, the state grid has {} dimensions", p.sampling.disturbance.size(),
                         p.states.dimension()));
    }
    for (std::size_t i = 0; i < p.sampling.disturbance.size(); ++i) {
      const double w = p.sampling.disturbance[i];
      if (!std::isfinite(w) || w < 0)
        r.fail(fmt::format("disturbance.w[{}]", i), "expected a bound >= 0 (|w_i| <= bound)");
    }
  }

  const toml::table* plant = root["plant"].as_table();
  if (!plant) r.fail("plant", "missing table");
  if (plant->contains("plugin")) {
    p.plant.plugin = r.text(plant->get("plugin"), "plant.plugin");
    for (const auto& [k, v] : *plant) {
      if (k.str() != "plugin" && k.str() != "options")
        r.fail("plant." + std::string(k.str()), "unknown key for a plugin plant");
    }
    if (const toml::table* o = (*plant)["options"].as_table()) {
      for (const auto& [k, v] : *o)
        p.plant.options[std::string(k.str())] = r.option(v, "plant.options." + std::string(k.str()));
    }
  } else {
    ExpressionPlantSpec& e = p.plant.expressions;
    for (const auto& [k, v] : *plant) {
      const std::string key(k.str());
      if (key != "dynamics" && key != "map" && key != "constants" && key != "growth" && key != "radius" &&
          key != "matrix") {
        r.fail("plant." + key, "unknown key (a plant is 'plugin' with 'options', or 'dynamics' with 'growth')");
      }
    }
    if (!plant->contains("dynamics")) r.fail("plant", "needs 'plugin' or 'dynamics'");
    e.dynamics = r.texts(plant->get("dynamics"), "plant.dynamics");
    if (plant->contains("map")) {
      const auto m = (*plant)["map"].value<bool>();
      if (!m) r.fail("plant.map", "expected true or false");
      e.one_step_map = *m;
    }
    if (const toml::table* c = (*plant)["constants"].as_table()) {
      for (const auto& [k, v] : *c) {
        const std::string name(k.str());
        // A constant named like a variable would shadow it (or be shadowed) without a word.
        const bool indexed = name.size() > 1 && (name[0] == 'x' || name[0] == 'u' || name[0] == 'r') &&
            name.find_first_not_of("0123456789", 1) == std::string::npos;
        if (indexed || name == "tau")
          r.fail("plant.constants." + name, "is the name of a variable (x0.., u0.., r0.., tau); choose another");
        const bool identifier = !name.empty() && name.size() <= 64 &&
            !std::isdigit(static_cast<unsigned char>(name[0])) && std::all_of(name.begin(), name.end(), [](char c) {
              return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
            });
        if (!identifier)
          r.fail("plant.constants." + name,
                 "a constant's name is letters, digits and '_' (not first a digit), "
                 "at most 64 characters");
        e.constants[name] = r.number(v, "plant.constants." + name);
      }
    }
    if (plant->contains("growth")) e.growth = r.text(plant->get("growth"), "plant.growth");
    if (plant->contains("radius")) e.radius = r.texts(plant->get("radius"), "plant.radius");
    if (const toml::array* rows = (*plant)["matrix"].as_array()) {
      for (std::size_t i = 0; i < rows->size(); ++i)
        e.matrix.push_back(r.texts(rows->get(i), fmt::format("plant.matrix[{}]", i)));
    }
  }

  const std::size_t dims = p.states.dimension();
  if (const toml::array* obstacles = root["obstacles"].as_array()) {
    for (std::size_t i = 0; i < obstacles->size(); ++i) {
      const toml::table* t = obstacles->get(i)->as_table();
      const std::string key = fmt::format("obstacles[{}]", i);
      if (!t) r.fail(key, "expected a table");
      const std::string oname = t->contains("name") ? r.text(t->get("name"), key + ".name") : fmt::format("O{}", i + 1);
      NamedSet s = r.named_set(*t, key, oname, dims);
      if (s.mode != BoxMode::outer)
        r.fail(key + ".mode", "obstacles are removed with the cells that touch them (outer)");
      p.obstacles.push_back(std::move(s));
    }
  } else if (root.contains("obstacles")) {
    r.fail("obstacles", "expected an array of tables ([[obstacles]])");
  }
  if (const toml::table* sets = root["sets"].as_table()) {
    for (const auto& [k, v] : *sets) {
      const std::string key = "sets." + std::string(k.str());
      const toml::table* t = v.as_table();
      if (!t) r.fail(key, "expected a table");
      p.sets.push_back(r.named_set(*t, key, std::string(k.str()), dims));
    }
  }
  parse_pipeline(root, r, p);
  // Obstacles outside the domain remove nothing: worth a warning, not an error.
  for (const NamedSet& o : p.obstacles) {
    for (const Box& b : o.boxes) {
      bool touches = true;
      for (std::size_t i = 0; i < dims; ++i) {
        touches = touches &&
            p.states.cell_range(i, b.intervals[i].first, b.intervals[i].second, BoxMode::outer).has_value();
      }
      if (!touches)
        p.warnings.push_back(
            fmt::format("{}: obstacle '{}' lies outside the state grid and removes nothing", file, o.name));
    }
  }
  return p;
}

Problem load_problem(const std::filesystem::path& file) {
  return parse_problem(detail::read_bounded_text(file, 16u << 20, "a problem file"), file);
}

std::vector<bool> removed_cells(const Problem& problem) {
  const Grid& g = problem.states;
  const std::uint64_t n = g.points();
  require_memory(static_cast<double>(n) / 8, fmt::format("the state set of {} grid points", n));
  std::vector<bool> removed(n, false);
  const std::size_t d = g.dimension();
  std::vector<std::uint64_t> idx(d);
  for (const NamedSet& o : problem.obstacles) {
    for (const Box& b : o.boxes) {
      std::vector<std::uint64_t> lo(d), hi(d);
      bool empty = false;
      for (std::size_t i = 0; i < d; ++i) {
        const auto range = g.cell_range(i, b.intervals[i].first, b.intervals[i].second, BoxMode::outer);
        if (!range) {
          empty = true;
          break;
        }
        lo[i] = range->first;
        hi[i] = range->second;
      }
      if (empty) continue;
      idx = lo;
      while (true) {
        removed[g.flat(idx)] = true;
        std::size_t i = 0;
        while (i < d && idx[i] == hi[i]) {
          idx[i] = lo[i];
          ++i;
        }
        if (i == d) break;
        ++idx[i];
      }
    }
  }
  return removed;
}

namespace {

using CellRanges = std::vector<std::pair<std::vector<std::uint64_t>, std::vector<std::uint64_t>>>;

// The index ranges of the set's boxes that hold a cell (the whole grid for a set of `where` alone).
CellRanges candidate_ranges(const NamedSet& set, const Grid& g) {
  const std::size_t d = g.dimension();
  CellRanges ranges;
  if (set.boxes.empty()) {
    std::vector<std::uint64_t> hi(d);
    for (std::size_t i = 0; i < d; ++i) hi[i] = g.axis(i).points - 1;
    ranges.emplace_back(std::vector<std::uint64_t>(d, 0), hi);
  }
  for (const Box& b : set.boxes) {
    std::vector<std::uint64_t> lo(d), hi(d);
    bool empty = false;
    for (std::size_t i = 0; i < d && !empty; ++i) {
      const auto range = g.cell_range(i, b.intervals[i].first, b.intervals[i].second, set.mode);
      empty = !range;
      if (range) std::tie(lo[i], hi[i]) = *range;
    }
    if (!empty) ranges.emplace_back(lo, hi);
  }
  return ranges;
}

// Calls visit(cell, condition holds) for every cell of the ranges, odometer style, until it
// returns false; the condition sees each cell's centre, the spacing and the measurement error.
template <class Visit>
void for_each_candidate(const NamedSet& set, const Grid& g, const CellRanges& ranges, Visit&& visit) {
  const std::size_t d = g.dimension();
  CellCondition condition(set.where, d);
  for (std::size_t i = 0; i < d; ++i) {
    condition.eta()[i] = g.axis(i).eta;
    condition.z()[i] = g.axis(i).z;
  }
  for (const auto& [lo, hi] : ranges) {
    std::vector<std::uint64_t> cell = lo;
    while (true) {
      for (std::size_t i = 0; i < d; ++i) condition.x()[i] = g.axis(i).value(cell[i]);
      if (!visit(cell, condition.holds())) return;
      std::size_t i = 0;
      while (i < d && cell[i] == hi[i]) {
        cell[i] = lo[i];
        ++i;
      }
      if (i == d) break;
      ++cell[i];
    }
  }
}

// The cells of the boxes (of the grid without boxes) whose centre meets the set's condition,
// each candidate evaluated once.
Set cells_where(const NamedSet& set, const std::shared_ptr<const Layout>& layout, SlotRef ref) {
  const Grid& g = layout->slot(ref.slot).grid;
  const std::size_t d = g.dimension();
  const CellRanges ranges = candidate_ranges(set, g);
  double candidates = 0;
  for (const auto& [lo, hi] : ranges) {
    double n = 1;
    for (std::size_t i = 0; i < d; ++i) n *= static_cast<double>(hi[i] - lo[i] + 1);
    candidates += n;
  }
  require_memory(candidates * sizeof(detail::Key), fmt::format("the cells of set '{}'", set.name));
  const detail::SpaceCodec codec(*layout, {ref});
  std::vector<detail::Key> keys;
  for_each_candidate(set, g, ranges, [&](const std::vector<std::uint64_t>& cell, bool holds) {
    if (holds) {
      detail::Key k = 0;
      for (std::size_t i = 0; i < d; ++i) k |= codec.key_part(i, cell[i]);
      keys.push_back(k);
    }
    return true;
  });
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return Set(layout, {ref}, detail::build_from_sorted_keys(keys, codec.sorted_vars()));
}

}  // namespace

bool holds_a_cell(const NamedSet& set, const Grid& grid) {
  const CellRanges ranges = candidate_ranges(set, grid);
  if (set.where.empty()) return !ranges.empty();
  bool found = false;
  for_each_candidate(set, grid, ranges, [&](const std::vector<std::uint64_t>&, bool holds) {
    found = holds;
    return !found;
  });
  return found;
}

Set cells_of(const NamedSet& set, std::shared_ptr<const Layout> layout, SlotRef ref) {
  const Grid& g = layout->slot(ref.slot).grid;
  if (!set.where.empty()) return cells_where(set, layout, ref);
  Set out = Set::empty(layout, {ref});
  for (const Box& b : set.boxes) {
    std::vector<std::uint64_t> lo(g.dimension()), hi(g.dimension());
    bool empty = false;
    for (std::size_t i = 0; i < g.dimension(); ++i) {
      const auto range = g.cell_range(i, b.intervals[i].first, b.intervals[i].second, set.mode);
      if (!range) {
        empty = true;
        break;
      }
      lo[i] = range->first;
      hi[i] = range->second;
    }
    if (!empty) out = out | Set::box(layout, {ref}, lo, hi);
  }
  return out;
}

std::shared_ptr<Plant> make_plant(const Problem& problem, const PluginRegistry& registry) {
  const std::string where = problem.file.string();
  std::shared_ptr<Plant> plant;
  if (problem.plant.plugin.empty()) {
    plant = make_expression_plant(problem.plant.expressions, problem.states.dimension(), problem.inputs.dimension(),
                                  problem.sampling, where);
    plant->configure(problem.sampling, Options());
    return plant;
  }
  plant = registry.create_as<Plant>(PluginKind::plant, problem.plant.plugin);
  const Options options = Options::validate(plant->options(), problem.plant.options,
                                            fmt::format("{}: plant '{}'", where, problem.plant.plugin));
  if (plant->state_dimension() != problem.states.dimension()) {
    throw Error(fmt::format("{}: plant '{}' has {} state dimensions, but [states] has {}", where, problem.plant.plugin,
                            plant->state_dimension(), problem.states.dimension()));
  }
  if (plant->input_dimension() != problem.inputs.dimension()) {
    throw Error(fmt::format("{}: plant '{}' has {} input dimensions, but [inputs] has {}", where, problem.plant.plugin,
                            plant->input_dimension(), problem.inputs.dimension()));
  }
  try {
    plant->configure(problem.sampling, options);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: plant '{}': {}", where, problem.plant.plugin, e.what()), e.category());
  }
  return plant;
}

}  // namespace sense
