// Compilation speed: each sample at the default grid (target ≤ 2 s on 2 cores), time vs grid
// nodes (tabulation only and the whole `compile` pipeline), the .dmap size per grid, and the
// cost against the number of obstacles on the benchmarks' own districts (city.hpp).
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <string>
#include <thread>

#include "city/city.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/compile.hpp"

using namespace diffeomap;

namespace {

const formats::Environment& sample(int which) {
  static const formats::Environment s1 =
      mapcompiler::load_environment(std::string(DIFFEOMAP_SAMPLES_DIR) + "/scenario1.geojson");
  static const formats::Environment s2 =
      mapcompiler::load_environment(std::string(DIFFEOMAP_SAMPLES_DIR) + "/scenario2.geojson");
  return which == 1 ? s1 : s2;
}

int threads() { return static_cast<int>(std::max(1u, std::min(8u, std::thread::hardware_concurrency()))); }

/// The whole `mapcompiler compile` pipeline (with its built-in verification), as the CLI runs it.
void BM_Compile(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  mapcompiler::CompileOptions o;
  o.tabulate.grid_n = static_cast<int>(state.range(1));
  o.tabulate.threads = threads();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const formats::DmapFile m = mapcompiler::compile_environment(sample(which), o);
    bytes = formats::serialize_dmap(m).size();
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
  state.counters["nodes"] = static_cast<double>(state.range(1)) * state.range(1);
  state.counters["threads"] = threads();
}
BENCHMARK(BM_Compile)
    ->ArgsProduct({{1, 2}, {128, 256, 512, 1024}})
    ->ArgNames({"scenario", "grid"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2)
    ->UseRealTime();

/// Peak resident memory of the process so far, MB (getrusage: a high-water mark, so a family's
/// arguments run in increasing size).
double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

/// The whole pipeline on a district of k buildings (city::district, seed 1) at grid 512: cost
/// against the number of obstacles (issue 13: k = 200 within 10× scenario 2, k = 1000 within
/// 25× k = 50, at most 2 GB). Run beside BM_Compile/scenario:2/grid:512 for the ratios.
void BM_CompileCity(benchmark::State& state) {
  const int buildings = static_cast<int>(state.range(0));
  const formats::Environment env = mapcompiler::normalize_environment(city::district(buildings, 1));
  mapcompiler::CompileOptions o;
  o.tabulate.grid_n = 512;
  o.tabulate.threads = threads();
  formats::DmapFile m;
  for (auto _ : state) {
    m = mapcompiler::compile_environment(env, o);
    benchmark::DoNotOptimize(m.steps.size());
  }
  state.counters["obstacles"] = static_cast<double>(env.obstacles.size());
  state.counters["maps"] = static_cast<double>(m.steps.size());
  state.counters["bytes"] = static_cast<double>(formats::serialize_dmap(m).size());
  state.counters["peak_rss_mb"] = peak_rss_mb();
  state.counters["threads"] = threads();
}
BENCHMARK(BM_CompileCity)
    ->ArgName("k")
    ->Arg(25)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

/// Tabulation alone (φ, φ⁻¹, flags, resampling table) on a fixed chain: time per grid node.
void BM_Tabulate(benchmark::State& state) {
  mapcompiler::CompileOptions o;
  o.tabulate.grid_n = 64;
  o.verify = false;
  formats::DmapFile m = mapcompiler::compile_environment(sample(2), o);
  mapcompiler::TabulateOptions t;
  t.grid_n = static_cast<int>(state.range(0));
  t.threads = threads();
  for (auto _ : state) {
    mapcompiler::tabulate(m, t);
    benchmark::ClobberMemory();
  }
  state.counters["nodes"] = static_cast<double>(m.phi.grid.nodes());
  state.counters["ns_per_node"] = benchmark::Counter(static_cast<double>(m.phi.grid.nodes()),
                                                     benchmark::Counter::kIsIterationInvariantRate |
                                                         benchmark::Counter::kInvert);
}
BENCHMARK(BM_Tabulate)->Arg(128)->Arg(256)->Arg(512)->Arg(1024)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
