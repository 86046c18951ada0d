// Engine benchmarks: building a plant-sized relation from its explicit form in
// bulk against one BDD insertion per transition (the SCOTS v0.2 way), exact
// counting, conversion back to the explicit form, and the .sense container.
#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/explicit_system.hpp>

#include <benchmark/benchmark.h>

#include <memory>

namespace {

using namespace sense;

struct Plant {
  std::shared_ptr<const Layout> layout;
  ExplicitSystem system;
};

// The robot of CASES.md 2/3 without obstacles: x' = x + u on an n x n arena,
// inputs {-1, 0, 1}^2, pairs leaving the arena dropped (deterministic).
const Plant& robot(std::uint64_t n) {
  static std::map<std::uint64_t, Plant> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  const Grid x = Grid::from_bounds(std::vector<double>{0, 0}, std::vector<double>{double(n - 1), double(n - 1)},
                                   std::vector<double>{1, 1});
  const Grid u = Grid::from_bounds(std::vector<double>{-1, -1}, std::vector<double>{1, 1}, std::vector<double>{1, 1});
  LayoutBuilder b;
  b.grid("X", x).grid("U", u).slot("x", "X", {"state", true}).slot("u", "U", {"input", false});
  Plant p;
  p.layout = b.build(Context::get());
  std::vector<Transition> t;
  for (std::uint64_t i = 0; i < n; ++i) {
    for (std::uint64_t j = 0; j < n; ++j) {
      for (int a = 0; a < 3; ++a) {
        for (int c = 0; c < 3; ++c) {
          const long ni = static_cast<long>(i) + a - 1, nj = static_cast<long>(j) + c - 1;
          if (ni < 0 || nj < 0 || ni >= static_cast<long>(n) || nj >= static_cast<long>(n)) continue;
          t.push_back({i + n * j, static_cast<std::uint64_t>(a + 3 * c),
                       static_cast<std::uint64_t>(ni) + n * static_cast<std::uint64_t>(nj)});
        }
      }
    }
  }
  p.system = ExplicitSystem::from_transitions(n * n, 9, std::move(t));
  return cache.emplace(n, std::move(p)).first->second;
}

void BM_BulkBuild(benchmark::State& state) {
  const Plant& p = robot(static_cast<std::uint64_t>(state.range(0)));
  for (auto _ : state) {
    const Relation r = p.system.to_relation(p.layout, 0, 1, 0);
    benchmark::DoNotOptimize(r.function().id());
  }
  state.counters["transitions"] = static_cast<double>(p.system.transitions());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(p.system.transitions()));
}
BENCHMARK(BM_BulkBuild)->Arg(64)->Arg(256)->Arg(1024)->Unit(benchmark::kMillisecond);

void BM_InsertOneByOne(benchmark::State& state) {
  const Plant& p = robot(static_cast<std::uint64_t>(state.range(0)));
  const Layout& l = *p.layout;
  const Grid& gx = l.slot(0).grid;
  const Grid& gu = l.slot(1).grid;
  for (auto _ : state) {
    bdd r = bddfalse;
    std::vector<std::uint64_t> xi(2), ui(2), ti(2);
    for (std::uint64_t s = 0; s < p.system.states(); ++s) {
      gx.unflat(s, xi);
      const bdd xs = l.point({0, Copy::current}, xi);
      for (std::uint64_t a = 0; a < 9; ++a) {
        gu.unflat(a, ui);
        const bdd pair = xs & l.point({1, Copy::current}, ui);
        for (std::uint64_t t : p.system.successors(s, a)) {
          gx.unflat(t, ti);
          r |= pair & l.point({0, Copy::next}, ti);
        }
      }
    }
    benchmark::DoNotOptimize(r.id());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(p.system.transitions()));
}
BENCHMARK(BM_InsertOneByOne)->Arg(64)->Arg(256)->Unit(benchmark::kMillisecond);

void BM_ExactCount(benchmark::State& state) {
  const Plant& p = robot(static_cast<std::uint64_t>(state.range(0)));
  const Relation r = p.system.to_relation(p.layout, 0, 1, 0);
  for (auto _ : state) benchmark::DoNotOptimize(r.count());
  state.counters["nodes"] = static_cast<double>(r.nodes());
}
BENCHMARK(BM_ExactCount)->Arg(64)->Arg(1024)->Unit(benchmark::kMicrosecond);

void BM_ToExplicit(benchmark::State& state) {
  const Plant& p = robot(static_cast<std::uint64_t>(state.range(0)));
  const Relation r = p.system.to_relation(p.layout, 0, 1, 0);
  for (auto _ : state) benchmark::DoNotOptimize(ExplicitSystem::from_relation(r).transitions());
}
BENCHMARK(BM_ToExplicit)->Arg(64)->Arg(256)->Unit(benchmark::kMillisecond);

void BM_ArchiveRoundTrip(benchmark::State& state) {
  const Plant& p = robot(static_cast<std::uint64_t>(state.range(0)));
  Archive a;
  a.layout = p.layout;
  a.metadata.kind = ArtifactKind::plant;
  a.payloads.push_back({"transitions", p.system.to_relation(p.layout, 0, 1, 0).as_set()});
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string encoded = encode_archive(a);
    bytes = encoded.size();
    benchmark::DoNotOptimize(decode_archive(encoded, "bench", Context::get()).payloads.size());
  }
  state.counters["file_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_ArchiveRoundTrip)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  ContextOptions options;
  options.initial_nodes = 1 << 22;
  Context::init(options);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
