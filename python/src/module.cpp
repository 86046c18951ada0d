// The Python module `sense._sense` (docs/python.md): the pipeline stages of
// sense/pipeline.hpp, verify, and controllers as objects with batched queries.
// Every engine call runs with the GIL released, one at a time (BuDDy has one
// node table per process); sense::Error becomes the sense.Error of its category.
#include <sense/archive.hpp>
#include <sense/artifact_files.hpp>
#include <sense/automaton_product.hpp>
#include <sense/context.hpp>
#include <sense/controller_queries.hpp>
#include <sense/count.hpp>
#include <sense/delay_bounds.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/ncs_state.hpp>
#include <sense/pipeline.hpp>
#include <sense/plant_shards.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>
#include <sense/simulate_stage.hpp>
#include <sense/verification.hpp>

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <limits>
#include <mutex>
#include <optional>

namespace py = pybind11;

namespace sense::python {
namespace {

using sense::ControllerQueries;
using sense::CoverageGrid;
using sense::WrittenSlot;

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
    const ControlledModel cm = controlled_model(cf.controller, nf.model, Context::get());
    const Controller& c = cm.controller;
    const VerificationReport r = verify_controller(c, cm.model);
    const NcsStateCodec codec(cm.model.layout, cm.model);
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

// A run as numpy arrays, one row per step (NaN where a step has no value: no measurement yet, no
// action at the last step, a lost packet).
py::dict run_arrays(const SimulationRun& run, const Controller& c, const std::vector<std::string>& targets) {
  const std::size_t n = run.steps.size();
  const std::size_t dims = c.layout->slot(c.ncs.plant_state).grid.dimension();
  const Grid& ugrid = c.layout->slot(c.input).grid;
  const std::size_t m = ugrid.dimension();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  py::array_t<double> time(n), state({n, dims}), measurement({n, dims}), measured_at(n), action({n, m}),
      applied({n, m}), sensor_delay(n), actuator_delay(n);
  py::array_t<std::int64_t> mode(n), consistent(n);
  auto t = time.mutable_unchecked<1>();
  auto x = state.mutable_unchecked<2>();
  auto y = measurement.mutable_unchecked<2>();
  auto at = measured_at.mutable_unchecked<1>();
  auto a = action.mutable_unchecked<2>();
  auto u = applied.mutable_unchecked<2>();
  auto sd = sensor_delay.mutable_unchecked<1>();
  auto ad = actuator_delay.mutable_unchecked<1>();
  auto k = mode.mutable_unchecked<1>();
  auto cs = consistent.mutable_unchecked<1>();
  for (std::size_t i = 0; i < n; ++i) {
    const SimulationStep& s = run.steps[i];
    t(i) = s.time;
    for (std::size_t d = 0; d < dims; ++d) {
      x(i, d) = s.state.at(d);
      y(i, d) = s.measurement.empty() ? nan : s.measurement[d];
    }
    at(i) = s.measurement_step ? static_cast<double>(*s.measurement_step) : nan;
    const std::vector<double> av = s.action ? ugrid.values_of(*s.action) : std::vector<double>{};
    for (std::size_t d = 0; d < m; ++d) {
      a(i, d) = av.empty() ? nan : av[d];
      u(i, d) = s.applied.empty() ? nan : s.applied[d];
    }
    sd(i) = s.sensor_delay.value_or(nan);
    ad(i) = s.actuator_delay.value_or(nan);
    k(i) = static_cast<std::int64_t>(s.mode);
    cs(i) = static_cast<std::int64_t>(s.consistent_states);
  }
  py::dict visits;
  for (std::size_t i = 0; i < targets.size() && i < run.visits.size(); ++i) visits[py::str(targets[i])] = run.visits[i];
  py::dict out;
  out["length"] = run.length;
  out["time"] = time;
  out["state"] = state;
  out["measurement"] = measurement;
  out["measured_at"] = measured_at;
  out["mode"] = mode;
  out["action"] = action;
  out["applied"] = applied;
  out["sensor_delay"] = sensor_delay;
  out["actuator_delay"] = actuator_delay;
  out["consistent_states"] = consistent;
  out["visits"] = visits;
  out["violation"] = run.violation
      ? py::object(py::dict(py::arg("step") = run.violation->step, py::arg("what") = run.violation->what))
      : py::object(py::none());
  out["min_obstacle_distance"] = run.min_obstacle_distance;
  out["mismatches"] = run.mismatches;
  out["lost_sensor"] = run.lost_sensor;
  out["lost_actuator"] = run.lost_actuator;
  return out;
}

// A (rows, columns) float64 view of states given as one row or a batch.
py::array_t<double, py::array::c_style | py::array::forcecast> state_rows(const ControllerQueries& v, py::handle states,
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

// A remote controller stepped from Python: its closed loop's files, and its session.
struct RemoteBinding {
  std::unique_ptr<PreparedLoop> prepared;
  std::unique_ptr<RemoteSession> session;
};

// The grids of a layout's slots: per slot, its axes as (first, last, eta, points).
py::dict grids_of(const Layout& layout, const std::vector<std::size_t>& slots) {
  py::dict out;
  for (std::size_t slot : slots) {
    py::list axes;
    for (const Axis& a : layout.slot(slot).grid.axes())
      axes.append(py::dict(py::arg("first") = a.first, py::arg("last") = a.last(), py::arg("eta") = a.eta,
                           py::arg("points") = a.points));
    out[py::str(layout.slot(slot).name)] = axes;
  }
  return out;
}

// An NCS model file: its slots, grids, sets and size, and its successors state by state (explore).
struct ModelView {
  std::string path;
  NcsFile file;
  std::unique_ptr<NcsStateCodec> codec;
};

// A packet as Python gives it: (taken_at, state) or (taken_at, state, applied_before).
ReceivedMeasurement packet_of(const py::handle& h) {
  const auto t = h.cast<py::tuple>();
  if (t.size() != 2 && t.size() != 3)
    throw Error("a packet is (taken_at, state) or (taken_at, state, applied_before)", ErrorCategory::usage);
  ReceivedMeasurement m;
  const auto at = t[0].cast<std::int64_t>();
  if (at < 0) throw Error("a packet's time stamp is a step (0, 1, ...)", ErrorCategory::usage);
  m.taken_at = static_cast<std::size_t>(at);
  m.state = t[1].cast<std::vector<double>>();
  if (t.size() == 3 && !t[2].is_none()) m.applied_before = t[2].cast<std::vector<double>>();
  return m;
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

  // The engine's progress (log.hpp) as a Python callback(stage, done, total); None: none.
  m.def(
      "set_progress",
      [](const py::object& callback) {
        if (callback.is_none()) {
          log::set_progress_observer(nullptr);
          return;
        }
        // The engine may call it from its worker threads. Dropped with the GIL, or without a
        // decrement once the interpreter is gone (the engine's static outlives it).
        auto held = std::shared_ptr<py::object>(new py::object(callback), [](py::object* o) {
          if (Py_IsInitialized()) {
            py::gil_scoped_acquire gil;
            delete o;
          } else {
            o->release();
            delete o;
          }
        });
        // An exception of the callback cannot cross the engine (it may run on a worker thread, or
        // in a destructor): it is reported as unraisable, as Python does for callbacks from C,
        // and the callback is not called again; the work goes on.
        auto failed = std::make_shared<std::atomic<bool>>(false);
        log::set_progress_observer([held, failed](std::string_view stage, std::uint64_t done, std::uint64_t total) {
          if (*failed) return;
          py::gil_scoped_acquire gil;
          try {
            (*held)(std::string(stage), done, total);
          } catch (py::error_already_set& e) {
            *failed = true;
            e.discard_as_unraisable("sense progress callback");
          }
        });
      },
      py::arg("callback"));

  m.def(
      "abstract",
      [](const std::string& problem_file, const std::string& output, unsigned threads,
         const std::optional<std::pair<unsigned, unsigned>>& shard, const std::vector<std::string>& plugin_path) {
        auto j = engine_call([&] {
          const Problem problem = load_problem(problem_file);
          for (const std::string& w : problem.warnings) log::warning(w);
          const PluginRegistry registry(search_of(plugin_path));
          check_pipeline(problem, registry);
          AbstractStage stage{problem, output, {}};
          stage.options.threads = threads;
          if (shard) stage.options.shard = AbstractionShard{shard->first, shard->second};  // checked by the engine
          return run_abstract(stage, registry);
        });
        return to_python(j);
      },
      py::arg("problem"), py::arg("output"), py::kw_only(), py::arg("threads") = 0, py::arg("shard") = py::none(),
      py::arg("plugin_path") = std::vector<std::string>{});

  m.def(
      "merge",
      [](const std::vector<std::string>& shards, const std::string& output) {
        auto j = engine_call([&] {
          const Archive merged = merge_plant_shards(shards, Context::get());
          write_archive(output, merged);
          nlohmann::json summary = merged.metadata.extra.at("abstraction");
          summary["file"] = output;
          summary["problem"] = merged.metadata.extra.value("problem", "");
          return summary;
        });
        return to_python(j);
      },
      py::arg("shards"), py::arg("output"));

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
         const std::optional<std::vector<double>>& initial_state, const std::vector<std::string>& plugin_path,
         const std::string& engine, const std::string& formula, const std::string& hoa) {
        SynthesizeStage stage;
        stage.ncs_file = ncs_file;
        stage.spec = spec;
        stage.formula = formula;
        stage.hoa_file = hoa;
        stage.targets = targets;
        stage.avoid = avoid;
        stage.safe = safe;
        stage.spec_options = options_of(options);
        stage.initial_state = initial_state;
        stage.output = output;
        auto j = engine_call([&] {
          stage.engine = parse_game_engine(engine);
          const PluginRegistry registry(search_of(plugin_path));
          return run_synthesize(stage, registry);
        });
        return to_python(j);
      },
      py::arg("ncs"), py::arg("output"), py::kw_only(), py::arg("spec"),
      py::arg("targets") = std::vector<std::string>{}, py::arg("avoid") = std::vector<std::string>{},
      py::arg("safe") = std::nullopt, py::arg("options") = py::dict(), py::arg("initial_state") = std::nullopt,
      py::arg("plugin_path") = std::vector<std::string>{}, py::arg("engine") = std::string("auto"),
      py::arg("formula") = std::string(), py::arg("hoa") = std::string());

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

  m.def(
      "simulate",
      [](const std::string& controller, std::size_t runs, std::uint64_t seed,
         const std::optional<std::vector<double>>& initial, std::optional<std::size_t> steps,
         std::optional<std::size_t> until_visits, const std::string& delays, const std::optional<std::string>& trace,
         const std::vector<double>& dropouts, const py::object& loss_bound, const std::string& policy,
         std::optional<int> substeps, const std::optional<std::string>& disturbance,
         const std::optional<std::vector<double>>& disturbance_bound, const std::optional<std::string>& model,
         const std::optional<std::string>& problem, const std::optional<std::string>& plant, bool force,
         std::size_t keep, const py::object& progress, const std::vector<std::string>& plugin_path) {
        SimulateStage stage;
        stage.controller_file = controller;
        stage.model_file = model;
        stage.problem_file = problem;
        stage.plant_file = plant;
        stage.initial = initial;
        stage.steps = steps;
        stage.until_visits = until_visits;
        stage.runs = runs;
        stage.seed = seed;
        stage.delays = delays;
        stage.trace_file = trace;
        if (dropouts.empty() || dropouts.size() > 2)
          throw Error("dropouts: one probability, or two (sensor, actuator)", ErrorCategory::usage);
        stage.sensor_dropout = dropouts.front();
        stage.actuator_dropout = dropouts.back();
        if (py::isinstance<py::str>(loss_bound)) {
          if (loss_bound.cast<std::string>() != "none")
            throw Error("loss_bound: (sensor, actuator) or \"none\"", ErrorCategory::usage);
          stage.loss_bound = std::make_pair(-1, -1);
        } else if (!loss_bound.is_none()) {
          const auto v = loss_bound.cast<std::vector<int>>();
          if (v.size() != 2 || v[0] < 0 || v[1] < 0)
            throw Error("loss_bound: (sensor, actuator), each at least 0, or \"none\"", ErrorCategory::usage);
          stage.loss_bound = std::make_pair(v[0], v[1]);
        }
        stage.policy = policy;
        stage.substeps = substeps;
        stage.disturbance = disturbance;
        stage.disturbance_bound = disturbance_bound;
        stage.force = force;
        stage.kept_runs = keep;
        if (!progress.is_none()) {
          stage.after_run = [&progress, runs](std::size_t done) {
            py::gil_scoped_acquire hold;
            progress(done, runs);
          };
        }
        auto batch = engine_call([&] {
          const PluginRegistry registry(search_of(plugin_path));
          return run_simulate(stage, registry);
        });
        py::dict out = to_python(batch.summary);
        py::list list;
        for (const SimulationRun& r : batch.runs) list.append(run_arrays(r, batch.controller, batch.target_names));
        out["runs"] = list;
        return out;
      },
      py::arg("controller"), py::kw_only(), py::arg("runs") = 1, py::arg("seed") = 1, py::arg("initial") = std::nullopt,
      py::arg("steps") = std::nullopt, py::arg("until_visits") = std::nullopt, py::arg("delays") = "uniform",
      py::arg("trace") = std::nullopt, py::arg("dropouts") = std::vector<double>{0.0},
      py::arg("loss_bound") = py::none(), py::arg("policy") = "random", py::arg("substeps") = std::nullopt,
      py::arg("disturbance") = std::nullopt, py::arg("disturbance_bound") = std::nullopt,
      py::arg("model") = std::nullopt, py::arg("problem") = std::nullopt, py::arg("plant") = std::nullopt,
      py::arg("force") = false, py::arg("keep") = 20, py::arg("progress") = py::none(),
      py::arg("plugin_path") = std::vector<std::string>{});

  m.def(
      "kind_of",
      [](const std::string& path) {
        return std::string(to_string(engine_call([&] { return read_archive(path, Context::get()).metadata.kind; })));
      },
      py::arg("path"));

  py::class_<ModelView>(m, "Model")
      .def(py::init([](const std::string& path) {
             auto v = std::make_unique<ModelView>();
             v->path = path;
             engine_call([&] {
               v->file = read_ncs(path);
               v->codec = std::make_unique<NcsStateCodec>(v->file.model.layout, v->file.model);
               return 0;
             });
             return v;
           }),
           py::arg("path"))
      .def_property_readonly("path", [](const ModelView& v) { return v.path; })
      .def_property_readonly("rule", [](const ModelView& v) { return v.file.model.rule; })
      .def_property_readonly("delays",
                             [](const ModelView& v) {
                               const DelayBounds& d = v.file.model.delays;
                               return py::make_tuple(py::make_tuple(d.sc_min, d.sc_max),
                                                     py::make_tuple(d.ca_min, d.ca_max));
                             })
      .def_property_readonly("slots", [](const ModelView& v) { return v.codec->written_slots(); })
      .def_property_readonly("grids",
                             [](const ModelView& v) {
                               std::vector<std::size_t> slots = v.file.model.state;
                               slots.push_back(v.file.model.input);
                               return grids_of(*v.file.model.layout, slots);
                             })
      .def_property_readonly("sets",
                             [](const ModelView& v) {
                               std::vector<std::string> out;
                               for (const Payload& p : v.file.archive.payloads)
                                 if (p.name.rfind("set:", 0) == 0) out.push_back(p.name.substr(4));
                               return out;
                             })
      .def_property_readonly("states",
                             [](const ModelView& v) {
                               const Count n = engine_call([&] {
                                 const NcsModel& m = v.file.model;
                                 return Set(m.layout, m.state_space(), m.valid()).count();
                               });
                               return py::int_(py::str(n.str()));
                             })
      .def(
          "successors",
          [](const ModelView& v, const std::string& state, const std::vector<double>& action) {
            return engine_call([&] {
              const NcsModel& m = v.file.model;
              const Element s0 = v.codec->parse(state);
              const Grid& ug = m.layout->slot(m.input).grid;
              const auto a = ug.indices_of(action);
              if (!a) throw Error("action: not a point of the input grid", ErrorCategory::usage);
              const Space space = m.state_space();
              bdd f = Set::point(m.layout, space, s0).function() & m.layout->point({m.input, Copy::current}, *a);
              for (const bdd& part : m.valid_parts) f &= part;
              if (f == bddfalse) throw Error(fmt::format("state {} is not a state of the model", state));
              f &= m.step & m.shift_constraint();
              std::vector<std::pair<SlotRef, SlotRef>> back;
              Space pair = space;
              for (const SlotRef& r : space) back.push_back({{r.slot, Copy::next}, r});
              pair.push_back({m.input, Copy::current});
              const bdd next = m.layout->renaming(back).apply(bdd_exist(f, m.layout->cube(pair)));
              std::vector<std::string> out;
              for (const Element& e : Set(m.layout, space, next).elements()) out.push_back(v.codec->text(e));
              return out;
            });
          },
          py::arg("state"), py::arg("action"));

  py::class_<RemoteBinding>(m, "RemoteController")
      .def(py::init([](const std::string& controller, const std::optional<std::vector<double>>& initial,
                       const std::string& policy, std::uint64_t seed, const std::optional<std::string>& model,
                       const std::optional<std::string>& problem, const std::vector<std::string>& plugin_path) {
             SimulateStage stage;
             stage.controller_file = controller;
             stage.initial = initial;
             stage.model_file = model;
             stage.problem_file = problem;
             auto r = std::make_unique<RemoteBinding>();
             engine_call([&] {
               const DeterminizationPolicy p = determinization_policy_from(policy);
               const PluginRegistry registry(search_of(plugin_path));
               r->prepared = prepare_closed_loop(stage, registry);
               r->session = std::make_unique<RemoteSession>(*r->prepared->loop, r->prepared->initial, p, seed);
               return 0;
             });
             return r;
           }),
           py::arg("controller"), py::kw_only(), py::arg("initial") = std::nullopt, py::arg("policy") = "first",
           py::arg("seed") = 0, py::arg("model") = std::nullopt, py::arg("problem") = std::nullopt,
           py::arg("plugin_path") = std::vector<std::string>{})
      .def_property_readonly("steps", [](const RemoteBinding& r) { return r.session->steps(); })
      .def_property_readonly("initial", [](const RemoteBinding& r) { return r.prepared->initial; })
      .def_property_readonly("input_dimension",
                             [](const RemoteBinding& r) {
                               const Controller& c = r.prepared->controller;
                               return c.layout->slot(c.input).grid.dimension();
                             })
      .def(
          "step",
          [](RemoteBinding& r, const py::iterable& packets) {
            std::vector<ReceivedMeasurement> arrived;
            for (const py::handle& h : packets) arrived.push_back(packet_of(h));
            const RemoteDecision d = engine_call([&] { return r.session->step(arrived); });
            const Grid& ugrid = r.prepared->controller.layout->slot(r.prepared->controller.input).grid;
            py::dict out;
            out["action"] = d.action ? py::object(py::cast(ugrid.values_of(*d.action))) : py::object(py::none());
            std::vector<std::vector<double>> admissible;
            for (const Element& a : d.admissible) admissible.push_back(ugrid.values_of(a));
            out["admissible"] = admissible;
            out["mode"] = d.mode;
            out["consistent_states"] = d.consistent_states;
            out["contradicted"] = d.contradicted;
            out["why"] = d.why;
            return out;
          },
          py::arg("packets"));

  m.def("verify", &verify_file, py::arg("controller"), py::arg("ncs") = std::nullopt);

  py::class_<ControllerQueries>(m, "Controller")
      .def(py::init([](const std::string& path) {
             return engine_call([&] { return std::make_unique<ControllerQueries>(path); });
           }),
           py::arg("path"))
      .def_property_readonly("path", &ControllerQueries::path)
      .def_property_readonly("spec", [](const ControllerQueries& v) { return v.controller().spec; })
      .def_property_readonly("rule", [](const ControllerQueries& v) { return v.controller().ncs.rule; })
      .def_property_readonly("delays",
                             [](const ControllerQueries& v) {
                               const DelayBounds& d = v.controller().ncs.delays;
                               return py::make_tuple(py::make_tuple(d.sc_min, d.sc_max),
                                                     py::make_tuple(d.ca_min, d.ca_max));
                             })
      .def_property_readonly("modes", [](const ControllerQueries& v) { return v.controller().modes.size(); })
      .def_property_readonly("targets",
                             [](const ControllerQueries& v) {
                               std::vector<std::string> out;
                               for (const auto& t : v.controller().acceptance.targets) out.push_back(t.first);
                               return out;
                             })
      .def_property_readonly("slots",
                             [](const ControllerQueries& v) {
                               std::vector<std::string> out;
                               for (const WrittenSlot& w : v.written()) out.push_back(w.name);
                               return out;
                             })
      .def_property_readonly("columns", &ControllerQueries::column_names)
      .def_property_readonly("grids",
                             [](const ControllerQueries& v) {
                               std::vector<std::size_t> slots;
                               for (const WrittenSlot& w : v.written()) slots.push_back(w.slot);
                               slots.push_back(v.controller().input);
                               return grids_of(*v.controller().layout, slots);
                             })
      .def_property_readonly("sets",
                             [](const ControllerQueries& v) {
                               std::vector<std::string> out;
                               for (const auto& [name, set] : v.controller().sets) out.push_back(name);
                               for (const auto& [name, set] : v.controller().acceptance.pictured_targets())
                                 if (std::find(out.begin(), out.end(), name) == out.end()) out.push_back(name);
                               return out;
                             })
      .def_property_readonly("domain_size",
                             [](const ControllerQueries& v) {
                               const Count n = engine_call([&] { return v.controller().domain_size(); });
                               return py::int_(py::str(n.str()));
                             })
      .def_property_readonly("provenance",
                             [](const ControllerQueries& v) { return to_python(v.controller().provenance); })
      .def_property_readonly("inputs",
                             [](const ControllerQueries& v) {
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
          [](const ControllerQueries& v, py::handle states, std::size_t mode, bool actions) {
            bool single = false;
            const auto rows = state_rows(v, states, single);
            const auto n = static_cast<std::size_t>(rows.shape(0));
            py::array_t<bool> in_domain(n);
            // Without actions only the domain is evaluated (contains).
            py::array_t<bool> admissible(actions ? std::vector<std::size_t>{n, v.action_count()}
                                                 : std::vector<std::size_t>{0, v.action_count()});
            const double* data = rows.data();
            auto* dom = reinterpret_cast<std::uint8_t*>(in_domain.mutable_data());
            auto* adm = actions ? reinterpret_cast<std::uint8_t*>(admissible.mutable_data()) : nullptr;
            {
              py::gil_scoped_release release;
              v.query(data, n, mode, dom, adm);  // reads flat copies only: no engine lock
            }
            return py::make_tuple(in_domain, admissible);
          },
          py::arg("states"), py::arg("mode") = 0, py::arg("actions") = true)
      .def(
          "coverage",
          [](const ControllerQueries& v, std::size_t ax, std::size_t ay, std::optional<std::size_t> mode) {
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
