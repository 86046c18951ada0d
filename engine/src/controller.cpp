#include <sense/controller.hpp>
#include <sense/error.hpp>
#include <sense/memory.hpp>
#include <sense/transfer.hpp>

#include "detail/bdd_walk.hpp"
#include "detail/space_codec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace sense {

Space Controller::pair_space() const {
  Space s = state;
  s.push_back({input, Copy::current});
  return s;
}

std::size_t Controller::effective_mode(const Element& s, std::size_t mode) const {
  if (mode >= modes.size())
    throw Error(fmt::format("mode {} does not exist (the controller has {})", mode, modes.size()));
  const Set advance(layout, state, modes[mode].advance & domain);
  return advance.contains(s) ? (mode + 1) % modes.size() : mode;
}

std::vector<Element> Controller::actions(const Element& s, std::size_t mode) const {
  if (mode >= modes.size())
    throw Error(fmt::format("mode {} does not exist (the controller has {})", mode, modes.size()));
  const bdd at = Set::point(layout, state, s).function() & domain;
  const bdd inputs = bdd_exist(modes[mode].pairs & at, layout->cube(state));
  return Set(layout, {{input, Copy::current}}, inputs).elements();
}

Count Controller::domain_size() const { return Set(layout, state, domain).count(); }

namespace {

std::string mode_payload(std::size_t k) { return fmt::format("mode:{}", k); }
std::string advance_payload(std::size_t k) { return fmt::format("advance:{}", k); }

}  // namespace

Archive controller_archive(const Controller& c) {
  Archive a;
  a.layout = c.layout;
  a.metadata.kind = ArtifactKind::controller;
  a.metadata.spec = c.spec;
  a.metadata.rule = c.ncs.rule;
  a.metadata.tau = c.tau;
  a.metadata.delays = c.ncs.delays;
  a.metadata.extra = c.provenance;
  a.metadata.extra["ncs"] = c.ncs.to_json(*c.layout);
  nlohmann::json modes = nlohmann::json::array();
  for (const ControllerMode& m : c.modes) modes.push_back({{"target", m.target}});
  auto names = [](const std::vector<std::pair<std::string, Set>>& sets) {
    nlohmann::json n = nlohmann::json::array();
    for (const auto& [name, set] : sets) n.push_back(name);
    return n;
  };
  const Acceptance& sp = c.acceptance;
  a.metadata.extra["controller"] = {{"modes", modes},
                                    {"policy", c.policy},
                                    {"acceptance",
                                     {{"goal", to_string(sp.goal)},
                                      {"targets", names(sp.targets)},
                                      {"avoid", names(sp.avoid)},
                                      {"safe", sp.safe ? nlohmann::json(sp.safe->first) : nlohmann::json()}}}};
  if (sp.automaton) {
    a.metadata.extra["controller"]["acceptance"]["automaton"] = {{"formula", sp.automaton->formula},
                                                                 {"hoa", sp.automaton->hoa},
                                                                 {"reading", sp.automaton->reading},
                                                                 {"propositions", names(sp.automaton->propositions)}};
    for (std::size_t i = 0; i < sp.automaton->propositions.size(); ++i)
      a.payloads.push_back({fmt::format("proposition:{}", i), sp.automaton->propositions[i].second});
  }
  a.payloads.push_back({"domain", Set(c.layout, c.state, c.domain)});
  for (std::size_t k = 0; k < c.modes.size(); ++k) {
    a.payloads.push_back({mode_payload(k), Set(c.layout, c.pair_space(), c.modes[k].pairs)});
    a.payloads.push_back({advance_payload(k), Set(c.layout, c.state, c.modes[k].advance)});
  }
  for (std::size_t i = 0; i < sp.targets.size(); ++i)
    a.payloads.push_back({fmt::format("target:{}", i), sp.targets[i].second});
  for (std::size_t i = 0; i < sp.avoid.size(); ++i)
    a.payloads.push_back({fmt::format("avoid:{}", i), sp.avoid[i].second});
  if (sp.safe) a.payloads.push_back({"safe", sp.safe->second});
  for (const auto& [name, set] : c.sets) a.payloads.push_back({"set:" + name, set});
  return a;
}

Controller controller_from(const Archive& a) {
  if (a.metadata.kind != ArtifactKind::controller) {
    throw Error(
        fmt::format("expected a controller (kind controller), got a file of kind {}", to_string(a.metadata.kind)));
  }
  Controller c;
  c.layout = a.layout;
  c.spec = a.metadata.spec;
  c.tau = a.metadata.tau;
  c.provenance = a.metadata.extra;
  const std::string source = a.source.empty() ? std::string("the file") : fmt::format("'{}'", a.source);
  if (!a.metadata.extra.contains("ncs")) throw Error(fmt::format("{} is corrupted: it has no NCS description", source));
  try {
    c.ncs = NcsStructure::from_json(a.metadata.extra["ncs"], *a.layout, a.metadata.delays, a.metadata.rule);
  } catch (const Error& e) {
    if (e.category() != ErrorCategory::input) throw;
    throw Error(fmt::format("{} is corrupted: its NCS description is invalid: {}", source, e.what()));
  }
  try {
    c.provenance.erase("ncs");
    c.provenance.erase("controller");
    for (std::size_t s : c.ncs.state) c.state.push_back({s, Copy::current});
    c.input = c.ncs.input;
    const nlohmann::json& meta = a.metadata.extra.at("controller");
    c.policy = meta.at("policy").get<std::string>();
    const nlohmann::json& modes = meta.at("modes");
    if (!modes.is_array() || modes.empty()) throw Error("the controller lists no modes");
    for (std::size_t k = 0; k < modes.size(); ++k) {
      c.modes.push_back({modes[k].at("target").get<std::string>(), a.at(mode_payload(k)).set.function(),
                         a.at(advance_payload(k)).set.function()});
    }
    // "specification" with a "kind": files before acceptance conditions.
    const bool earlier = !meta.contains("acceptance");
    const nlohmann::json& sp = earlier ? meta.at("specification") : meta.at("acceptance");
    c.acceptance.goal = acceptance_goal_from(sp.at(earlier ? "kind" : "goal").get<std::string>());
    for (std::size_t i = 0; i < sp.at("targets").size(); ++i) {
      c.acceptance.targets.emplace_back(sp["targets"][i].get<std::string>(), a.at(fmt::format("target:{}", i)).set);
    }
    for (std::size_t i = 0; i < sp.at("avoid").size(); ++i) {
      c.acceptance.avoid.emplace_back(sp["avoid"][i].get<std::string>(), a.at(fmt::format("avoid:{}", i)).set);
    }
    if (!sp.at("safe").is_null()) c.acceptance.safe.emplace(sp["safe"].get<std::string>(), a.at("safe").set);
    if (sp.contains("automaton")) {
      const nlohmann::json& au = sp["automaton"];
      Acceptance::Automaton automaton{au.at("formula").get<std::string>(),
                                      au.at("hoa").get<std::string>(),
                                      au.at("reading").get<std::string>(),
                                      {}};
      for (std::size_t i = 0; i < au.at("propositions").size(); ++i) {
        automaton.propositions.emplace_back(au["propositions"][i].get<std::string>(),
                                            a.at(fmt::format("proposition:{}", i)).set);
      }
      c.acceptance.automaton = std::move(automaton);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("the controller description of the file is malformed ({})", e.what()));
  }
  c.domain = a.at("domain").set.function();
  for (const Payload& p : a.payloads) {
    if (p.name.rfind("set:", 0) == 0) c.sets.emplace_back(p.name.substr(4), p.set);
  }
  return c;
}

Controller rebase(const Controller& c, std::shared_ptr<const Layout> to) {
  if (c.layout == to) return c;
  if (!c.layout->same_structure(*to)) {
    throw Error("the controller was not synthesized for this model (their slots, grids or variable orders differ)");
  }
  std::vector<std::pair<SlotRef, SlotRef>> map;
  for (std::size_t i = 0; i < to->slots().size(); ++i) {
    map.push_back({{i, Copy::current}, {i, Copy::current}});
    if (to->slot(i).primed) map.push_back({{i, Copy::next}, {i, Copy::next}});
  }
  auto move = [&](const bdd& f) { return transfer(f, *c.layout, *to, map); };
  auto move_set = [&](const Set& s) { return Set(to, s.space(), move(s.function())); };
  Controller out = c;
  out.layout = to;
  out.domain = move(c.domain);
  for (ControllerMode& m : out.modes) {
    m.pairs = move(m.pairs);
    m.advance = move(m.advance);
  }
  for (auto& [name, set] : out.acceptance.targets) set = move_set(set);
  for (auto& [name, set] : out.acceptance.avoid) set = move_set(set);
  if (out.acceptance.safe) out.acceptance.safe->second = move_set(out.acceptance.safe->second);
  if (out.acceptance.automaton) {
    for (auto& [name, set] : out.acceptance.automaton->propositions) set = move_set(set);
  }
  for (auto& [name, set] : out.sets) set = move_set(set);
  return out;
}

DeterminizationPolicy determinization_policy_from(std::string_view name) {
  if (name == "first") return DeterminizationPolicy::first;
  if (name == "last") return DeterminizationPolicy::last;
  if (name == "min") return DeterminizationPolicy::min;
  if (name == "max") return DeterminizationPolicy::max;
  if (name == "random") return DeterminizationPolicy::random;
  throw Error(fmt::format("unknown determinisation policy '{}' (first, last, min, max, random)", name),
              ErrorCategory::usage);
}

std::string_view to_string(DeterminizationPolicy p) {
  switch (p) {
    case DeterminizationPolicy::first: return "first";
    case DeterminizationPolicy::last: return "last";
    case DeterminizationPolicy::min: return "min";
    case DeterminizationPolicy::max: return "max";
    case DeterminizationPolicy::random: return "random";
  }
  return "unknown";
}

namespace {

// Keeps, per state, the pairs whose action is lexicographically least (or
// greatest) in index order: bit by bit from axis 0's most significant bit,
// prefer 0 (1) wherever some admissible action of the state has it.
bdd extreme_by_index(const Controller& c, const bdd& pairs, bool least) {
  const Slot& slot = c.layout->slot(c.input);
  const bdd input_cube = c.layout->cube({{c.input, Copy::current}});
  bdd k = pairs;
  for (const Domain& d : slot.domains) {
    for (int j = d.bits - 1; j >= 0; --j) {
      const bdd v = bdd_ithvar(d.current[static_cast<std::size_t>(j)]);
      const bdd preferred = k & (least ? !v : v);
      k = preferred | (k & !bdd_exist(preferred, input_cube));
    }
  }
  return k;
}

// Keeps, per state, the first admissible action in `ranking`.
bdd first_in_ranking(const Controller& c, const bdd& pairs, const std::vector<Element>& ranking) {
  const bdd input_cube = c.layout->cube({{c.input, Copy::current}});
  bdd chosen = bddfalse, covered = bddfalse;
  for (const Element& a : ranking) {
    const bdd take = pairs & c.layout->point({c.input, Copy::current}, a) & !covered;
    if (take == bddfalse) continue;
    chosen |= take;
    covered |= bdd_exist(take, input_cube);
  }
  return chosen;
}

bdd random_choice(const Controller& c, const bdd& pairs, std::mt19937_64& rng) {
  const detail::SpaceCodec codec(*c.layout, c.pair_space());
  const std::vector<int>& vars = codec.sorted_vars();
  if (vars.size() > 128) {
    throw Error(
        fmt::format("random determinisation enumerates the controller and supports up to 128 BDD variables of "
                    "state and action (this one has {}); use first, last, min or max",
                    vars.size()));
  }
  const Count n = Set(c.layout, c.pair_space(), pairs).count();
  const double count = n.convert_to<double>();
  const double bytes = count * 2 * sizeof(detail::Key);
  require_memory(bytes, "the random determinisation of the controller");
  // Keys of the pairs, with the action's bits masked out to group by state.
  detail::Key action_mask = 0;
  const std::vector<int> action_vars = c.layout->vars({c.input, Copy::current});
  for (std::size_t i = 0; i < vars.size(); ++i) {
    if (std::find(action_vars.begin(), action_vars.end(), vars[i]) != action_vars.end()) {
      action_mask |= detail::Key{1} << (vars.size() - 1 - i);
    }
  }
  std::vector<detail::Key> keys;
  keys.reserve(static_cast<std::size_t>(count));
  detail::for_each_minterm(pairs, vars, [&](const std::vector<std::uint8_t>& bits) {
    detail::Key k = 0;
    for (std::uint8_t b : bits) k = (k << 1) | b;
    keys.push_back(k);
    return true;
  });
  std::sort(keys.begin(), keys.end(), [&](detail::Key x, detail::Key y) {
    const detail::Key sx = x & ~action_mask, sy = y & ~action_mask;
    return sx != sy ? sx < sy : x < y;
  });
  std::vector<detail::Key> chosen;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && (keys[j] & ~action_mask) == (keys[i] & ~action_mask)) ++j;
    chosen.push_back(keys[i + std::uniform_int_distribution<std::size_t>(0, j - i - 1)(rng)]);
    i = j;
  }
  std::sort(chosen.begin(), chosen.end());
  return detail::build_from_sorted_keys(chosen, vars);
}

}  // namespace

Controller determinize(const Controller& c, DeterminizationPolicy policy, std::uint64_t seed) {
  Controller out = c;
  out.policy = std::string(to_string(policy));
  if (policy == DeterminizationPolicy::random) out.policy += fmt::format(":{}", seed);
  std::vector<Element> ranking;
  if (policy == DeterminizationPolicy::min || policy == DeterminizationPolicy::max) {
    const Grid& grid = c.layout->slot(c.input).grid;
    if (grid.points_approx() > 1 << 20) {
      throw Error(fmt::format("min/max determinisation ranks every action; this input grid has {} points",
                              grid.points_approx()));
    }
    std::vector<std::pair<double, std::uint64_t>> norms;
    Element idx(grid.dimension());
    for (std::uint64_t a = 0; a < grid.points(); ++a) {
      grid.unflat(a, idx);
      double sq = 0;
      for (double v : grid.values_of(idx)) sq += v * v;
      norms.emplace_back(sq, a);
    }
    // Ties go to the first action in index order (lexicographic, axis 0 first).
    auto lex = [&](std::uint64_t x) {
      Element e(grid.dimension());
      grid.unflat(x, e);
      return e;
    };
    std::stable_sort(norms.begin(), norms.end(), [&](const auto& x, const auto& y) {
      if (x.first != y.first) return policy == DeterminizationPolicy::min ? x.first < y.first : x.first > y.first;
      return lex(x.second) < lex(y.second);
    });
    for (const auto& [sq, a] : norms) ranking.push_back(lex(a));
  }
  std::mt19937_64 rng(seed);
  for (ControllerMode& m : out.modes) {
    switch (policy) {
      case DeterminizationPolicy::first: m.pairs = extreme_by_index(c, m.pairs, true); break;
      case DeterminizationPolicy::last: m.pairs = extreme_by_index(c, m.pairs, false); break;
      case DeterminizationPolicy::min:
      case DeterminizationPolicy::max: m.pairs = first_in_ranking(c, m.pairs, ranking); break;
      case DeterminizationPolicy::random: m.pairs = random_choice(c, m.pairs & c.domain, rng); break;
    }
  }
  return out;
}

}  // namespace sense
