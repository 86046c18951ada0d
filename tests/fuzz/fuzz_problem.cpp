// The TOML problem reader (docs/fuzzing.md): parse_problem on any text, then
// what the stages read from an accepted problem before any abstraction: an
// expression plant's expressions (muparser), evaluated once at the first grid
// point, the obstacles' cells and the named sets' cell ranges on the state grid.
#include "fuzz_support.hpp"

#include <sense/grid.hpp>
#include <sense/problem.hpp>
#include <sense/plugin/options.hpp>
#include <sense/plugin/plant.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace {

// Grids the stages would allocate a flag per point of: beyond this the input
// is only parsed (a problem may well name a grid of 10^12 points).
constexpr double max_points = 1 << 16;
constexpr int max_substeps = 1000;  // RK4 steps of one evaluation (nint goes up to 10^6)

void evaluate(const sense::Problem& p) {
  const std::shared_ptr<sense::Plant> plant = sense::make_expression_plant(
      p.plant.expressions, p.states.dimension(), p.inputs.dimension(), p.sampling, p.file.string());
  plant->configure(p.sampling, sense::Options());
  if (p.sampling.nint > max_substeps) return;
  const sense::PlantEvaluatorPtr evaluator = plant->evaluator();
  std::vector<double> x, r, u, next(p.states.dimension());
  for (const sense::Axis& a : p.states.axes()) x.push_back(a.first), r.push_back(a.radius());
  for (const sense::Axis& a : p.inputs.axes()) u.push_back(a.first);
  evaluator->post(x.data(), u.data(), next.data());
  evaluator->radius_post(r.data(), u.data(), next.data());
}

void use(const sense::Problem& p) {
  if (p.plant.plugin.empty()) evaluate(p);
  // The cell ranges cells_of() makes its sets of (without a layout: BDD variables are never freed).
  for (const sense::NamedSet& s : p.sets) {
    for (const sense::Box& b : s.boxes) {
      for (std::size_t i = 0; i < b.intervals.size(); ++i)
        (void)p.states.cell_range(i, b.intervals[i].first, b.intervals[i].second, s.mode);
    }
  }
  if (p.states.points_approx() <= max_points) (void)sense::removed_cells(p);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  sense::fuzz::init_context();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sense::fuzz::run_input([&] { use(sense::parse_problem(sense::fuzz::text_of(data, size), "input.toml")); });
  return 0;
}
