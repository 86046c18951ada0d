#include <sense/archive.hpp>
#include <sense/automaton_objective.hpp>
#include <sense/zielonka_tree.hpp>
#include <sense/automaton_product.hpp>
#include <sense/context.hpp>
#include <sense/controller.hpp>
#include <sense/error.hpp>
#include <sense/game.hpp>
#include <sense/hoa.hpp>
#include <sense/log.hpp>
#include <sense/ltl.hpp>
#include <sense/observability.hpp>
#include <sense/pipeline.hpp>
#include <sense/plant_model.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/plugin/spec.hpp>
#include <sense/progress.hpp>
#include <sense/text_values.hpp>
#include <sense/transfer.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>

namespace sense {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

std::vector<std::uint64_t> grid_indices(const Grid& grid, const std::vector<double>& values, const char* what) {
  if (values.size() != grid.dimension()) {
    throw Error(fmt::format("{} has {} values, the grid has {} dimensions", what, values.size(), grid.dimension()),
                ErrorCategory::usage);
  }
  const auto idx = grid.indices_of(values);
  if (!idx) throw Error(fmt::format("{} ({}) is not on the grid", what, fmt::join(values, ", ")));
  return *idx;
}

std::vector<double> values_of(const json& j) { return j.get<std::vector<double>>(); }

// A plant set named in the model's file ("set:NAME"), or a box "lo:hi,lo:hi,..." on x1's grid (outer cells).
std::pair<std::string, Set> resolve_set(const std::string& arg, const Archive& file, const NcsModel& m,
                                        const char* role) {
  const Space x1{{m.plant_state, Copy::current}};
  if (arg.find(':') == std::string::npos) {
    if (const Payload* p = file.find("set:" + arg)) return {arg, p->set};
    std::string names;
    for (const Payload& p : file.payloads) {
      if (p.name.rfind("set:", 0) == 0) names += (names.empty() ? "" : ", ") + p.name.substr(4);
    }
    throw Error(fmt::format("{} '{}': the model has no set of that name (it has: {}); a box is written lo:hi,lo:hi,...",
                            role, arg, names.empty() ? "none" : names));
  }
  const Grid& grid = m.layout->slot(m.plant_state).grid;
  const std::vector<std::string> parts = split(arg, ',');
  if (parts.size() != grid.dimension()) {
    throw Error(fmt::format("{} '{}' has {} intervals, the plant state has {} dimensions", role, arg, parts.size(),
                            grid.dimension()));
  }
  NamedSet named{arg, {}, BoxMode::outer, {}};
  Box box;
  for (const std::string& part : parts) {
    const std::size_t colon = part.find(':');
    if (colon == std::string::npos)
      throw Error(fmt::format("{} '{}': interval '{}' is not lo:hi", role, arg, part), ErrorCategory::usage);
    const double lo = parse_numbers(part.substr(0, colon), role).at(0);
    const double hi = parse_numbers(part.substr(colon + 1), role).at(0);
    if (lo > hi) throw Error(fmt::format("{} '{}': interval '{}' has lo > hi", role, arg, part));
    box.intervals.emplace_back(lo, hi);
  }
  named.boxes.push_back(box);
  Set cells = cells_of(named, m.layout, x1[0]);
  if (cells.is_empty())
    throw Error(fmt::format("{} '{}' lies outside the state space (it touches no cell of the grid)", role, arg));
  return {arg, cells};
}

}  // namespace

NcsModel expand_model(const PluginRegistry& registry, const PlantModel& plant, const std::string& rule_name,
                      const DelayBounds& delays, const std::optional<std::vector<std::uint64_t>>& u0,
                      const std::map<std::string, OptionValue>& rule_options) {
  const auto rule = registry.create_as<Rule>(PluginKind::rule, rule_name);
  const Options options = Options::validate(rule->options(), rule_options, fmt::format("rule '{}'", rule_name));
  ProgressStage progress("expand");
  progress.update(0, fmt::format("rule {}: building the model", rule_name));
  NcsModel model = rule->expand({plant, delays, u0}, options, Context::get());
  // The host records what the model was made by and for; the rule's structure must fit its layout.
  std::string version;
  for (const PluginRecord* r : registry.loaded(PluginKind::rule)) {
    if (r->name == rule_name) version = r->version;
  }
  record_expansion(model, rule_name, version, delays);
  return model;
}

void check_pipeline(const Problem& problem, const PluginRegistry& registry) {
  make_plant(problem, registry);
  const PipelineSpec& p = problem.pipeline;
  // A target that holds no cell of the grid cannot be reached: say so now, not after the
  // abstraction and the expansion have run (issue 19, finding 10).
  for (const std::string& t : p.targets) {
    const NamedSet* set = problem.find_set(t);
    if (!set) continue;  // the problem reader refuses an unknown name
    if (!holds_a_cell(*set, problem.states)) {
      std::string why = set->mode == BoxMode::inner ? "its boxes lie outside it or hold no whole cell"
                                                    : "its boxes lie outside it";
      if (!set->where.empty())
        why = set->boxes.empty() ? "no cell meets its 'where'" : "no cell of its boxes meets its 'where'";
      throw Error(fmt::format("{}: spec: target '{}' holds no cell of the state grid ({}): nothing to reach",
                              problem.file.string(), t, why));
    }
  }
  if (!p.delays) return;
  const auto rule = registry.create_as<Rule>(PluginKind::rule, p.rule);
  Options::validate(rule->options(), p.rule_options, fmt::format("rule '{}'", p.rule));
  if (p.spec.empty() || host_specification(p.spec) != HostSpecification::none) return;
  const auto spec = registry.create_as<Specification>(PluginKind::spec, p.spec);
  Options::validate(spec->options(), p.spec_options, fmt::format("spec '{}'", p.spec));
}

json run_abstract(const AbstractStage& stage, const PluginRegistry& registry) {
  const Problem& problem = stage.problem;
  const auto plant = make_plant(problem, registry);
  const PlantAbstraction a =
      abstract_plant(*plant, problem.states, problem.inputs, removed_cells(problem), stage.options, Context::get());
  write_archive(stage.output, plant_archive(problem, *plant, a));
  json j = abstraction_summary(a.stats);
  j["file"] = stage.output;
  j["problem"] = problem.name;
  if (a.shard) {
    j["shard"] = {{"index", a.shard->index},
                  {"count", a.shard->count},
                  {"first_state", a.range.first},
                  {"last_state", a.range.last}};
  }
  return j;
}

json run_expand(const ExpandStage& stage, const PluginRegistry& registry) {
  const auto start = Clock::now();
  std::optional<ProgressStage> reading(std::in_place, "expand: reading the plant model");
  const Archive plant_archive = read_archive(stage.plant_file, Context::get());
  PlantModel plant = [&] {
    try {
      return plant_model_from(plant_archive);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: {}", stage.plant_file, e.what()));
    }
  }();
  log::detail(fmt::format("plant model read in {:.3f} s", since(start)));
  const Grid& ugrid = plant.layout->slot(plant.layout->slot_index("u")).grid;
  const Grid& xgrid = plant.layout->slot(plant.layout->slot_index("x")).grid;
  std::optional<std::vector<std::uint64_t>> u0;
  if (stage.initial_input) u0 = grid_indices(ugrid, *stage.initial_input, "the initial input");
  if (stage.initial_state && !u0)
    throw Error("an initial state needs an initial input (--initial-input)", ErrorCategory::usage);

  const DelayBounds& delays = stage.delays;
  reading.reset();
  const NcsModel model = expand_model(registry, plant, stage.rule, delays, u0, stage.rule_options);
  const double seconds = since(start);
  ProgressStage counting("expand: counting states and transitions");

  std::vector<std::pair<std::string, Set>> lifted;
  for (const auto& [name, set] : plant.sets) lifted.emplace_back("set:" + name, model.lift(set));
  if (stage.initial_state) {
    const auto x0 = grid_indices(xgrid, *stage.initial_state, "the initial state");
    const Set init = model.initial(x0, *u0);
    if (init.is_empty()) {
      throw Error(fmt::format("the initial state ({}) is not a state of the plant model (removed by an obstacle?)",
                              fmt::join(*stage.initial_state, ", ")));
    }
    lifted.emplace_back("initial", init);
  }
  json provenance = plant_archive.metadata.extra;
  provenance["plant_file"] = stage.recorded_plant_file.empty() ? stage.plant_file : stage.recorded_plant_file;
  if (u0) provenance["initial_input"] = ugrid.values_of(*u0);
  if (stage.initial_state)
    provenance["initial_state"] = xgrid.values_of(grid_indices(xgrid, *stage.initial_state, "the initial state"));
  const Count states = model.states(), transitions = model.valid_transitions();
  const std::size_t nodes = model.nodes(), step_nodes = static_cast<std::size_t>(bdd_nodecount(model.step));
  std::vector<bdd> parts = model.valid_parts;
  const std::size_t valid_nodes =
      static_cast<std::size_t>(bdd_anodecount(parts.data(), static_cast<int>(parts.size())));
  json summary = {{"rule", model.rule},
                  {"delays", to_json(delays)},
                  {"state_slots", delays.sc_max},
                  {"state_bits", model.layout->vars(model.state_space()).size()},
                  {"input_slots", delays.ca_max},
                  {"bdd_variables", model.layout->variables().size()},
                  {"states", count_to_json<json>(states)},
                  {"transitions", count_to_json<json>(transitions)},
                  {"bdd_nodes", nodes},
                  {"nodes_valid", valid_nodes},
                  {"valid_parts", model.valid_parts.size()},
                  {"nodes_step", step_nodes},
                  {"raw_codes", model.raw_codes},
                  {"seconds", seconds}};
  // SENSE counts minterms over all its variables, invalid codes included.
  if (model.raw_codes) summary["transitions_sense"] = count_to_json<json>(model.transitions());
  std::optional<bdd> monolithic;
  if (stage.monolithic) {
    const auto t = Clock::now();
    monolithic = model.monolithic();
    summary["monolithic_seconds"] = since(t);
    summary["monolithic_nodes"] = static_cast<std::size_t>(bdd_nodecount(*monolithic));
  }
  provenance["expansion"] = summary;
  Archive out = ncs_archive(model, provenance, lifted, monolithic);
  out.metadata.tau = plant_archive.metadata.tau;  // simulate and the time axis of traces need it
  write_archive(stage.output, out);
  summary["file"] = stage.output;
  return summary;
}

namespace {

// An automaton specification (spec ltl or automaton): the automaton, the plant
// sets its propositions name, its product with the model, and how its
// condition is played there.
struct SpecificationAutomaton {
  std::string formula;
  OmegaAutomaton automaton;
  AutomatonProduct product;
  AutomatonObjective objective;

  SpecificationResult solve(const SynthesisRequest& request) const {
    SpecificationResult out{solve_automaton_objective(request.game, objective, allowed_states(request)),
                            objective_acceptance(objective, product)};
    Acceptance& a = out.acceptance;
    a.avoid.insert(a.avoid.begin(), request.avoid.begin(), request.avoid.end());
    a.safe = request.safe;
    a.automaton = Acceptance::Automaton{formula, automaton.to_hoa(), objective.reading, propositions};
    return out;
  }
  // A set of model states (the file's initial states) as product states in the initial automaton state.
  Set initial(const Set& states) const {
    std::vector<std::pair<SlotRef, SlotRef>> map;
    Space space{{product.memory, Copy::current}};
    for (const SlotRef& r : states.space()) {
      map.push_back({r, {r.slot + 1, r.copy}});
      space.push_back({r.slot + 1, r.copy});
    }
    const bdd moved = transfer(states.function(), *states.layout(), *product.model.layout, map);
    return Set(product.model.layout, space, moved & product.in_state.at(automaton.initial()));
  }
  json summary() const {
    json j = {{"states", automaton.states()},
              {"propositions", automaton.propositions()},
              {"acceptance", automaton.acceptance().to_hoa()},
              {"reading", objective.reading}};
    if (!formula.empty()) j["formula"] = formula;
    return j;
  }

  std::vector<std::pair<std::string, Set>> propositions;  // on the product's plant_state slot
};

std::optional<SpecificationAutomaton> specification_automaton(const SynthesizeStage& stage, const Archive& file,
                                                              const NcsModel& model) {
  const HostSpecification kind = host_specification(stage.spec);
  if (kind == HostSpecification::none) return std::nullopt;
  if (!stage.targets.empty())
    throw Error(fmt::format("spec {} takes no --target: the {} names its sets", stage.spec,
                            kind == HostSpecification::ltl ? "formula" : "automaton"),
                ErrorCategory::usage);
  if (!stage.spec_options.empty()) throw Error(fmt::format("spec {} has no options", stage.spec), ErrorCategory::usage);
  std::optional<OmegaAutomaton> automaton;
  if (kind == HostSpecification::ltl) {
    if (stage.formula.empty()) throw Error("spec ltl needs a formula (--formula)", ErrorCategory::usage);
    automaton.emplace(translate_ltl(parse_ltl(stage.formula)));
  } else {
    if (stage.hoa_file.empty()) throw Error("spec automaton needs an HOA file (--hoa)", ErrorCategory::usage);
    automaton.emplace(load_hoa(stage.hoa_file));
  }
  // Generalized Rabin or Streett: its product with the condition's Zielonka tree, a parity
  // automaton (the controller stores that one: its memory is what the remote controller runs).
  if (!plays_directly(*automaton)) {
    const std::string condition = automaton->acceptance().to_hoa();
    const std::size_t states = automaton->states();
    automaton.emplace(parity_automaton(*automaton));
    log::info(fmt::format("the condition '{}' becomes a parity condition: {} automaton states for {}", condition,
                          automaton->states(), states));
  }
  std::vector<std::pair<std::string, Set>> sets;
  for (const std::string& name : automaton->propositions())
    sets.push_back(resolve_set(name, file, model, "proposition"));
  AutomatonProduct product = automaton_product(model, *automaton, sets, Context::get());
  AutomatonObjective objective = automaton_objective(*automaton, product);
  std::vector<std::pair<std::string, Set>> propositions;
  for (auto& [name, set] : sets) propositions.emplace_back(name, product.model.lift(set));
  return SpecificationAutomaton{stage.formula, std::move(*automaton), std::move(product), std::move(objective),
                                std::move(propositions)};
}

}  // namespace

json run_synthesize(const SynthesizeStage& stage, const PluginRegistry& registry) {
  const auto start = Clock::now();
  const Archive file = read_archive(stage.ncs_file, Context::get());
  const NcsModel model = [&] {
    try {
      return ncs_model_from(file);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: {}", stage.ncs_file, e.what()));
    }
  }();
  // An automaton specification is played on the product of the model with its automaton.
  const std::optional<SpecificationAutomaton> automaton = specification_automaton(stage, file, model);
  const NcsModel& played = automaton ? automaton->product.model : model;
  const Game game(played, true, stage.engine);
  // Sets on the played model's layout (the product's has one more slot).
  const auto on_played = [&](std::pair<std::string, Set> named) {
    if (automaton) named.second = played.lift(named.second);
    return named;
  };

  SynthesisRequest request{game, {}, {}, std::nullopt};
  for (const std::string& t : stage.targets) {
    auto set = resolve_set(t, file, model, "target");
    if (game.lift(set.second) == bddfalse) {
      throw Error(fmt::format(
          "target '{}' holds no state of the model (it is empty or removed by obstacles): nothing to reach", t));
    }
    request.targets.push_back(std::move(set));
  }
  for (const std::string& a : stage.avoid) {
    auto set = resolve_set(a, file, model, "avoid set");
    if (game.lift(set.second) == bddfalse) log::warning(fmt::format("avoid set '{}' holds no state of the model", a));
    request.avoid.push_back(on_played(std::move(set)));
  }
  if (stage.safe) {
    request.safe = on_played(resolve_set(*stage.safe, file, model, "safe set"));
    if (game.lift(request.safe->second) == bddfalse)
      throw Error(fmt::format("safe set '{}' holds no state of the model", *stage.safe));
  }
  const SpecificationResult result = automaton ? automaton->solve(request) : [&] {
    const auto spec = registry.create_as<Specification>(PluginKind::spec, stage.spec);
    const Options options =
        Options::validate(spec->options(), stage.spec_options, fmt::format("spec '{}'", stage.spec));
    return spec->synthesize(request, options, Context::get());
  }();
  const SynthesisResult& s = result.synthesis;

  Controller c = controller_of(played, s, stage.spec, result.acceptance);
  c.tau = file.metadata.tau;
  c.provenance = file.metadata.extra;
  c.provenance.erase("ncs");
  c.provenance["ncs_file"] = stage.recorded_ncs_file.empty() ? stage.ncs_file : stage.recorded_ncs_file;
  // For pictures: the plant cells no NCS state has as x1 (obstacles), and the model's named sets.
  {
    Space others;
    for (const SlotRef& r : c.state) {
      if (r.slot != played.plant_state) others.push_back(r);
    }
    const Set on_x1(played.layout, {{played.plant_state, Copy::current}},
                    bdd_exist(game.valid(), played.layout->cube(others)));
    c.sets.emplace_back("obstacles", on_x1.complement());
    for (const Payload& p : file.payloads) {
      if (p.name.rfind("set:", 0) == 0) c.sets.push_back(on_played({p.name.substr(4), p.set}));
    }
  }

  std::optional<Set> initial;
  if (stage.initial_state) {
    if (!file.metadata.extra.contains("initial_input")) {
      throw Error(
          fmt::format("{} was expanded without an initial input: its initial state is not defined (expand with "
                      "--initial-input)",
                      stage.ncs_file));
    }
    const Grid& xgrid = model.layout->slot(model.plant_state).grid;
    const Grid& ugrid = model.layout->slot(model.input).grid;
    initial = played.initial(grid_indices(xgrid, *stage.initial_state, "the initial state"),
                             grid_indices(ugrid, values_of(file.metadata.extra["initial_input"]), "the initial input"));
  } else if (const Payload* p = file.find("initial")) {
    initial = automaton ? automaton->initial(p->set) : p->set;
  }

  std::vector<bdd> all;
  for (const ControllerMode& m : c.modes) all.push_back(m.pairs);
  json targets = json::array();
  for (const auto& [name, set] : request.targets) targets.push_back(name);
  json summary = {{"spec", stage.spec},
                  {"targets", targets},
                  {"winning_states", count_to_json<json>(c.domain_size())},
                  {"modes", c.modes.size()},
                  {"engine", game.arena_built() ? "explicit" : "bdd"},
                  {"iterations", s.statistics.iterations},
                  {"inner_iterations", s.statistics.inner_iterations},
                  {"pre_calls", s.statistics.pre_calls},
                  {"pre_seconds", s.statistics.pre_seconds},
                  {"fixed_point_seconds", s.statistics.seconds},
                  {"bdd_nodes", bdd_anodecount(all.data(), static_cast<int>(all.size()))},
                  {"domain_nodes", bdd_nodecount(c.domain)},
                  {"peak_nodes", s.statistics.peak_nodes},
                  {"initial_winning", nullptr}};
  if (initial) {
    if (initial->is_empty())
      throw Error(fmt::format("{}: the initial state is not a state of the model", stage.ncs_file));
    summary["initial_winning"] = static_cast<bool>((initial->function() & !c.domain) == bddfalse);
    if (!summary["initial_winning"].get<bool>()) log::warning("the initial state is not in the winning domain");
  }
  if (automaton) summary["automaton"] = automaton->summary();
  if (const auto warning = unobservable_state_warning(model)) {
    log::warning(*warning);
    json hidden = json::array();
    for (std::size_t slot : unobservable_slots(model)) hidden.push_back(model.layout->slot(slot).name);
    summary["unobservable"] = hidden;
  }
  summary["seconds"] = since(start);
  c.provenance["synthesis"] = summary;
  write_archive(stage.output, controller_archive(c));
  summary["file"] = stage.output;
  if (c.domain == bddfalse) log::warning("the winning domain is empty: no state satisfies the specification");
  return summary;
}

}  // namespace sense
