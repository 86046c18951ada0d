#include <sense/plant_boxes.hpp>
#include <sense/plant_model.hpp>

#include <filesystem>

#include <limits>

namespace sense {

nlohmann::json abstraction_summary(const AbstractionStats& s) {
  const nlohmann::json transitions = count_to_json<nlohmann::json>(s.transitions);
  return {{"states", s.states},
          {"removed", s.removed},
          {"inputs", s.inputs},
          {"pairs", s.pairs},
          {"transitions", transitions},
          {"deterministic", s.deterministic},
          {"bdd_nodes", s.bdd_nodes},
          {"threads", s.threads},
          {"seconds_explicit", s.seconds_explicit},
          {"seconds_bdd", s.seconds_bdd},
          {"seconds", s.seconds}};
}

Archive plant_archive(const Problem& problem, const Plant& plant, const PlantAbstraction& a) {
  Archive archive;
  archive.layout = a.layout;
  Metadata& m = archive.metadata;
  m.kind = a.shard ? ArtifactKind::plant_shard : ArtifactKind::plant;
  m.tau = problem.sampling.tau;
  m.extra = {{"problem", problem.name},
             {"plant", problem.plant.plugin.empty() ? "expressions" : problem.plant.plugin},
             {"dynamics", plant.describe()},
             {"nint", problem.sampling.nint},
             {"abstraction", abstraction_summary(a.stats)}};
  if (problem.sampling.disturbed()) m.extra["disturbance"] = problem.sampling.disturbance;
  if (a.shard) {
    m.extra["shard"] = {{"index", a.shard->index},
                        {"count", a.shard->count},
                        {"first_state", a.range.first},
                        {"last_state", a.range.last}};
  }
  // simulate reads the plant's ODE from here (the plant file holds its abstraction only).
  if (!problem.file.empty()) m.extra["problem_file"] = std::filesystem::absolute(problem.file).string();
  archive.payloads.push_back({"transitions", a.transitions.as_set()});
  archive.payloads.push_back({"states", a.state_set});
  archive.payloads.push_back({"obstacles", a.state_set.complement()});
  if (a.boxes) archive.sections.push_back({"boxes", encode_boxes(*a.boxes)});
  for (const NamedSet& s : problem.sets) {
    archive.payloads.push_back({"set:" + s.name, cells_of(s, a.layout, {0, Copy::current})});
  }
  return archive;
}

}  // namespace sense
