// Runtime benchmarks on scenario1's compiled map: table vs exact lookups, batches, a bare
// bilinear read of the same channels (the baseline of the 1.5× target), and one full swarm step
// (sensing update, fusion, centroids, control) for 5/50 UAVs on 100²/1000² grids; exact φ and the
// engineered control step also on the benchmarks' district of 1000 buildings (city.hpp).
//
// The map: $DIFFEOMAP_BENCH_MAP, else DIFFEOMAP_BENCH_MAP (compiled on first use with
// `mapcompiler compile samples/scenario1.geojson`). If neither works the run stops with a message.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>

#include "city/city.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/runtime/map.hpp"
#include "diffeomap/runtime/motion_model.hpp"
#include "diffeomap/runtime/swarm.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;

namespace {

/// Loads `path`, compiling `source` into it first when it is missing or older than the compiler
/// (the compiler's summary goes to stderr, so that --benchmark_format=json stays parseable).
std::shared_ptr<const Map> load_compiled(const std::string& path, const std::string& source) {
  bool stale = !std::filesystem::exists(path);
#ifdef DIFFEOMAP_MAPCOMPILER
  std::error_code ec;  // recompile when the compiler is newer than the cached map
  if (!stale && std::filesystem::exists(DIFFEOMAP_MAPCOMPILER, ec) &&
      std::filesystem::last_write_time(DIFFEOMAP_MAPCOMPILER, ec) > std::filesystem::last_write_time(path, ec))
    stale = true;
  if (stale) {
    const std::string cmd = std::string("\"") + DIFFEOMAP_MAPCOMPILER + "\" compile -q \"" + source + "\" -o \"" +
                            path + "\" 1>&2";
    std::fprintf(stderr, "bench_runtime: compiling the map: %s\n", cmd.c_str());
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "bench_runtime: compile failed\n");
  }
#else
  (void)source;
#endif
  try {
    return Map::load(path);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_runtime: %s\n", e.what());
    std::exit(1);
  }
}

std::shared_ptr<const Map> scenario_map() {
  static const std::shared_ptr<const Map> map = [] {
    if (const char* env = std::getenv("DIFFEOMAP_BENCH_MAP")) return load_compiled(env, "");
    return load_compiled(DIFFEOMAP_BENCH_MAP, std::string(DIFFEOMAP_SAMPLES_DIR) + "/scenario1.geojson");
  }();
  return map;
}

/// The benchmarks' district of 1000 buildings (city::district(1000, 1)), compiled at grid 512.
std::shared_ptr<const Map> city_map() {
  static const std::shared_ptr<const Map> map = [] {
    const std::string dir = DIFFEOMAP_BENCH_DIR;
    const std::string source = dir + "/city-1000.geojson";
    if (!std::filesystem::exists(source)) {
      std::ofstream(source) << city::district_geojson(1000, 1);
    }
    return load_compiled(dir + "/city-1000.dmap", source);
  }();
  return map;
}

/// The map of a benchmark argument: 0 = scenario 1, 1000 = the district of 1000 buildings.
std::shared_ptr<const Map> map_for(std::int64_t which) { return which == 1000 ? city_map() : scenario_map(); }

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

/// Exact φ on scenario 1 (arg 0) and on the district of 1000 buildings (arg 1000).
void BM_PhiExact(benchmark::State& state) {
  const auto m = map_for(state.range(0));
  const auto pts = random_free_points(*m, kPoints, 1);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m->phi_exact(pts[k]));
    k = (k + 1) & (kPoints - 1);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PhiExact)->ArgName("obstacles")->Arg(0)->Arg(1000);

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
// `engineered`: searchsim's engineered preset (footprint goals, greedy pick, roadmap detours,
// whose construction is not timed, and the belief-peak plan).
void run_control_steps(benchmark::State& state, const std::shared_ptr<const Map>& m, int uavs, int side,
                       bool engineered) {
  SwarmParams p;
  const Box2 box = m->free_space().box();
  p.cell_size = std::max(box.extent().x(), box.extent().y()) / side;
  p.density_side = side;
  p.target_means = {{1.5, 1.5}, {8.5, 1.5}, {5, 5.8}, {1.5, 8.5}, {8.5, 8.5}, {5, 9}};
  p.seed = 3;
  if (engineered) {
    p.goal = GoalMode::footprint;
    p.pick = GoalPick::greedy;
    p.route = RouteMode::roadmap;
    p.plan = GoalPlan::peaks;
  }
  // The default fusion (observations); DIFFEOMAP_BENCH_FUSION=consensus measures eq. 19-20.
  if (const char* f = std::getenv("DIFFEOMAP_BENCH_FUSION"); f && std::string(f) == "consensus")
    p.fusion = FusionRule::consensus;
  // The default quadrature (push-forward); DIFFEOMAP_BENCH_QUADRATURE=pullback measures the other.
  if (const char* q = std::getenv("DIFFEOMAP_BENCH_QUADRATURE"); q && std::string(q) == "pullback")
    p.quadrature = Quadrature::pullback;
  std::vector<UavState> u(static_cast<std::size_t>(uavs));
  const auto starts = random_free_points(*m, uavs, 17);
  for (int i = 0; i < uavs; ++i) {
    u[static_cast<std::size_t>(i)].position = starts[static_cast<std::size_t>(i)];
    u[static_cast<std::size_t>(i)].heading_rad = 0.7 * i;
  }
  Swarm swarm(m, p, u);
  for (int k = 0; k < 20; ++k) swarm.step(swarm.cell_centre_sensor(p.target_means));
  for (auto _ : state) benchmark::DoNotOptimize(swarm.step(swarm.cell_centre_sensor(p.target_means)));
  state.counters["steps"] = swarm.steps();
}

/// The default (paper-like) control on scenario 1: uavs × grid side.
void BM_ControlStep(benchmark::State& state) {
  run_control_steps(state, scenario_map(), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), false);
}
BENCHMARK(BM_ControlStep)
    ->Args({5, 100})
    ->Args({50, 100})
    ->Args({5, 1000})
    ->Args({50, 1000})
    ->Unit(benchmark::kMicrosecond);

/// The engineered preset (roadmap included) on scenario 1 (obstacles 0) and on the district of
/// 1000 buildings (obstacles 1000): the cost of a step against the number of obstacles.
void BM_ControlStepEngineered(benchmark::State& state) {
  run_control_steps(state, map_for(state.range(2)), static_cast<int>(state.range(0)),
                    static_cast<int>(state.range(1)), true);
}
BENCHMARK(BM_ControlStepEngineered)
    ->ArgNames({"uavs", "side", "obstacles"})
    ->Args({5, 1000, 0})
    ->Args({5, 1000, 1000})
    ->Unit(benchmark::kMicrosecond);

/// The prediction step of one map (motion_model.hpp) on a side × side grid of unit cells with a
/// tenth of its cells closed: a walker's drift and diffusion (one sub-step), and a diffusion that
/// needs ten sub-steps.
void BM_Predict(benchmark::State& state) {
  const int side = static_cast<int>(state.range(0));
  const CellGrid grid = CellGrid::over({Point2(0, 0), Point2(side, side)}, side, side);
  std::vector<double> mass(grid.cells(), 1.0);
  std::vector<std::uint8_t> closed(grid.cells(), 0);
  for (int c = 0; c < grid.cells(); c += 10) closed[c] = 1;
  MotionParams m;
  m.drift = Vector2(0.01, 0.005);
  m.diffusion = state.range(1) == 1 ? 0.01 : 2.4;
  const DriftDiffusion model(grid, m);
  double t = 0.0;
  for (auto _ : state) {
    model.predict(mass, closed, t, t + 1.0);
    t += 1.0;
    benchmark::DoNotOptimize(mass.data());
  }
  state.counters["cells/s"] = benchmark::Counter(static_cast<double>(grid.cells()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Predict)->ArgNames({"side", "substeps"})->Args({100, 1})->Args({1000, 1})->Args({1000, 10})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
