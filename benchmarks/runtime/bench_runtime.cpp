// Runtime benchmarks on scenario1's compiled map: table vs exact lookups, batches, a bare
// bilinear read of the same channels (the baseline of the 1.5× target), and one full swarm step
// (sensing update, fusion, centroids, control) for 5/50 UAVs on 100²/1000² grids.
//
// The map: $DIFFEOMAP_BENCH_MAP, else DIFFEOMAP_BENCH_MAP (compiled on first use with
// `mapcompiler compile samples/scenario1.geojson`). If neither works the run stops with a message.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include "diffeomap/error.hpp"
#include "diffeomap/runtime/map.hpp"
#include "diffeomap/runtime/swarm.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;

namespace {

std::shared_ptr<const Map> scenario_map() {
  static std::shared_ptr<const Map> map = [] {
    std::string path = DIFFEOMAP_BENCH_MAP;
    if (const char* env = std::getenv("DIFFEOMAP_BENCH_MAP")) path = env;
    bool stale = !std::filesystem::exists(path);
#ifdef DIFFEOMAP_MAPCOMPILER
    std::error_code ec;  // recompile when the compiler is newer than the cached map
    if (!stale && std::getenv("DIFFEOMAP_BENCH_MAP") == nullptr &&
        std::filesystem::exists(DIFFEOMAP_MAPCOMPILER, ec) &&
        std::filesystem::last_write_time(DIFFEOMAP_MAPCOMPILER, ec) > std::filesystem::last_write_time(path, ec))
      stale = true;
#endif
    if (stale) {
#ifdef DIFFEOMAP_MAPCOMPILER
      const std::string cmd = std::string("\"") + DIFFEOMAP_MAPCOMPILER + "\" compile \"" +
                              DIFFEOMAP_SAMPLES_DIR + "/scenario1.geojson\" -o \"" + path + "\"";
      std::fprintf(stderr, "bench_runtime: compiling the map: %s\n", cmd.c_str());
      if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "bench_runtime: compile failed\n");
#endif
    }
    try {
      return Map::load(path);
    } catch (const Error& e) {
      std::fprintf(stderr, "bench_runtime: %s\n", e.what());
      std::exit(1);
    }
  }();
  return map;
}

std::vector<Point2> random_free_points(const Map& m, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Box2 b = m.free_space().box();
  std::uniform_real_distribution<double> ux(b.min.x(), b.max.x()), uy(b.min.y(), b.max.y());
  std::vector<Point2> pts;
  while (static_cast<int>(pts.size()) < n) {
    const Point2 p(ux(rng), uy(rng));
    if (m.free_space().contains(p)) pts.push_back(p);
  }
  return pts;
}

constexpr int kPoints = 4096;

void BM_PhiTable(benchmark::State& state) {
  const auto m = scenario_map();
  const auto pts = random_free_points(*m, kPoints, 1);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m->phi(pts[k]));
    k = (k + 1) & (kPoints - 1);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PhiTable);

void BM_PhiExact(benchmark::State& state) {
  const auto m = scenario_map();
  const auto pts = random_free_points(*m, kPoints, 1);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m->phi_exact(pts[k]));
    k = (k + 1) & (kPoints - 1);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PhiExact);

void BM_PhiBatch(benchmark::State& state) {
  const auto m = scenario_map();
  const auto pts = random_free_points(*m, kPoints, 1);
  std::vector<Point2> out(pts.size());
  for (auto _ : state) {
    m->phi(pts, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}
BENCHMARK(BM_PhiBatch);

// φ of 10^6 random free points in one batch call: the C++ side of the Python bindings' benchmark
// (benchmarks/python/bench_phi.py, same point count, same map).
void BM_PhiBatchMillion(benchmark::State& state) {
  const auto m = scenario_map();
  const auto pts = random_free_points(*m, 1000000, 1);
  std::vector<Point2> out(pts.size());
  for (auto _ : state) {
    m->phi(pts, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pts.size()));
}
BENCHMARK(BM_PhiBatchMillion)->Unit(benchmark::kMillisecond);

// Baseline for the "within 1.5× of a bare bilinear read" target: the same two channels (u, v) of
// the same table at the same points, with no domain or flag check.
void BM_BilinearRead(benchmark::State& state) {
  const auto m = scenario_map();
  const auto pts = random_free_points(*m, kPoints, 1);
  const formats::PhiTable& t = m->file().phi;
  const double ox = t.grid.origin.x(), oy = t.grid.origin.y();
  const double ix = 1.0 / t.grid.spacing.x(), iy = 1.0 / t.grid.spacing.y();
  const int nx = t.grid.size.x();
  std::size_t k = 0;
  for (auto _ : state) {
    const Point2& p = pts[k];
    const double fx = (p.x() - ox) * ix, fy = (p.y() - oy) * iy;
    const int i = static_cast<int>(fx), j = static_cast<int>(fy);
    const double a = fx - i, b = fy - j;
    const std::size_t k00 = static_cast<std::size_t>(j) * nx + i;
    const double u = (1 - b) * ((1 - a) * t.u[k00] + a * t.u[k00 + 1]) + b * ((1 - a) * t.u[k00 + nx] + a * t.u[k00 + nx + 1]);
    const double v = (1 - b) * ((1 - a) * t.v[k00] + a * t.v[k00 + 1]) + b * ((1 - a) * t.v[k00 + nx] + a * t.v[k00 + nx + 1]);
    benchmark::DoNotOptimize(u);
    benchmark::DoNotOptimize(v);
    k = (k + 1) & (kPoints - 1);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BilinearRead);

// One full step of all UAVs: sensing update, fusion, centroids, control and safety. The swarm is
// warmed up for 20 steps first; every timed iteration is the next step of the same run.
void BM_ControlStep(benchmark::State& state) {
  const int uavs = static_cast<int>(state.range(0));
  const int side = static_cast<int>(state.range(1));
  const auto m = scenario_map();
  SwarmParams p;
  const Box2 box = m->free_space().box();
  p.cell_km = std::max(box.extent().x(), box.extent().y()) / side;
  p.density_side = side;
  p.target_means = {{1.5, 1.5}, {8.5, 1.5}, {5, 5.8}, {1.5, 8.5}, {8.5, 8.5}, {5, 9}};
  p.seed = 3;
  // The default fusion (observations); DIFFEOMAP_BENCH_FUSION=consensus measures eq. 19-20.
  if (const char* f = std::getenv("DIFFEOMAP_BENCH_FUSION"); f && std::string(f) == "consensus")
    p.fusion = FusionRule::consensus;
  // The default quadrature (push-forward); DIFFEOMAP_BENCH_QUADRATURE=pullback measures the other.
  if (const char* q = std::getenv("DIFFEOMAP_BENCH_QUADRATURE"); q && std::string(q) == "pullback")
    p.quadrature = Quadrature::pullback;
  std::vector<UavState> u(uavs);
  const auto starts = random_free_points(*m, uavs, 17);
  for (int i = 0; i < uavs; ++i) {
    u[i].position = starts[i];
    u[i].heading_rad = 0.7 * i;
  }
  Swarm swarm(m, p, u);
  for (int k = 0; k < 20; ++k) swarm.step_simulated(p.target_means);
  for (auto _ : state) benchmark::DoNotOptimize(swarm.step_simulated(p.target_means));
  state.counters["steps"] = swarm.steps();
}
BENCHMARK(BM_ControlStep)
    ->Args({5, 100})
    ->Args({50, 100})
    ->Args({5, 1000})
    ->Args({50, 1000})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
