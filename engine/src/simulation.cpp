#include <sense/actuator.hpp>
#include <sense/error.hpp>
#include <sense/graph_source.hpp>
#include <sense/hoa.hpp>
#include <sense/omega_automaton.hpp>
#include <sense/simulation.hpp>
#include <sense/text_values.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

namespace sense {

namespace {

// Obstacle cells beyond this many are not used for distances (the distance is then not reported).
constexpr std::size_t max_obstacle_cells_for_distance = 5'000;
// A belief of more states than this is kept as a BDD instead of a list.
constexpr std::size_t max_explicit_belief = 4096;

constexpr std::uint64_t off_grid = std::numeric_limits<std::uint64_t>::max();

// f under a full assignment of its variables (value_of[var] in {0, 1}),
// walked without creating nodes: a run takes thousands of steps, and new nodes
// would make BuDDy collect the controller's large node table again and again.
bool evaluate(const bdd& f, const std::vector<std::uint8_t>& value_of) {
  bdd node = f;
  while (node != bddtrue && node != bddfalse)
    node = value_of[static_cast<std::size_t>(bdd_var(node))] ? bdd_high(node) : bdd_low(node);
  return node == bddtrue;
}

// Writes the bits of `e` (indices over `space`) into value_of.
void assign(std::vector<std::uint8_t>& value_of, const Layout& layout, const Space& space, const Element& e) {
  std::size_t at = 0;
  for (const SlotRef& r : space) {
    for (const Domain& d : layout.slot(r.slot).domains) {
      const std::vector<int>& vars = d.vars(r.copy);
      for (std::size_t j = 0; j < vars.size(); ++j) value_of[static_cast<std::size_t>(vars[j])] = (e[at] >> j) & 1;
      ++at;
    }
  }
}

// One value the controller observes: the components [offset, offset + value.size())
// of the NCS state hold `value`.
struct Fact {
  SlotRef slot;
  std::size_t offset = 0;
  Element value;
};

}  // namespace

struct ClosedLoop::Impl {
  const Controller& c;
  const NcsModel& model;
  PlantEvaluator& plant;
  ExecutionSemantics semantics;
  GraphSource source;  // the model's successors, state by state (cached by the slots G reads)
  std::vector<double> u0_values;
  Element u0;
  Grid xgrid, ugrid;

  // Where each slot of the controller's state lies in an Element.
  std::vector<std::size_t> offset_of;  // by slot index
  std::size_t width = 0;

  // The observations, resolved to components of the state.
  struct Watched {
    Observation o;
    std::size_t offset = 0;
    std::optional<std::size_t> flag, flag_offset;  // the measured slot's packet flag
  };
  std::vector<Watched> watched;

  std::vector<std::pair<std::string, Set>> targets, avoid;
  std::optional<Set> safe, obstacles;
  // An automaton specification: the monitor runs the automaton itself on the
  // true plant cells (its sets range over the automaton state and x1).
  std::optional<OmegaAutomaton> automaton;
  std::vector<Set> propositions;
  std::vector<std::vector<double>> obstacle_centres;
  std::vector<double> half_width;

  std::vector<bdd> pairs;  // per mode, on the domain
  std::vector<bdd> advance;
  bdd domain, valid_all, shift, pair_cube, state_cube;
  Renaming to_current;
  std::vector<std::uint8_t> value_of;  // by BDD variable: the state (and action) being evaluated
  std::vector<Element> all_actions;  // the input grid in index order

  Impl(const Controller& controller, const NcsModel& m, PlantEvaluator& p, std::vector<double> u0v)
      : c(controller), model(m), plant(p), source(GraphSource::ncs(m, {})), u0_values(std::move(u0v)) {
    if (!m.execution) {
      throw Error(
          fmt::format("rule '{}' declares no execution semantics (what the remote controller observes and "
                      "which network the model covers): its controllers cannot be simulated",
                      m.rule.empty() ? "?" : m.rule));
    }
    if (c.layout != m.layout)
      throw Error("internal: the controller is not on its NCS model's layout", ErrorCategory::internal);
    semantics = *m.execution;
    const Layout& l = *c.layout;
    value_of.assign(static_cast<std::size_t>(bdd_varnum()), 0);
    xgrid = l.slot(m.plant_state).grid;
    ugrid = l.slot(c.input).grid;
    offset_of.assign(l.slots().size(), 0);
    for (const SlotRef& r : c.state) {
      offset_of[r.slot] = width;
      width += l.slot(r.slot).grid.dimension();
    }
    for (const Observation& o : semantics.observations) {
      Watched w{o, offset_of[o.slot], std::nullopt, std::nullopt};
      if (o.kind == Observation::Kind::measurement) {
        if (const auto f = m.flag_of(o.slot)) w.flag = *f, w.flag_offset = offset_of[*f];
      }
      watched.push_back(w);
    }
    const auto u0i = ugrid.indices_of(u0_values);
    if (!u0i) throw Error(fmt::format("the initial input {} is not on the input grid", values_text(u0_values)));
    u0 = *u0i;
    u0_values = ugrid.values_of(u0);

    for (const auto& t : c.acceptance.targets) targets.push_back(t);
    for (const auto& t : c.acceptance.avoid) avoid.push_back(t);
    if (c.acceptance.safe) safe = c.acceptance.safe->second;
    if (const auto& a = c.acceptance.automaton) {
      automaton.emplace(read_hoa(a->hoa, "the controller's specification automaton"));
      for (const auto& [name, set] : a->propositions) propositions.push_back(set);
    }
    for (const auto& [name, set] : c.sets) {
      if (name == "obstacles") obstacles = set;
    }
    for (std::size_t i = 0; i < xgrid.dimension(); ++i) half_width.push_back(xgrid.axis(i).eta / 2);
    if (obstacles) find_obstacle_boundary();
    domain = c.domain;
    state_cube = l.cube(c.state);
    for (std::size_t a = 0; a < ugrid.points(); ++a) {
      std::vector<std::uint64_t> idx(ugrid.dimension());
      ugrid.unflat(a, idx);
      all_actions.push_back(idx);
    }
    for (std::size_t k = 0; k < c.modes.size(); ++k) {
      // Evaluated at domain states only (the domain is checked first): no conjunction with it,
      // which would cost as much as the synthesis's largest products on big controllers.
      pairs.push_back(c.modes[k].pairs);
      advance.push_back(c.modes[k].advance);
    }
    valid_all = m.valid();
    shift = m.shift_constraint();
    Space pair = m.state_space();
    pair.push_back({m.input, Copy::current});
    pair_cube = l.cube(pair);
    std::vector<std::pair<SlotRef, SlotRef>> back;
    for (const SlotRef& r : m.state_space()) back.push_back({{r.slot, Copy::next}, r});
    to_current = l.renaming(back);
  }

  // The nearest obstacle point from a free state lies on a face shared with a free cell:
  // only such boundary cells count.
  void find_obstacle_boundary() {
    const Set free = obstacles->complement();
    std::vector<std::uint64_t> nb;
    obstacles->for_each([&](const Element& e) {
      bool boundary = false;
      for (std::size_t i = 0; i < e.size() && !boundary; ++i) {
        for (int step : {-1, 1}) {
          if ((step < 0 && e[i] == 0) || (step > 0 && e[i] + 1 >= xgrid.axis(i).points)) continue;
          nb = e;
          nb[i] = static_cast<std::uint64_t>(static_cast<std::int64_t>(e[i]) + step);
          if (contains(free, nb)) boundary = true;
        }
      }
      if (boundary) obstacle_centres.push_back(xgrid.values_of(e));
      return obstacle_centres.size() <= max_obstacle_cells_for_distance;
    });
    if (obstacle_centres.size() > max_obstacle_cells_for_distance) obstacle_centres.clear();
  }

  std::uint64_t cell_of(const std::vector<double>& x) const {
    const auto idx = xgrid.indices_of(x);
    return idx ? xgrid.flat(*idx) : off_grid;
  }

  // Evaluations at one NCS state.
  void at(const Element& s) { assign(value_of, *c.layout, c.state, s); }
  bool in(const bdd& f) const { return evaluate(f, value_of); }
  // Membership of a plant cell in a set over x1.
  bool contains(const Set& set, const Element& cell) {
    assign(value_of, *c.layout, set.space(), cell);
    return evaluate(set.function(), value_of);
  }
  bool matches(const Element& s, const std::vector<Fact>& facts) const {
    for (const Fact& f : facts) {
      if (!std::equal(f.value.begin(), f.value.end(), s.begin() + static_cast<std::ptrdiff_t>(f.offset))) return false;
    }
    return true;
  }
  bdd facts_bdd(const std::vector<Fact>& facts) const {
    bdd out = bddtrue;
    for (const Fact& f : facts) out &= c.layout->point(f.slot, f.value);
    return out;
  }
  Fact fact(std::size_t slot, Element value) const {
    return {{slot, Copy::current}, offset_of[slot], std::move(value)};
  }

  double distance_to_obstacles(const std::vector<double>& x) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& centre : obstacle_centres) {
      double d2 = 0;
      for (std::size_t i = 0; i < x.size(); ++i) {
        const double g = std::max(0.0, std::abs(x[i] - centre[i]) - half_width[i]);
        d2 += g * g;
      }
      best = std::min(best, d2);
    }
    return std::sqrt(best);
  }
};

namespace {

// The controller's belief: the NCS states consistent with what it has seen,
// listed while they are few, else a BDD.
class Belief {
 public:
  Belief() = default;
  explicit Belief(std::vector<Element> states) : list_(std::move(states)) { normalise(); }
  explicit Belief(bdd states) : symbolic_(std::move(states)), listed_(false) {}

  bool empty() const { return listed_ ? list_.empty() : symbolic_ == bddfalse; }
  bool listed() const { return listed_; }
  const std::vector<Element>& list() const { return list_; }
  const bdd& symbolic() const { return symbolic_; }

  // Successors under action a (the model's images).
  Belief image(ClosedLoop::Impl& s, const Element& a) const {
    if (!listed_) {
      const bdd f = symbolic_ & s.c.layout->point({s.model.input, Copy::current}, a) & s.valid_all & s.model.step &
          s.shift;
      const Set next(s.c.layout, s.c.state, s.to_current.apply(bdd_exist(f, s.pair_cube)));
      // Back to a list once few states are left (after a mismatch started the belief afresh).
      if (next.count() <= Count(max_explicit_belief)) return Belief(next.elements());
      return Belief(next.function());
    }
    std::vector<Element> out;
    for (const Element& e : list_) {
      for (const Successor& t : s.source.successors(e, true)) {
        if (t.input != a) continue;
        if (!s.source.closed() && !s.source.contains(t.target)) continue;
        out.push_back(t.target);
      }
      if (out.size() > 4 * max_explicit_belief) return Belief(symbolic_of(s, list_)).image(s, a);
    }
    Belief b(std::move(out));
    if (b.list_.size() > max_explicit_belief) return Belief(symbolic_of(s, b.list_));
    return b;
  }
  Belief restrict(const ClosedLoop::Impl& s, const std::vector<Fact>& facts) const {
    if (!listed_) return Belief(symbolic_ & s.facts_bdd(facts));
    std::vector<Element> out;
    for (const Element& e : list_) {
      if (s.matches(e, facts)) out.push_back(e);
    }
    Belief b;
    b.list_ = std::move(out);
    return b;
  }
  std::size_t size(const ClosedLoop::Impl& s) const {
    if (listed_) return list_.size();
    const Count n = Set(s.c.layout, s.c.state, symbolic_).count();
    return n > Count(std::numeric_limits<std::size_t>::max()) ? std::numeric_limits<std::size_t>::max()
                                                              : static_cast<std::size_t>(n);
  }
  Element representative(const ClosedLoop::Impl& s) const {
    if (listed_) return list_.empty() ? Element() : list_.front();
    const auto first = Set(s.c.layout, s.c.state, symbolic_).elements(1);
    return first.empty() ? Element() : first.front();
  }
  // Every state lies in f (a BDD over the controller's state).
  bool all_in(ClosedLoop::Impl& s, const bdd& f) const {
    if (!listed_) return (symbolic_ & !f) == bddfalse;
    for (const Element& e : list_) {
      s.at(e);
      if (!s.in(f)) return false;
    }
    return true;
  }
  // The actions admissible in every state, in mode `mode`.
  std::vector<Element> robust_actions(ClosedLoop::Impl& s, std::size_t mode) const {
    if (listed_) {
      // An action survives while every state admits it (actions in the input grid's index order).
      std::vector<bool> common(s.all_actions.size(), true);
      const Space action{{s.c.input, Copy::current}};
      for (const Element& e : list_) {
        s.at(e);
        bool any = false;
        for (std::size_t i = 0; i < s.all_actions.size(); ++i) {
          if (!common[i]) continue;
          assign(s.value_of, *s.c.layout, action, s.all_actions[i]);
          common[i] = evaluate(s.pairs[mode], s.value_of);
          any = any || common[i];
        }
        if (!any) return {};
      }
      std::vector<Element> out;
      for (std::size_t i = 0; i < s.all_actions.size(); ++i) {
        if (common[i]) out.push_back(s.all_actions[i]);
      }
      return out;
    }
    const bdd ok = bdd_forall(bdd_imp(symbolic_, s.pairs[mode]), s.state_cube);
    std::vector<Element> out;
    const Space action{{s.c.input, Copy::current}};
    for (const Element& a : s.all_actions) {
      assign(s.value_of, *s.c.layout, action, a);
      if (evaluate(ok, s.value_of)) out.push_back(a);
    }
    return out;
  }

 private:
  void normalise() {
    std::sort(list_.begin(), list_.end());
    list_.erase(std::unique(list_.begin(), list_.end()), list_.end());
  }
  static bdd symbolic_of(const ClosedLoop::Impl& s, const std::vector<Element>& states) {
    bdd out = bddfalse;
    for (const Element& e : states) out |= Set::point(s.c.layout, s.c.state, e).function();
    return out;
  }

  std::vector<Element> list_;
  bdd symbolic_ = bddfalse;
  bool listed_ = true;
};

}  // namespace

namespace detail {

// The remote controller (DESIGN.md 7): what it received (measurement packets, with their time
// stamps and acknowledgements) and what it sent, the NCS states consistent with that (its
// belief) and its mode. Episode feeds it the packets the simulated network delivers,
// RemoteSession those a deployment received.
class RemoteCore {
 public:
  RemoteCore(ClosedLoop::Impl& s, std::vector<double> x0, DeterminizationPolicy policy, std::uint64_t seed)
      : s_(s),
        x0_(std::move(x0)),
        policy_(policy),
        rng_(seed),
        freshest_(s.semantics.measurement == ExecutionSemantics::MeasurementUse::freshest) {
    if (x0_.size() != s_.xgrid.dimension() || !s_.xgrid.indices_of(x0_))
      throw Error(fmt::format("the initial state {} is not a state of the plant's grid", values_text(x0_)));
  }

  std::size_t now() const noexcept { return issued_.size(); }
  const Element& issued(std::size_t t) const { return issued_.at(t); }
  bool contradicted() const noexcept { return contradicted_; }

  // A measurement packet taken at step `taken_at`; `applied_before`: the input applied over the
  // period before it (an acknowledgement), if the packet carries one.
  void receive(std::size_t taken_at, std::vector<double> state, std::optional<Element> applied_before) {
    received_[taken_at] = std::move(state);
    if (applied_before) acks_[taken_at] = *applied_before;
  }

  // The belief at this step (the model's initial states, then its images under the actions sent,
  // met with what is observed), the mode, and the actions admissible in every consistent state.
  // Nothing consistent: the plant or the network left the model.
  std::vector<Element> decide(SimulationStep& step) {
    const std::size_t k = now();
    outside_ = false;
    contradicted_ = false;
    const std::vector<Fact> facts = observe(k, step);
    const Belief predicted = k == 0
        ? Belief(s_.model.initial(*s_.xgrid.indices_of(x0_), s_.u0).elements(max_explicit_belief))
        : belief_.image(s_, issued_.back());
    belief_ = predicted.restrict(s_, facts);
    if (belief_.empty() && !outside_) {
      contradicted_ = true;
      belief_ = Belief(s_.valid_all & s_.facts_bdd(facts));
    }
    step.ncs_state = belief_.representative(s_);
    step.consistent_states = belief_.size(s_);
    std::vector<Element> choices;
    if (!outside_ && !belief_.empty() && belief_.all_in(s_, s_.domain)) {
      if (belief_.all_in(s_, s_.advance[mode_])) mode_ = (mode_ + 1) % s_.pairs.size();
      choices = belief_.robust_actions(s_, mode_);
    }
    step.mode = mode_;
    return choices;
  }

  // The action the policy picks among the admissible ones.
  std::size_t pick(const std::vector<Element>& choices) {
    switch (policy_) {
      case DeterminizationPolicy::first: return 0;
      case DeterminizationPolicy::last: return choices.size() - 1;
      case DeterminizationPolicy::random:
        return std::uniform_int_distribution<std::size_t>(0, choices.size() - 1)(rng_);
      case DeterminizationPolicy::min:
      case DeterminizationPolicy::max: break;
    }
    std::size_t best_at = 0;
    double best = 0;
    for (std::size_t i = 0; i < choices.size(); ++i) {
      double sq = 0;
      for (double v : s_.ugrid.values_of(choices[i])) sq += v * v;
      const bool better = policy_ == DeterminizationPolicy::min ? sq < best : sq > best;
      if (i == 0 || better) best = sq, best_at = i;
    }
    return best_at;
  }

  void sent(const Element& action) { issued_.push_back(action); }

  std::string why_no_action() const {
    const std::string why = outside_ ? "the measured state lies outside the state grid"
        : belief_.empty()            ? "no NCS state of the model is consistent with what the controller has seen"
        : !belief_.all_in(s_, s_.domain)
        ? "an NCS state consistent with what the controller has seen is outside the controller's domain"
        : "no action is admissible in every NCS state consistent with what the controller has seen";
    if (!contradicted_) return why;
    return "what the controller observed contradicts the model (the plant or the network left the model's bounds), "
           "and " +
        why;
  }

 private:
  bool arrived(std::ptrdiff_t t) const { return t >= 0 && received_.count(static_cast<std::size_t>(t)); }
  const Element& issued_or_u0(std::ptrdiff_t t) const { return t < 0 ? s_.u0 : issued_[static_cast<std::size_t>(t)]; }

  // What the controller observes at step k, as facts on its state; outside_: a measurement
  // off the grid (or older than the model can hold).
  std::vector<Fact> observe(std::size_t k, SimulationStep& step) {
    std::vector<Fact> facts;
    auto measured = [&](std::size_t t, const ClosedLoop::Impl::Watched& w) {
      step.measurement_step = t;
      step.measurement = received_.at(t);
      const std::uint64_t c = s_.cell_of(step.measurement);
      if (c == off_grid) {
        outside_ = true;
        return;
      }
      Element idx(s_.xgrid.dimension());
      s_.xgrid.unflat(c, idx);
      facts.push_back(s_.fact(w.o.slot, idx));
      if (w.flag) facts.push_back(s_.fact(*w.flag, {0}));
    };
    std::optional<std::size_t> newest;  // the freshest measurement at the controller
    for (auto it = received_.rbegin(); it != received_.rend() && !newest; ++it) {
      if (it->first <= k) newest = it->first;
    }
    const auto now = static_cast<std::ptrdiff_t>(k);
    for (const ClosedLoop::Impl::Watched& w : s_.watched) {
      switch (w.o.kind) {
        case Observation::Kind::measurement:
          if (freshest_) {
            if (newest)
              measured(*newest, w);
            else if (w.flag)
              facts.push_back(s_.fact(*w.flag, {1}));
          } else if (now - w.o.age < 0) {
            if (w.flag) facts.push_back(s_.fact(*w.flag, {1}));
          } else if (arrived(now - w.o.age)) {
            measured(static_cast<std::size_t>(now - w.o.age), w);
          }
          break;
        case Observation::Kind::measurement_age: {
          // The newest measurement it uses: the freshest, or with a fixed age the newest at
          // least that old (fresher ones wait in the buffer).
          std::optional<std::size_t> used = newest;
          if (!freshest_) {
            used.reset();
            for (std::ptrdiff_t t = now - w.o.age; t >= 0 && !used; --t) {
              if (arrived(t)) used = static_cast<std::size_t>(t);
            }
          }
          if (used) {
            const std::ptrdiff_t code = static_cast<std::ptrdiff_t>(k - *used) - w.o.age;
            if (code < 0)
              outside_ = true;
            else
              facts.push_back(s_.fact(w.o.slot, {static_cast<std::uint64_t>(code)}));
          }
          break;
        }
        case Observation::Kind::sent_action: facts.push_back(s_.fact(w.o.slot, issued_or_u0(now - w.o.age))); break;
        case Observation::Kind::applied_action: {
          // Acknowledged by the measurement taken after it was applied: with the freshest
          // measurement, by the packet the controller acts on (x0's at the start: u0).
          if (freshest_) {
            if (!newest || *newest == 0)
              facts.push_back(s_.fact(w.o.slot, s_.u0));
            else if (const auto a = acks_.find(*newest); a != acks_.end())
              facts.push_back(s_.fact(w.o.slot, a->second));
            break;
          }
          const std::ptrdiff_t carrier = now - w.o.age + 1;
          if (now - w.o.age < 0)
            facts.push_back(s_.fact(w.o.slot, s_.u0));
          else if (const auto a = acks_.find(static_cast<std::size_t>(carrier)); a != acks_.end() && arrived(carrier))
            facts.push_back(s_.fact(w.o.slot, a->second));
          break;
        }
      }
    }
    return facts;
  }

  ClosedLoop::Impl& s_;
  std::vector<double> x0_;
  DeterminizationPolicy policy_;
  std::mt19937_64 rng_;
  std::map<std::size_t, std::vector<double>> received_;  // by time stamp
  std::map<std::size_t, Element> acks_;  // by the time stamp of the packet that carried it
  std::vector<Element> issued_;
  std::size_t mode_ = 0;
  Belief belief_;
  bool freshest_ = false, outside_ = false, contradicted_ = false;
};

}  // namespace detail

namespace {}  // namespace

ClosedLoop::ClosedLoop(const Controller& controller, const NcsModel& model, PlantEvaluator& plant,
                       std::vector<double> initial_input)
    : controller_(controller), impl_(std::make_unique<Impl>(controller, model, plant, std::move(initial_input))) {
  for (const auto& t : impl_->targets) target_names_.push_back(t.first);
}

ClosedLoop::~ClosedLoop() = default;

const ExecutionSemantics& ClosedLoop::semantics() const noexcept { return impl_->semantics; }

std::vector<Element> ClosedLoop::initial_states(const std::vector<double>& x0) const {
  const Impl& s = *impl_;
  if (x0.size() != s.xgrid.dimension()) {
    throw Error(fmt::format("the initial state has {} values; the plant has {} state variables", x0.size(),
                            s.xgrid.dimension()));
  }
  const auto idx = s.xgrid.indices_of(x0);
  if (!idx) throw Error(fmt::format("the initial state {} lies outside the state grid", values_text(x0)));
  const Set init = s.model.initial(*idx, s.u0);
  if (init.is_empty())
    throw Error(fmt::format("the initial state {} is no state of the model (an obstacle?)", values_text(x0)));
  return init.elements(max_explicit_belief);
}

Element ClosedLoop::initial_state(const std::vector<double>& x0) const { return initial_states(x0).front(); }

bool ClosedLoop::in_domain(const Element& state) const {
  impl_->at(state);
  return impl_->in(impl_->domain);
}

namespace {

// One closed-loop run: the true plant, the network's packets, and what the
// controller sees, believes and sends, step by step.
class Episode {
 public:
  Episode(const ClosedLoop& loop, ClosedLoop::Impl& s, const Controller& controller, const SimulationOptions& o,
          Network& network, std::uint64_t seed)
      : s_(s),
        controller_(controller),
        o_(o),
        network_(network),
        core_(s, o.initial, o.policy, seed),
        disturbance_rng_(seed ^ 0xD1B54A32D192ED03ull),
        monitor_(loop),
        actuator_(s.model.delays, s.u0),
        x_(o.initial),
        step_input_(s.u0_values) {}

  SimulationRun play() {
    for (std::size_t k = 0;; ++k) {
      SimulationStep step;
      step.step = k;
      step.time = static_cast<double>(k) * controller_.tau.value_or(1.0);
      step.state = x_;
      states_.push_back(x_);
      monitor_.observe(k, x_);
      const bool visited_enough = o_.until_visits > 0 && monitor_.visited(o_.until_visits);
      run_.length = k;
      send_packets(k, step);
      deliver(k);
      const std::vector<Element> choices = core_.decide(step);
      if (core_.contradicted()) ++run_.mismatches;
      if (monitor_.violation() || visited_enough || k == o_.max_steps) {
        if (o_.keep_steps) run_.steps.push_back(std::move(step));
        break;
      }
      if (choices.empty()) {
        monitor_.violate(k, core_.why_no_action());
        if (o_.keep_steps) run_.steps.push_back(std::move(step));
        break;
      }
      core_.sent(choices[core_.pick(choices)]);
      step.action = core_.issued(k);
      actuate(k, step);
      if (o_.keep_steps) run_.steps.push_back(std::move(step));
      // The plant over one period under the held input.
      std::vector<double> next(x_.size());
      if (o_.disturbance == DisturbanceMode::none) {
        s_.plant.post(x_.data(), step_input_.data(), next.data());
      } else {
        const std::vector<double> w = draw_disturbance(o_, x_.size(), disturbance_rng_);
        s_.plant.post_disturbed(x_.data(), step_input_.data(), w.data(), next.data());
      }
      x_ = next;
    }
    monitor_.finish(states_.size() - 1, o_.until_visits);
    run_.visits = monitor_.visits();
    run_.min_obstacle_distance = monitor_.min_obstacle_distance();
    run_.violation = monitor_.violation();
    return std::move(run_);
  }

 private:
  void send_packets(std::size_t k, SimulationStep& step) {
    const Network::Sent sent = network_.send(k);
    sensor_delay_.push_back(sent.sensor);
    actuator_delay_.push_back(sent.actuator);
    step.sensor_delay = sent.sensor;
    step.actuator_delay = sent.actuator;
    if (sent.sensor) in_flight_.push_back(k);
    if (!sent.sensor) ++run_.lost_sensor;
    if (!sent.actuator) ++run_.lost_actuator;
  }

  // The measurement packets the network delivers by step k, with the acknowledgement each
  // carries (the input applied over the period before it was taken).
  void deliver(std::size_t k) {
    for (auto it = in_flight_.begin(); it != in_flight_.end();) {
      const std::size_t t = *it;
      if (static_cast<double>(t) + *sensor_delay_[t] <= static_cast<double>(k) + 1e-9) {
        core_.receive(t, states_[t], t > 0 ? std::optional<Element>(applied_at_[t - 1]) : std::nullopt);
        it = in_flight_.erase(it);
      } else {
        ++it;
      }
    }
  }

  // The actuator: the action packets that have arrived by step k (this step's included), then
  // the newest applicable one, or the held input.
  void actuate(std::size_t k, SimulationStep& step) {
    if (actuator_delay_[k]) actions_in_flight_.push_back(k);
    for (auto it = actions_in_flight_.begin(); it != actions_in_flight_.end();) {
      const std::size_t t = *it;
      if (static_cast<double>(t) + *actuator_delay_[t] <= static_cast<double>(k) + 1e-9) {
        actuator_.arrived(t, core_.issued(t));
        it = actions_in_flight_.erase(it);
      } else if (!actuator_.still_applicable(t, k)) {
        it = actions_in_flight_.erase(it);
      } else {
        ++it;
      }
    }
    const Element& applied = actuator_.apply(k);
    step_input_ = s_.ugrid.values_of(applied);
    applied_at_.push_back(applied);
    step.applied = step_input_;
  }

  ClosedLoop::Impl& s_;
  const Controller& controller_;
  const SimulationOptions& o_;
  Network& network_;
  detail::RemoteCore core_;  // the remote controller
  std::mt19937_64 disturbance_rng_;  // its own stream: a disturbance leaves the action choices' draws alone
  SimulationRun run_;
  RunMonitor monitor_;
  Actuator actuator_;
  std::vector<double> x_;
  // Per step: the true state, the sensor packet's delay (none: lost), the actuator packet's
  // delay, and the input the actuator applied from that step on.
  std::vector<std::vector<double>> states_;
  std::vector<std::optional<double>> sensor_delay_, actuator_delay_;
  std::vector<Element> applied_at_;
  std::vector<std::size_t> in_flight_;  // steps whose measurement packet is on its way
  std::vector<std::size_t> actions_in_flight_;  // steps whose action packet is on its way
  std::vector<double> step_input_;
};

}  // namespace

SimulationRun ClosedLoop::run(const SimulationOptions& o, Network& network, std::uint64_t seed) {
  return Episode(*this, *impl_, controller_, o, network, seed).play();
}

std::vector<double> draw_disturbance(const SimulationOptions& o, std::size_t dimension, std::mt19937_64& rng) {
  std::vector<double> w(dimension, 0.0);
  if (o.disturbance == DisturbanceMode::none) return w;
  for (std::size_t i = 0; i < w.size() && i < o.disturbance_bound.size(); ++i) {
    const double b = o.disturbance_bound[i];
    w[i] = o.disturbance == DisturbanceMode::uniform ? std::uniform_real_distribution<double>(-b, b)(rng)
                                                     : (rng() & 1 ? b : -b);
  }
  return w;
}

RunMonitor::RunMonitor(const ClosedLoop& loop) : s_(loop.impl_.get()), controller_(&loop.controller_) {
  if (s_->automaton) memory_ = s_->automaton->initial();
  visits_.assign(s_->targets.size(), 0);
  was_in_.assign(s_->targets.size(), false);
  last_in_.assign(s_->targets.size(), SIZE_MAX);
}

void RunMonitor::violate(std::size_t step, std::string what) {
  if (!violation_) violation_ = SimulationViolation{step, std::move(what)};
}

bool RunMonitor::visited(std::size_t visits) const {
  return !visits_.empty() && std::all_of(visits_.begin(), visits_.end(), [&](std::size_t v) { return v >= visits; });
}

void RunMonitor::observe(std::size_t k, const std::vector<double>& x) {
  ClosedLoop::Impl& s = *s_;
  const std::uint64_t cell = s.cell_of(x);
  if (cell == off_grid) {
    violate(k, fmt::format("the plant left the state space at {}", values_text(x)));
  } else {
    std::vector<std::uint64_t> idx(s.xgrid.dimension());
    s.xgrid.unflat(cell, idx);
    // With an automaton specification, sets over (aut, x1) read the automaton's state too.
    Element with_memory{memory_};
    with_memory.insert(with_memory.end(), idx.begin(), idx.end());
    const auto holds = [&](const Set& set) { return s.contains(set, set.space().size() == 1 ? idx : with_memory); };
    if (s.obstacles && s.contains(*s.obstacles, idx))
      violate(k, fmt::format("the plant entered an obstacle at {}", values_text(x)));
    for (const auto& [name, set] : s.avoid) {
      if (holds(set)) violate(k, fmt::format("the plant entered the avoid set {} at {}", name, values_text(x)));
    }
    if (s.safe && !s.contains(*s.safe, idx))
      violate(k, fmt::format("the plant left the safe set at {}", values_text(x)));
    for (std::size_t t = 0; t < s.targets.size(); ++t) {
      const bool in = holds(s.targets[t].second);
      if (in && !was_in_[t]) ++visits_[t];
      if (in) last_in_[t] = k;
      was_in_[t] = in;
    }
    if (s.automaton) {
      Letter letter = 0;
      for (std::size_t p = 0; p < s.propositions.size(); ++p) {
        if (s.contains(s.propositions[p], idx)) letter |= Letter{1} << p;
      }
      memory_ = s.automaton->next(memory_, letter);
    }
  }
  if (!s.obstacle_centres.empty()) {
    const double d = s.distance_to_obstacles(x);
    min_distance_ = std::min(min_distance_.value_or(d), d);
  }
}

// Liveness, as far as a finite run can show it.
void RunMonitor::finish(std::size_t last, std::size_t until_visits) {
  if (violation_) return;
  using Goal = Acceptance::Goal;
  const ClosedLoop::Impl& s = *s_;
  const Goal goal = controller_->acceptance.goal;
  const std::size_t need = std::max<std::size_t>(1, until_visits);
  if (goal == Goal::parity) {
    // The finite-run proxy: the greatest priority of the run's second half is even.
    std::optional<std::size_t> greatest;
    for (std::size_t t = 0; t < s.targets.size(); ++t) {
      if (last_in_[t] != SIZE_MAX && 2 * last_in_[t] >= last) greatest = t;
    }
    if (greatest && *greatest % 2 == 1)
      violate(last, fmt::format("the greatest priority of the run's second half is {} (odd)", *greatest));
    return;
  }
  for (std::size_t t = 0; t < s.targets.size(); ++t) {
    if (goal == Goal::stay_eventually && !was_in_[t]) {
      violate(last, fmt::format("the run ends outside the target {} (eventually always inside)", s.targets[t].first));
    } else if ((goal == Goal::reach || goal == Goal::visit_each) && visits_[t] < need) {
      violate(last,
              fmt::format("the target {} was visited {} time{} in {} steps ({} required)", s.targets[t].first,
                          visits_[t], visits_[t] == 1 ? "" : "s", last, need));
    }
  }
}

RemoteSession::RemoteSession(const ClosedLoop& loop, const std::vector<double>& x0, DeterminizationPolicy policy,
                             std::uint64_t seed)
    : loop_(&loop), core_(std::make_unique<detail::RemoteCore>(*loop.impl_, x0, policy, seed)) {}
RemoteSession::~RemoteSession() = default;
RemoteSession::RemoteSession(RemoteSession&&) noexcept = default;
RemoteSession& RemoteSession::operator=(RemoteSession&&) noexcept = default;

RemoteDecision RemoteSession::step(const std::vector<ReceivedMeasurement>& arrived) {
  if (stuck_) {
    throw Error(fmt::format("the remote controller had no admissible action at step {}: it cannot go on", steps_ - 1),
                ErrorCategory::usage);
  }
  const ClosedLoop::Impl& s = *loop_->impl_;
  for (const ReceivedMeasurement& m : arrived) {
    if (m.taken_at > steps_) {
      throw Error(fmt::format("a measurement taken at step {} cannot have arrived by step {}", m.taken_at, steps_),
                  ErrorCategory::usage);
    }
    if (m.state.size() != s.xgrid.dimension()) {
      throw Error(fmt::format("a measurement has {} values, the plant state {}", m.state.size(), s.xgrid.dimension()),
                  ErrorCategory::usage);
    }
    std::optional<Element> ack;
    if (m.applied_before) {
      ack = s.ugrid.indices_of(*m.applied_before);
      if (!ack)
        throw Error(fmt::format("the acknowledged input {} is not on the input grid", values_text(*m.applied_before)));
    }
    core_->receive(m.taken_at, m.state, ack);
  }
  SimulationStep step;
  RemoteDecision d;
  d.admissible = core_->decide(step);
  d.mode = step.mode;
  d.consistent_states = step.consistent_states;
  d.ncs_state = step.ncs_state;
  d.contradicted = core_->contradicted();
  d.measurement_step = step.measurement_step;
  d.measurement = std::move(step.measurement);
  ++steps_;
  if (d.admissible.empty()) {
    d.why = core_->why_no_action();
    stuck_ = true;
    return d;
  }
  d.action = d.admissible[core_->pick(d.admissible)];
  core_->sent(*d.action);
  return d;
}

}  // namespace sense
