#include "stages.hpp"
#include "cli.hpp"
#include "text.hpp"

#include <sense/error.hpp>

#include <fmt/format.h>

namespace sense::cli {
namespace {

using nlohmann::json;

std::string format_count(const json& j) {
  return j.is_string() ? j.get<std::string>() : std::to_string(j.get<std::uint64_t>());
}

}  // namespace

std::map<std::string, OptionValue> key_values(const std::vector<std::string>& given, const char* option) {
  std::map<std::string, OptionValue> out;
  for (const std::string& kv : given) {
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Error(fmt::format("{} '{}': expected KEY=VALUE", option, kv), ErrorCategory::usage);
    out[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  return out;
}

std::string abstract_table(const json& j) {
  const std::uint64_t removed = j.value("removed", std::uint64_t{0});
  std::vector<std::vector<std::string>> rows = {
      {"states",
       std::to_string(j.at("states").get<std::uint64_t>()) + (removed ? fmt::format(" ({} removed)", removed) : "")}};
  if (j.contains("shard")) {
    const json& s = j.at("shard");
    rows.push_back(
        {"shard",
         fmt::format("{}/{}: grid states {}..{}", s.at("index").get<unsigned>(), s.at("count").get<unsigned>(),
                     s.at("first_state").get<std::uint64_t>(), s.at("last_state").get<std::uint64_t>() - 1)});
  }
  if (j.contains("shards")) rows.push_back({"merged shards", std::to_string(j.at("shards").get<unsigned>())});
  const std::vector<std::vector<std::string>> rest = {
      {"inputs", std::to_string(j.at("inputs").get<std::uint64_t>())},
      {"pairs", std::to_string(j.at("pairs").get<std::uint64_t>())},
      {"transitions", format_count(j.at("transitions"))},
      {"deterministic", j.at("deterministic").get<bool>() ? "yes" : "no"},
      {"BDD nodes", std::to_string(j.at("bdd_nodes").get<std::uint64_t>())},
      {"threads", std::to_string(j.at("threads").get<unsigned>())},
      {"seconds",
       fmt::format("{:.3f} ({:.3f} boxes, {:.3f} BDD)", j.at("seconds").get<double>(),
                   j.at("seconds_explicit").get<double>(), j.at("seconds_bdd").get<double>())}};
  rows.insert(rows.end(), rest.begin(), rest.end());
  if (j.contains("seconds_merge"))
    rows.push_back({"merge seconds", fmt::format("{:.3f}", j.at("seconds_merge").get<double>())});
  return table(rows);
}

std::string expand_table(const json& j) {
  const auto& d = j.at("delays");
  std::vector<std::vector<std::string>> rows = {
      {"rule", j.at("rule").get<std::string>()},
      {"delays",
       fmt::format("sensor [{}, {}], actuator [{}, {}]", d["sc"][0].get<int>(), d["sc"][1].get<int>(),
                   d["ca"][0].get<int>(), d["ca"][1].get<int>())},
      {"states", format_count(j.at("states"))},
      {"transitions", format_count(j.at("transitions"))},
      {"BDD nodes",
       fmt::format("{} (C {} in {} parts, G {})", j.at("bdd_nodes").get<std::size_t>(),
                   j.at("nodes_valid").get<std::size_t>(), j.at("valid_parts").get<std::size_t>(),
                   j.at("nodes_step").get<std::size_t>())},
      {"BDD variables", std::to_string(j.at("bdd_variables").get<std::size_t>())},
      {"seconds", fmt::format("{:.3f}", j.at("seconds").get<double>())}};
  if (j.contains("transitions_sense"))
    rows.insert(rows.begin() + 4, {"SENSE's count", format_count(j.at("transitions_sense"))});
  if (j.contains("monolithic_nodes")) {
    rows.push_back({"monolithic",
                    fmt::format("{} nodes, {:.3f} s", j["monolithic_nodes"].get<std::size_t>(),
                                j["monolithic_seconds"].get<double>())});
  }
  return table(rows);
}

std::string synthesize_table(const json& j) {
  std::string init = "not given";
  if (!j.at("initial_winning").is_null()) init = j["initial_winning"].get<bool>() ? "winning" : "NOT winning";
  std::string targets;
  for (const auto& t : j.at("targets")) targets += (targets.empty() ? "" : ", ") + t.get<std::string>();
  return table({{"spec", j.at("spec").get<std::string>() + (targets.empty() ? "" : " (" + targets + ")")},
                {"winning states", format_count(j.at("winning_states"))},
                {"modes", std::to_string(j.at("modes").get<std::size_t>())},
                {"iterations",
                 fmt::format("{} ({} inner)", j.at("iterations").get<std::size_t>(),
                             j.at("inner_iterations").get<std::size_t>())},
                {"BDD nodes", std::to_string(j.at("bdd_nodes").get<std::size_t>())},
                {"initial state", init},
                {"seconds",
                 fmt::format("{:.3f} ({:.3f} in {} pre)", j.at("seconds").get<double>(),
                             j.at("pre_seconds").get<double>(), j.at("pre_calls").get<std::size_t>())}});
}

}  // namespace sense::cli
