// The Python module `sense._sense` (docs/python.md): the pipeline stages of
// sense/pipeline.hpp, verify, and controllers as objects with batched queries.
// Every engine call runs with the GIL released, one at a time (BuDDy has one
// node table per process); sense::Error becomes the sense.Error of its category.
#include "controller_view.hpp"

#include <sense/artifact_files.hpp>
#include <sense/context.hpp>
#include <sense/count.hpp>
#include <sense/delay_bounds.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/ncs_state.hpp>
#include <sense/pipeline.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>
#include <sense/verification.hpp>

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <mutex>

namespace py = pybind11;

namespace sense::python {
namespace {

std::mutex engine_mutex;  // BuDDy is not thread-safe

// Runs f with the GIL released and the engine to itself.
template <class F>
auto engine_call(F&& f) {
  py::gil_scoped_release release;
  const std::lock_guard<std::mutex> lock(engine_mutex);
  return f();
}

PluginSearch search_of(const std::vector<std::string>& plugin_path) {
  PluginSearch s;
  for (const std::string& p : plugin_path) s.paths.emplace_back(p);
  return s;
}

// Rule and spec options as the CLI passes them (text, parsed by the engine against the plugin's
// declared types): True -> "true", 3 -> "3".
std::map<std::string, OptionValue> options_of(const py::dict& given) {
  std::map<std::string, OptionValue> out;
  for (const auto& [k, v] : given) {
    const std::string key = py::str(k);
    if (py::isinstance<py::bool_>(v))
      out[key] = std::string(v.cast<bool>() ? "true" : "false");
    else
      out[key] = std::string(py::str(v));
  }
  return out;
}

py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

std::pair<int, int> delay_range(const py::object& v, const char* what) {
  if (py::isinstance<py::int_>(v)) {
    const int n = v.cast<int>();
    return {n, n};
  }
  if (py::isinstance<py::tuple>(v) || py::isinstance<py::list>(v)) {
    const auto p = v.cast<std::vector<int>>();
    if (p.size() != 2) throw Error(fmt::format("{}: a delay N or a range (MIN, MAX)", what), ErrorCategory::usage);
    return {p[0], p[1]};
  }
  return parse_delay_range(std::string(py::str(v)), what);
}

py::dict verify_file(const std::string& controller_file, const std::optional<std::string>& ncs_file) {
  return engine_call([&] {
    const ControllerFile cf = read_controller(controller_file);
    std::optional<std::string> named = ncs_file;
    if (!named) named = recorded_file(cf.controller.provenance, "ncs_file", controller_file);
    if (!named)
      throw Error("give the NCS model: the controller does not name the file it was synthesized from",
                  ErrorCategory::usage);
    const NcsFile nf = read_ncs(*named);
    const Controller c = rebase(cf.controller, nf.model.layout);
    const VerificationReport r = verify_controller(c, nf.model);
    const NcsStateCodec codec(nf.model.layout, nf.model);
    nlohmann::json path = nlohmann::json::array();
    for (const ClosedLoopStep& s : r.path) {
      nlohmann::json step = {{"state", codec.to_json(s.state)}, {"mode", s.mode}};
      if (s.action) step["action"] = c.layout->slot(c.input).grid.values_of(*s.action);
      path.push_back(step);
    }
    nlohmann::json j = {{"passed", r.passed},
                        {"property", r.property},
                        {"spec", c.spec},
                        {"model", *named},
                        {"failure", r.failure},
                        {"reachable", count_to_json<nlohmann::json>(r.reachable)},
                        {"history_left_out", r.history},
                        {"iterations", r.iterations},
                        {"seconds", r.seconds},
                        {"counterexample", path},
                        {"cycle_start", r.cycle_start ? nlohmann::json(*r.cycle_start) : nlohmann::json()}};
    py::gil_scoped_acquire hold;
    return py::dict(to_python(j));
  });
}

// A (rows, columns) float64 view of states given as one row or a batch.
py::array_t<double, py::array::c_style | py::array::forcecast> state_rows(const ControllerView& v, py::handle states,
                                                                          bool& single) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(states);
  if (!a) throw Error("states: expected numbers (a sequence or a numpy array)", ErrorCategory::usage);
  single = a.ndim() == 1;
  if (single) a = a.reshape({py::ssize_t{1}, a.shape(0)});
  if (a.ndim() != 2 || static_cast<std::size_t>(a.shape(1)) != v.columns()) {
    std::string names;
    for (const std::string& n : v.column_names()) names += (names.empty() ? "" : ", ") + n;
    throw Error(fmt::format("states: expected rows of {} values ({}), got shape {}", v.columns(), names,
                            a.ndim() == 2 ? fmt::format("({}, {})", a.shape(0), a.shape(1)) : "of other rank"),
                ErrorCategory::usage);
  }
  return a;
}

}  // namespace
}  // namespace sense::python

PYBIND11_MODULE(_sense, m) {
  using namespace sense;
  using namespace sense::python;
  m.doc() = "sense: controller synthesis for networked control systems (the engine's Python binding)";

  // Errors: sense.Error and one subclass per category, as the CLI's exit codes distinguish them.
  static py::exception<Error> error(m, "Error");
  static py::exception<Error> input_error(m, "InputError", error.ptr());
  static py::exception<Error> usage_error(m, "UsageError", error.ptr());
  static py::exception<Error> resource_error(m, "ResourceError", error.ptr());
  static py::exception<Error> internal_error(m, "InternalError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      switch (e.category()) {
        case ErrorCategory::input: input_error(e.what()); break;
        case ErrorCategory::usage: usage_error(e.what()); break;
        case ErrorCategory::resource: resource_error(e.what()); break;
        case ErrorCategory::internal: internal_error(e.what()); break;
      }
    }
  });

  m.def(
      "set_verbosity",
      [](const std::string& level) {
        if (level == "quiet")
          log::set_level(log::Level::quiet);
        else if (level == "normal")
          log::set_level(log::Level::normal);
        else if (level == "verbose")
          log::set_level(log::Level::verbose);
        else
          throw Error("verbosity: quiet, normal or verbose", ErrorCategory::usage);
      },
      py::arg("level"));

  m.def(
      "abstract",
      [](const std::string& problem_file, const std::string& output, unsigned threads,
         const std::vector<std::string>& plugin_path) {
        auto j = engine_call([&] {
          const Problem problem = load_problem(problem_file);
          for (const std::string& w : problem.warnings) log::warning(w);
          const PluginRegistry registry(search_of(plugin_path));
          check_pipeline(problem, registry);
          AbstractStage stage{problem, output, {}};
          stage.options.threads = threads;
          return run_abstract(stage, registry);
        });
        return to_python(j);
      },
      py::arg("problem"), py::arg("output"), py::kw_only(), py::arg("threads") = 0,
      py::arg("plugin_path") = std::vector<std::string>{});

  m.def(
      "expand",
      [](const std::string& plant_file, const std::string& output, const std::string& rule, const py::object& sc,
         const py::object& ca, const py::dict& options, const std::optional<std::vector<double>>& initial_input,
         const std::optional<std::vector<double>>& initial_state, const std::vector<std::string>& plugin_path) {
        ExpandStage stage;
        stage.plant_file = plant_file;
        stage.rule = rule;
        stage.delays = checked_delay_bounds(delay_range(sc, "sc"), delay_range(ca, "ca"), "sc/ca");
        stage.rule_options = options_of(options);
        stage.initial_input = initial_input;
        stage.initial_state = initial_state;
        stage.output = output;
        auto j = engine_call([&] {
          const PluginRegistry registry(search_of(plugin_path));
          return run_expand(stage, registry);
        });
        return to_python(j);
      },
      py::arg("plant"), py::arg("output"), py::kw_only(), py::arg("rule"), py::arg("sc"), py::arg("ca"),
      py::arg("options") = py::dict(), py::arg("initial_input") = std::nullopt, py::arg("initial_state") = std::nullopt,
      py::arg("plugin_path") = std::vector<std::string>{});

  m.def(
      "synthesize",
      [](const std::string& ncs_file, const std::string& output, const std::string& spec,
         const std::vector<std::string>& targets, const std::vector<std::string>& avoid,
         const std::optional<std::string>& safe, const py::dict& options,
         const std::optional<std::vector<double>>& initial_state, const std::vector<std::string>& plugin_path) {
        SynthesizeStage stage;
        stage.ncs_file = ncs_file;
        stage.spec = spec;
        stage.targets = targets;
        stage.avoid = avoid;
        stage.safe = safe;
        stage.spec_options = options_of(options);
        stage.initial_state = initial_state;
        stage.output = output;
        auto j = engine_call([&] {
          const PluginRegistry registry(search_of(plugin_path));
          return run_synthesize(stage, registry);
        });
        return to_python(j);
      },
      py::arg("ncs"), py::arg("output"), py::kw_only(), py::arg("spec"),
      py::arg("targets") = std::vector<std::string>{}, py::arg("avoid") = std::vector<std::string>{},
      py::arg("safe") = std::nullopt, py::arg("options") = py::dict(), py::arg("initial_state") = std::nullopt,
      py::arg("plugin_path") = std::vector<std::string>{});

  m.def(
      "problem_pipeline",
      [](const std::string& problem_file) {
        const Problem problem = engine_call([&] { return load_problem(problem_file); });
        const PipelineSpec& p = problem.pipeline;
        auto text_options = [](const std::map<std::string, OptionValue>& o) {
          py::dict d;
          for (const auto& [k, v] : o) d[py::str(k)] = to_string(v);
          return d;
        };
        py::dict out;
        out["name"] = problem.name;
        out["rule"] = p.rule;
        out["rule_options"] = text_options(p.rule_options);
        if (p.delays)
          out["delays"] = py::make_tuple(py::make_tuple(p.delays->sc_min, p.delays->sc_max),
                                         py::make_tuple(p.delays->ca_min, p.delays->ca_max));
        else
          out["delays"] = py::none();
        out["initial_state"] = p.initial_state;
        out["initial_input"] = p.initial_input;
        out["spec"] = p.spec;
        out["targets"] = p.targets;
        out["avoid"] = p.avoid;
        out["safe"] = p.safe;
        out["spec_options"] = text_options(p.spec_options);
        out["warnings"] = problem.warnings;
        return out;
      },
      py::arg("problem"));

  m.def("verify", &verify_file, py::arg("controller"), py::arg("ncs") = std::nullopt);

  py::class_<ControllerView>(m, "Controller")
      .def(py::init([](const std::string& path) {
             return engine_call([&] { return std::make_unique<ControllerView>(path); });
           }),
           py::arg("path"))
      .def_property_readonly("path", &ControllerView::path)
      .def_property_readonly("spec", [](const ControllerView& v) { return v.controller().spec; })
      .def_property_readonly("rule", [](const ControllerView& v) { return v.controller().ncs.rule; })
      .def_property_readonly("delays",
                             [](const ControllerView& v) {
                               const DelayBounds& d = v.controller().ncs.delays;
                               return py::make_tuple(py::make_tuple(d.sc_min, d.sc_max),
                                                     py::make_tuple(d.ca_min, d.ca_max));
                             })
      .def_property_readonly("modes", [](const ControllerView& v) { return v.controller().modes.size(); })
      .def_property_readonly("targets",
                             [](const ControllerView& v) {
                               std::vector<std::string> out;
                               for (const auto& t : v.controller().acceptance.targets) out.push_back(t.first);
                               return out;
                             })
      .def_property_readonly("slots",
                             [](const ControllerView& v) {
                               std::vector<std::string> out;
                               for (const WrittenSlot& w : v.written()) out.push_back(w.name);
                               return out;
                             })
      .def_property_readonly("columns", &ControllerView::column_names)
      .def_property_readonly("domain_size",
                             [](const ControllerView& v) {
                               const Count n = engine_call([&] { return v.controller().domain_size(); });
                               return py::int_(py::str(n.str()));
                             })
      .def_property_readonly("provenance", [](const ControllerView& v) { return to_python(v.controller().provenance); })
      .def_property_readonly("inputs",
                             [](const ControllerView& v) {
                               const std::size_t n = v.action_count();
                               const std::size_t dim = v.action_values(0).size();
                               py::array_t<double> out({n, dim});
                               auto w = out.mutable_unchecked<2>();
                               for (std::size_t i = 0; i < n; ++i) {
                                 const auto values = v.action_values(i);
                                 for (std::size_t k = 0; k < dim; ++k) w(i, k) = values[k];
                               }
                               return out;
                             })
      .def(
          "query",
          [](const ControllerView& v, py::handle states, std::size_t mode) {
            bool single = false;
            const auto rows = state_rows(v, states, single);
            const auto n = static_cast<std::size_t>(rows.shape(0));
            py::array_t<bool> in_domain(n);
            py::array_t<bool> admissible({n, v.action_count()});
            const double* data = rows.data();
            auto* dom = reinterpret_cast<std::uint8_t*>(in_domain.mutable_data());
            auto* adm = reinterpret_cast<std::uint8_t*>(admissible.mutable_data());
            {
              py::gil_scoped_release release;
              v.query(data, n, mode, dom, adm);  // reads flat copies only: no engine lock
            }
            return py::make_tuple(in_domain, admissible);
          },
          py::arg("states"), py::arg("mode") = 0)
      .def(
          "coverage",
          [](const ControllerView& v, std::size_t ax, std::size_t ay, std::optional<std::size_t> mode) {
            const CoverageGrid g = engine_call([&] { return v.coverage(ax, ay, mode); });
            auto grid = [&](const std::vector<std::uint8_t>& cells) {
              py::array_t<bool> a({g.height, g.width});
              std::copy(cells.begin(), cells.end(), reinterpret_cast<std::uint8_t*>(a.mutable_data()));
              return a;
            };
            py::dict targets;
            for (const auto& [name, cells] : g.targets) targets[py::str(name)] = grid(cells);
            py::dict out;
            out["winning"] = grid(g.winning);
            out["obstacles"] = grid(g.obstacles);
            out["targets"] = targets;
            out["x"] = py::array_t<double>(g.x.size(), g.x.data());
            out["y"] = py::array_t<double>(g.y.size(), g.y.data());
            out["basis"] = g.from_initial ? "initial" : "projection";
            return out;
          },
          py::arg("ax") = 0, py::arg("ay") = 1, py::arg("mode") = std::nullopt);
}
