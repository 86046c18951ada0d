// Construction rules against explicit constructions written independently
// here, on random small plants; SENSE's published counts; counting without
// the monolithic relation against the monolithic relation's count.
#include <sense/abstraction.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/plugin_registry.hpp>
#include <sense/problem.hpp>
#include <sense/transfer.hpp>

#include "ncs_util.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <random>
#include <set>

namespace sense {
namespace {

using test::constant;
using test::expand;
using test::registry;

struct Plant {
  PlantModel model;
  ExplicitSystem explicit_form;
  std::vector<bool> in_set;
  Grid xg, ug;
};

// A random plant: some states removed (no transitions in or out).
Plant random_plant(std::mt19937_64& rng, std::vector<std::uint64_t> x_axes, std::vector<std::uint64_t> u_axes) {
  const Grid xg = test::box_grid(x_axes), ug = test::box_grid(u_axes);
  const std::uint64_t ns = xg.points(), nu = ug.points();
  std::vector<bool> in_set(ns, true);
  for (std::uint64_t s = 0; s < ns; ++s) in_set[s] = rng() % 6 != 0;
  std::vector<Transition> t;
  for (std::uint64_t s = 0; s < ns; ++s) {
    if (!in_set[s]) continue;
    for (std::uint64_t a = 0; a < nu; ++a) {
      const int k = static_cast<int>(rng() % 3);
      for (int i = 0; i < k; ++i) {
        const std::uint64_t target = rng() % ns;
        if (in_set[target]) t.push_back({s, a, target});
      }
    }
  }
  ExplicitSystem sys = ExplicitSystem::from_transitions(ns, nu, t);
  const auto layout = plant_layout(xg, ug, Context::get());
  Set states = Set::empty(layout, {{0, Copy::current}});
  std::vector<std::uint64_t> idx(xg.dimension());
  for (std::uint64_t s = 0; s < ns; ++s) {
    if (!in_set[s]) continue;
    xg.unflat(s, idx);
    states = states | Set::point(layout, {{0, Copy::current}}, idx);
  }
  return Plant{PlantModel{layout, sys.to_relation(layout, 0, 1, 0), states, {}, 1.0, nullptr, nullptr, nullptr}, sys,
               in_set, xg, ug};
}

// ---- the explicit NCS, from DESIGN.md 4.1 / 4.2, written out by hand ----

struct NcsState {
  std::vector<std::uint64_t> x;  // flat plant states x1..xN (0 where q)
  std::vector<std::uint64_t> q;  // flags of x2..xN
  std::vector<std::uint64_t> dsc, dca;  // delay codes
  std::vector<std::uint64_t> u;  // flat inputs u1..uM
};

// The element of the model's full space (state slots, a, next state slots) of one transition.
Element encode(const Plant& p, const NcsState& s, std::uint64_t a, const NcsState& t) {
  Element e;
  auto put = [&](const NcsState& st) {
    std::vector<std::uint64_t> idx(p.xg.dimension());
    for (std::uint64_t x : st.x) {
      p.xg.unflat(x, idx);
      e.insert(e.end(), idx.begin(), idx.end());
    }
    e.insert(e.end(), st.q.begin(), st.q.end());
    e.insert(e.end(), st.dsc.begin(), st.dsc.end());
    e.insert(e.end(), st.dca.begin(), st.dca.end());
    std::vector<std::uint64_t> uidx(p.ug.dimension());
    for (std::uint64_t u : st.u) {
      p.ug.unflat(u, uidx);
      e.insert(e.end(), uidx.begin(), uidx.end());
    }
  };
  put(s);
  std::vector<std::uint64_t> aidx(p.ug.dimension());
  p.ug.unflat(a, aidx);
  e.insert(e.end(), aidx.begin(), aidx.end());
  put(t);
  return e;
}

bool linked(const Plant& p, std::uint64_t older, std::uint64_t newer) {
  for (std::uint64_t a = 0; a < p.ug.points(); ++a) {
    for (std::uint64_t t : p.explicit_form.successors(older, a)) {
      if (t == newer) return true;
    }
  }
  return false;
}

std::set<Element> explicit_ncs(const Plant& p, DelayBounds d, std::optional<std::uint64_t> u0) {
  const std::size_t n = static_cast<std::size_t>(d.sc_max), m = static_cast<std::size_t>(d.ca_max);
  const std::uint64_t sc_vals = static_cast<std::uint64_t>(d.sc_max - d.sc_min + 1);
  const std::uint64_t ca_vals = static_cast<std::uint64_t>(d.ca_max - d.ca_min + 1);
  const std::uint64_t ns = p.xg.points(), nu = p.ug.points();
  std::set<Element> out;
  // Every valid state: filled prefix of length k, a coherent chain, then q.
  std::vector<NcsState> states;
  std::function<void(NcsState&, std::size_t, std::size_t)> chains = [&](NcsState& s, std::size_t i, std::size_t k) {
    if (i == k) {
      for (std::size_t j = k; j < n; ++j) s.x[j] = 0;
      for (std::size_t j = 1; j < n; ++j) s.q[j - 1] = j >= k ? 1 : 0;
      states.push_back(s);
      return;
    }
    for (std::uint64_t x = 0; x < ns; ++x) {
      if (i == 0 ? !p.in_set[x] : !linked(p, x, s.x[i - 1])) continue;
      s.x[i] = x;
      chains(s, i + 1, k);
    }
  };
  for (std::size_t k = 1; k <= n; ++k) {
    NcsState s;
    s.x.assign(n, 0);
    s.q.assign(n - 1, 0);
    chains(s, 0, k);
  }
  // Times every combination of buffered inputs and delay codes.
  auto for_each_vector = [](std::size_t len, std::uint64_t base,
                            const std::function<void(const std::vector<std::uint64_t>&)>& f) {
    std::vector<std::uint64_t> v(len, 0);
    while (true) {
      f(v);
      std::size_t i = 0;
      while (i < len && v[i] + 1 == base) v[i++] = 0;
      if (i == len) break;
      ++v[i];
    }
  };
  for (const NcsState& base : states) {
    for_each_vector(m, nu, [&](const std::vector<std::uint64_t>& u) {
      for_each_vector(sc_vals > 1 ? n : 0, sc_vals, [&](const std::vector<std::uint64_t>& dsc) {
        for_each_vector(ca_vals > 1 ? m : 0, ca_vals, [&](const std::vector<std::uint64_t>& dca) {
          NcsState s = base;
          s.u = u;
          s.dsc = dsc;
          s.dca = dca;
          // i* = min{ i in [ca_min, ca_max] : N̂_i <= i }
          std::size_t applied = m;
          for (int i = d.ca_min; i <= d.ca_max; ++i) {
            const std::uint64_t delay = dca.empty()
                ? static_cast<std::uint64_t>(d.ca_max)
                : static_cast<std::uint64_t>(d.ca_min) + dca[static_cast<std::size_t>(i - 1)];
            if (delay <= static_cast<std::uint64_t>(i)) {
              applied = static_cast<std::size_t>(i);
              break;
            }
          }
          const bool no_measurement = n > 1 && s.q[n - 2] == 1;
          for (std::uint64_t a = 0; a < nu; ++a) {
            if (no_measurement && u0 && a != *u0) continue;
            for (std::uint64_t next : p.explicit_form.successors(s.x[0], u[applied - 1])) {
              for_each_vector(sc_vals > 1 ? 1 : 0, sc_vals, [&](const std::vector<std::uint64_t>& new_dsc) {
                for_each_vector(ca_vals > 1 ? 1 : 0, ca_vals, [&](const std::vector<std::uint64_t>& new_dca) {
                  NcsState t;
                  t.x.push_back(next);
                  t.x.insert(t.x.end(), s.x.begin(), s.x.end() - 1);
                  if (n > 1) {
                    t.q.push_back(0);
                    t.q.insert(t.q.end(), s.q.begin(), s.q.end() - 1);
                  }
                  if (!dsc.empty()) {
                    t.dsc = new_dsc;
                    t.dsc.insert(t.dsc.end(), dsc.begin(), dsc.end() - 1);
                  }
                  if (!dca.empty()) {
                    t.dca = new_dca;
                    t.dca.insert(t.dca.end(), dca.begin(), dca.end() - 1);
                  }
                  t.u.push_back(a);
                  t.u.insert(t.u.end(), u.begin(), u.end() - 1);
                  out.insert(encode(p, s, a, t));
                });
              });
            }
          }
        });
      });
    });
  }
  return out;
}

std::set<Element> symbolic(const NcsModel& m) {
  const auto elements = Set(m.layout, m.full_space(), m.monolithic()).elements();
  return {elements.begin(), elements.end()};
}

TEST(Ncs, ProlongedAgreesWithTheExplicitConstruction) {
  std::mt19937_64 rng(44);
  int rounds = 0;
  std::size_t total = 0;
  for (const auto& [n, m] : std::vector<std::pair<int, int>>{{1, 1}, {2, 1}, {1, 2}, {2, 2}, {3, 1}, {3, 2}, {2, 3}}) {
    for (int variant = 0; variant < 3; ++variant) {
      const Plant p = random_plant(rng, variant == 2 ? std::vector<std::uint64_t>{3, 2} : std::vector<std::uint64_t>{5},
                                   {variant == 1 ? std::uint64_t{3} : std::uint64_t{2}});
      const std::optional<std::uint64_t> u0 = variant == 0 ? std::nullopt : std::optional<std::uint64_t>(1);
      std::optional<std::vector<std::uint64_t>> u0_idx;
      if (u0) u0_idx = std::vector<std::uint64_t>{1};
      const NcsModel model = expand(p.model, "prolonged", constant(n, m), u0_idx);
      const auto expected = explicit_ncs(p, constant(n, m), u0);
      ASSERT_EQ(symbolic(model), expected) << "(N, M) = (" << n << ", " << m << "), variant " << variant;
      ASSERT_TRUE(model.transition_count.has_value());  // counted on the explicit plant graph
      EXPECT_EQ(model.transitions(), expected.size());
      EXPECT_EQ(model.transitions_symbolic(), expected.size());
      EXPECT_EQ(model.states(), model.states_symbolic());
      EXPECT_EQ(model.relation().count(), expected.size());
      ++rounds;
      total += expected.size();
    }
  }
  EXPECT_EQ(rounds, 21);
  EXPECT_GT(total, 2000u) << "the random models are too small to mean much";
}

TEST(Ncs, TimeVaryingAgreesWithTheExplicitConstruction) {
  std::mt19937_64 rng(45);
  for (const DelayBounds d : {DelayBounds{1, 2, 1, 1}, DelayBounds{1, 1, 1, 2}, DelayBounds{1, 2, 1, 2},
                              DelayBounds{2, 2, 1, 3}, DelayBounds{1, 3, 2, 2}}) {
    const Plant p = random_plant(rng, {4}, {2});
    const NcsModel model = expand(p.model, "time_varying", d, std::vector<std::uint64_t>{0});
    const auto expected = explicit_ncs(p, d, 0);
    ASSERT_EQ(symbolic(model), expected) << d.sc_min << ":" << d.sc_max << "," << d.ca_min << ":" << d.ca_max;
    EXPECT_GT(expected.size(), 50u);
    ASSERT_TRUE(model.transition_count.has_value());  // chain sums, times the delay codes
    EXPECT_EQ(model.transitions(), expected.size());
    EXPECT_EQ(model.transitions_symbolic(), expected.size());
    EXPECT_EQ(model.states(), model.states_symbolic());
  }
}

TEST(Ncs, TimeVaryingWithEqualBoundsIsProlonged) {
  std::mt19937_64 rng(46);
  for (const auto& [n, m] : std::vector<std::pair<int, int>>{{1, 1}, {2, 2}, {3, 2}, {2, 4}}) {
    const Plant p = random_plant(rng, {3, 3}, {3});
    const NcsModel a = expand(p.model, "prolonged", constant(n, m), std::vector<std::uint64_t>{2});
    const NcsModel b = expand(p.model, "time_varying", constant(n, m), std::vector<std::uint64_t>{2});
    ASSERT_TRUE(a.layout->same_structure(*b.layout));
    std::vector<std::pair<SlotRef, SlotRef>> same;
    for (std::size_t s = 0; s < a.layout->slots().size(); ++s) {
      same.push_back({{s, Copy::current}, {s, Copy::current}});
      if (a.layout->slot(s).primed) same.push_back({{s, Copy::next}, {s, Copy::next}});
    }
    EXPECT_EQ(transfer(b.valid(), *b.layout, *a.layout, same), a.valid());
    EXPECT_EQ(transfer(b.step, *b.layout, *a.layout, same), a.step);
    EXPECT_EQ(a.transitions(), b.transitions());
    EXPECT_EQ(a.states(), b.states());
  }
}

// SENSE's count (sense-reference.md 2.6): 2^(Bu M) 1'A^(N-1)d + sum_c [c = N-1 or s0] e0'A^c d.
Count sense_formula(const Plant& p, int n, int m) {
  const std::uint64_t ns = p.xg.points();
  std::vector<Count> d(ns, 0);
  std::vector<std::vector<std::uint64_t>> adj(ns);
  for (std::uint64_t s = 0; s < ns; ++s) {
    std::set<std::uint64_t> targets;
    for (std::uint64_t a = 0; a < p.ug.points(); ++a) {
      const auto succ = p.explicit_form.successors(s, a);
      d[s] += succ.size();
      targets.insert(succ.begin(), succ.end());
    }
    adj[s].assign(targets.begin(), targets.end());
  }
  auto times_a = [&](const std::vector<Count>& v) {  // (A v)[s] = sum over s -> t of v[t]
    std::vector<Count> out(ns, 0);
    for (std::uint64_t s = 0; s < ns; ++s) {
      for (std::uint64_t t : adj[s]) out[s] += v[t];
    }
    return out;
  };
  std::vector<Count> w = d;
  for (int k = 1; k < n; ++k) w = times_a(w);
  Count total = 0;
  for (const Count& c : w) total += c;
  total *= Count(1) << (p.ug.total_bits() * m);
  const bool s0 = std::find(adj[0].begin(), adj[0].end(), 0) != adj[0].end();
  std::vector<Count> path = d;
  for (int c = 0; c < n; ++c) {
    if (c == n - 1 || s0) total += path[0];
    path = times_a(path);
  }
  return total;
}

TEST(Ncs, SenseCompatibleCountsFollowSensesFormula) {
  std::mt19937_64 rng(47);
  for (const auto& [n, m] : std::vector<std::pair<int, int>>{{1, 1}, {2, 2}, {3, 2}, {2, 3}, {4, 1}}) {
    for (int variant = 0; variant < 3; ++variant) {
      Plant p = random_plant(rng, {5}, {3});
      if (variant == 1) {  // make sure cell 0 has a self-loop (s0), as in DI
        std::vector<Transition> t;
        for (std::uint64_t s = 0; s < p.xg.points(); ++s)
          for (std::uint64_t a = 0; a < p.ug.points(); ++a)
            for (std::uint64_t x : p.explicit_form.successors(s, a)) t.push_back({s, a, x});
        t.push_back({0, 0, 0});
        p.in_set[0] = true;
        p.explicit_form = ExplicitSystem::from_transitions(p.xg.points(), p.ug.points(), t);
        p.model.transitions = p.explicit_form.to_relation(p.model.layout, 0, 1, 0);
      }
      const NcsModel model =
          expand(p.model, "prolonged", constant(n, m), std::nullopt, {{"compat", std::string("sense")}});
      EXPECT_TRUE(model.raw_codes);
      const Count expected = sense_formula(p, n, m);
      EXPECT_EQ(model.transitions(), expected) << n << "," << m << " variant " << variant;
      EXPECT_EQ(model.transitions_symbolic(), expected) << n << "," << m << " variant " << variant;
      EXPECT_EQ(count_assignments(model.monolithic(), model.layout->vars(model.full_space())), expected);
    }
  }
}

TEST(Ncs, SenseCountsOfTheDoubleIntegratorRowOfThePaper) {
  const Problem problem = load_problem(std::string(SENSE_EXAMPLES_DIR) + "/di.toml");
  const auto plant = make_plant(problem, registry());
  const PlantAbstraction a =
      abstract_plant(*plant, problem.states, problem.inputs, removed_cells(problem), {}, Context::get());
  const PlantModel pm = sense::plant_model_of(a, problem.sampling.tau);
  const std::vector<std::tuple<int, int, std::uint64_t>> table = {
      {2, 2, 14096}, {2, 3, 56336},  {2, 4, 225296},  {2, 5, 901136}, {3, 2, 22832},
      {3, 3, 91184}, {3, 4, 364592}, {3, 5, 1458224}, {4, 2, 38340},  {4, 3, 152964}};
  for (const auto& [n, m, count] : table) {
    const NcsModel model = expand(pm, "prolonged", constant(n, m), std::nullopt, {{"compat", std::string("sense")}});
    EXPECT_EQ(model.transitions(), count) << "(" << n << ", " << m << ")";
  }
}

TEST(Ncs, LiftedSetsAndInitialStates) {
  std::mt19937_64 rng(48);
  const Plant p = random_plant(rng, {6}, {2});
  const NcsModel model = expand(p.model, "prolonged", constant(3, 2), std::vector<std::uint64_t>{1});
  const std::uint64_t lo[] = {1}, hi[] = {2};
  const Set target = Set::box(p.model.layout, {{0, Copy::current}}, lo, hi);
  const Set lifted = model.lift(target);
  EXPECT_EQ(lifted.space(), (Space{{model.plant_state, Copy::current}}));
  EXPECT_EQ(lifted.count(), 2);
  // The NCS states it stands for: those of C with x1 in the target; with the others, all of C.
  const Set c(model.layout, model.state_space(), model.valid());
  const Set inside = c.product(lifted), outside = c.product(model.lift(target.complement()));
  EXPECT_EQ(inside.count() + outside.count(), model.states());
  EXPECT_TRUE((inside.function() & outside.function()) == bddfalse);
  // The initial state (x0, q, q, u0, u0) is valid when x0 is a state.
  std::uint64_t x0 = 0;
  while (!p.in_set[x0]) ++x0;
  const Set init = model.initial({x0}, {1});
  EXPECT_EQ(init.count(), 1);
}

// The partitioned pre equals the monolithic controllable predecessor.
TEST(Ncs, PartitionedPreEqualsTheMonolithicOne) {
  std::mt19937_64 rng(51);
  int nonempty = 0;
  for (const auto& [rule, d] : std::vector<std::pair<std::string, DelayBounds>>{{"prolonged", constant(1, 1)},
                                                                                {"prolonged", constant(2, 2)},
                                                                                {"prolonged", constant(3, 2)},
                                                                                {"prolonged", constant(2, 3)},
                                                                                {"time_varying", {1, 2, 1, 2}}}) {
    for (int round = 0; round < 4; ++round) {
      const Plant p = random_plant(rng, {4, 2}, {2});
      const NcsModel m = expand(p.model, rule, d, std::vector<std::uint64_t>{1});
      const Relation r = m.relation();
      // A random target set of NCS states: C and a random set of x1 values.
      Set targets = Set::empty(p.model.layout, {{0, Copy::current}});
      std::vector<std::uint64_t> idx(2);
      for (std::uint64_t x = 0; x < p.xg.points(); ++x) {
        if (rng() % 2) continue;
        p.xg.unflat(x, idx);
        targets = targets | Set::point(p.model.layout, {{0, Copy::current}}, idx);
      }
      const Set z = Set(m.layout, m.state_space(), m.valid()).product(m.lift(targets));
      const Set zs(m.layout, m.state_space(), z.function());
      // Monolithic: some successor, and every successor in Z.
      std::vector<std::pair<SlotRef, SlotRef>> to_next;
      for (std::size_t s : m.state) to_next.push_back({{s, Copy::current}, {s, Copy::next}});
      const bdd z_next = m.layout->renaming(to_next).apply(zs.function());
      Space next;
      for (std::size_t s : m.state) next.push_back({s, Copy::next});
      const bdd cube = m.layout->cube(next);
      const bdd expected = bdd_exist(r.function(), cube) & bdd_appall(r.function(), z_next, bddop_imp, cube);
      const Set got = m.pre_pairs(zs);
      EXPECT_EQ(got.function(), Set(m.layout, m.pair_space(), expected).function()) << rule << " round " << round;
      nonempty += !got.is_empty();
    }
  }
  EXPECT_GT(nonempty, 10);
}

TEST(Ncs, ArchiveRoundTripAndKindChecks) {
  std::mt19937_64 rng(50);
  const Plant p = random_plant(rng, {5}, {2});
  const NcsModel model = expand(p.model, "prolonged", constant(3, 2), std::vector<std::uint64_t>{1});
  const Archive a =
      decode_archive(encode_archive(ncs_archive(model, nlohmann::json::object(), {})), "m", Context::get());
  const NcsModel back = ncs_model_from(a);
  EXPECT_EQ(back.valid_parts.size(), model.valid_parts.size());
  EXPECT_EQ(back.transitions_symbolic(), model.transitions());
  EXPECT_EQ(back.states_symbolic(), model.states());
  // A plant file where an NCS file is expected, and the other way round.
  Archive plant;
  plant.layout = p.model.layout;
  plant.metadata.kind = ArtifactKind::plant;
  plant.payloads.push_back({"transitions", p.model.transitions.as_set()});
  plant.payloads.push_back({"states", p.model.states});
  EXPECT_THROW(ncs_model_from(plant), Error);
  EXPECT_THROW(plant_model_from(a), Error);
  EXPECT_NO_THROW(plant_model_from(plant));
}

// The axis order changes the variable order only: the same relation, and files keep it.
TEST(Ncs, AnAxisOrderKeepsTheModel) {
  std::mt19937_64 rng(51);
  for (const char* rule : {"prolonged", "time_varying"}) {
    const Plant p = random_plant(rng, {3, 2}, {2, 2});
    const DelayBounds d = std::string(rule) == "prolonged" ? constant(2, 2) : DelayBounds{1, 2, 1, 2};
    const NcsModel plain =
        expand(p.model, rule, d, std::vector<std::uint64_t>{1, 0}, {{"order", std::string("interleaved")}});
    const NcsModel swapped = expand(p.model, rule, d, std::vector<std::uint64_t>{1, 0},
                                    {{"order", std::string("interleaved")}, {"axis_order", std::string("1,0")}});
    ASSERT_EQ(swapped.layout->axis_orders().size(), 1u) << rule;
    EXPECT_NE(swapped.layout->variables(), plain.layout->variables()) << rule;
    EXPECT_EQ(swapped.transitions_symbolic(), plain.transitions_symbolic()) << rule;
    EXPECT_EQ(swapped.states_symbolic(), plain.states_symbolic()) << rule;
    EXPECT_EQ(symbolic(swapped), symbolic(plain)) << rule;
    const Archive a =
        decode_archive(encode_archive(ncs_archive(swapped, nlohmann::json::object(), {})), "m", Context::get());
    EXPECT_EQ(a.layout->axis_orders(), swapped.layout->axis_orders());
    EXPECT_EQ(ncs_model_from(a).transitions_symbolic(), plain.transitions_symbolic());
  }
  const Plant p = random_plant(rng, {3, 2}, {2});
  EXPECT_THROW(expand(p.model, "prolonged", constant(2, 2), std::nullopt, {{"axis_order", std::string("0,0")}}), Error);
  EXPECT_THROW(expand(p.model, "prolonged", constant(2, 2), std::nullopt, {{"axis_order", std::string("0,1,2")}}),
               Error);
  EXPECT_THROW(expand(p.model, "prolonged", constant(2, 2), std::nullopt, {{"axis_order", std::string("x,y")}}), Error);
}

TEST(Ncs, BadDelayBoundsAndOptions) {
  std::mt19937_64 rng(49);
  const Plant p = random_plant(rng, {4}, {2});
  EXPECT_THROW(expand(p.model, "prolonged", {1, 2, 2, 2}), Error);
  EXPECT_THROW(expand(p.model, "prolonged", constant(2, 2), std::nullopt, {{"compat", std::string("scots")}}), Error);
  EXPECT_THROW(expand(p.model, "prolonged", constant(2, 2), std::nullopt, {{"speed", 1.0}}), Error);
  // Beyond BuDDy's variable limit: refused before anything is built.
  try {
    expand(p.model, "prolonged", constant(1, 2000000));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("BDD variables"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sense
