// Decomposition and partition speed: one concave star-shaped obstacle with n vertices (about half
// of them reflex) in a square region; the 200-vertex case has a target of 50 ms (issue 3).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/partition.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"

using namespace diffeomap;
using namespace diffeomap::mapcompiler;

namespace {

/// A star-shaped obstacle: n vertices at evenly spaced angles, radius alternating between an
/// outer value and a random inner value (fixed seed), centred in a 100 x 100 region.
formats::Environment star_environment(int n) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> inner(10.0, 25.0);
  formats::Environment env;
  env.path = "star" + std::to_string(n);
  env.region = {Point2(0, 0), Point2(100, 0), Point2(100, 100), Point2(0, 100)};
  formats::Obstacle ob;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    const double r = (i % 2 == 0) ? 40.0 : inner(rng);
    ob.ring.emplace_back(50 + r * std::cos(a), 50 + r * std::sin(a));
  }
  env.obstacles.push_back(ob);
  return env;
}

void BM_DecomposePolygon(benchmark::State& state, DecompositionMethod method) {
  const auto env = star_environment(static_cast<int>(state.range(0)));
  std::size_t pieces = 0;
  for (auto _ : state) {
    const auto d = decompose_polygon(env.obstacles[0].ring, method);
    pieces = d.pieces.size();
    benchmark::DoNotOptimize(pieces);
  }
  state.counters["pieces"] = static_cast<double>(pieces);
  state.SetComplexityN(state.range(0));
}

void BM_DecomposeAndPartition(benchmark::State& state, DecompositionMethod method) {
  const auto env = star_environment(static_cast<int>(state.range(0)));
  std::size_t cells = 0;
  for (auto _ : state) {
    const auto p = decompose(env, method);
    cells = p.cells.size();
    benchmark::DoNotOptimize(cells);
  }
  state.counters["cells"] = static_cast<double>(cells);
  state.SetComplexityN(state.range(0));
}

void BM_Sample(benchmark::State& state, const char* name) {
  const auto env = load_environment(std::string(DIFFEOMAP_SAMPLES_DIR) + "/" + name);
  for (auto _ : state) benchmark::DoNotOptimize(decompose(env, DecompositionMethod::paper).cells.size());
}

}  // namespace

BENCHMARK_CAPTURE(BM_DecomposePolygon, paper, DecompositionMethod::paper)
    ->RangeMultiplier(2)->Range(25, 800)->Unit(benchmark::kMillisecond)->Complexity();
BENCHMARK_CAPTURE(BM_DecomposePolygon, approx, DecompositionMethod::approx)
    ->RangeMultiplier(2)->Range(25, 800)->Unit(benchmark::kMillisecond)->Complexity();
BENCHMARK_CAPTURE(BM_DecomposePolygon, optimal, DecompositionMethod::optimal)
    ->RangeMultiplier(2)->Range(25, 100)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecomposeAndPartition, paper, DecompositionMethod::paper)
    ->Arg(25)->Arg(50)->Arg(100)->Arg(200)->Arg(400)->Arg(800)->Unit(benchmark::kMillisecond)->Complexity();
BENCHMARK_CAPTURE(BM_DecomposeAndPartition, approx, DecompositionMethod::approx)
    ->Arg(200)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Sample, scenario1, "scenario1.geojson")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Sample, scenario2, "scenario2.geojson")->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
