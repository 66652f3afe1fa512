// Decomposition and partition speed: one concave star-shaped obstacle with n vertices (about half
// of them reflex) in a square region; the 200-vertex case has a target of 50 ms (issue 3). Quick
// looks (issue 36): decompose and render with --method auto against paper, on the samples and on
// three generated environments of 13-16 obstacles (envgen's narrow tier, seed 907, not a tuning
// set), with the choice cache empty (the prediction).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/partition.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/look.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/render.hpp"
#include "envgen/envgen.hpp"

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

/// A scratch folder for the quick looks' files; the choice cache points into it (empty).
const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() / "diffeomap-bench-decomposition";
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    ::setenv("DIFFEOMAP_CACHE_DIR", (d / "cache").c_str(), 1);
    return d;
  }();
  return dir;
}

/// A sample ("scenario1.geojson") or a generated environment ("narrow-907-3": tier, seed, index),
/// loaded from a file as the command line loads it.
const formats::Environment& quick_look_environment(const std::string& name) {
  static std::map<std::string, formats::Environment> loaded;
  auto it = loaded.find(name);
  if (it != loaded.end()) return it->second;
  std::string path = std::string(DIFFEOMAP_SAMPLES_DIR) + "/" + name;
  if (name.rfind("narrow-", 0) == 0) {
    const auto seed = std::stoull(name.substr(7, name.rfind('-') - 7));
    const int index = std::stoi(name.substr(name.rfind('-') + 1));
    path = (scratch() / (name + ".geojson")).string();
    std::ofstream(path) << envgen::to_geojson(envgen::random_environment(envgen::Tier::narrow, seed, index));
  }
  return loaded.emplace(name, load_environment(path)).first->second;
}

/// `decompose ENV --method M` without the printing: the look and its summary's counts.
void BM_QuickLook(benchmark::State& state, const char* name, DecompositionMethod method) {
  scratch();
  const formats::Environment& env = quick_look_environment(name);
  std::size_t cells = 0;
  for (auto _ : state) {
    cells = look_at_environment(env, method).partition.cells.size();
    benchmark::DoNotOptimize(cells);
  }
  state.counters["obstacles"] = static_cast<double>(env.obstacles.size());
  state.counters["cells"] = static_cast<double>(cells);
}

/// `render ENV -o FILE.png --method M`: the look and a 900 × 900 picture.
void BM_QuickRender(benchmark::State& state, const char* name, DecompositionMethod method) {
  const formats::Environment& env = quick_look_environment(name);
  const std::string png = (scratch() / (std::string(name) + ".png")).string();
  for (auto _ : state) {
    const Look look = look_at_environment(env, method);
    render_partition(png, look.env, look.partition, RenderOptions{});
  }
}

/// What the quick look cost before issue 36: compile's first build stage in full.
void BM_FirstBuildStage(benchmark::State& state, const char* name) {
  const formats::Environment& env = quick_look_environment(name);
  for (auto _ : state) benchmark::DoNotOptimize(compile_plan(env, DecompositionMethod::automatic).methods.size());
}

}  // namespace

#define DIFFEOMAP_QUICK_LOOK(tag, file)                                                                   \
  BENCHMARK_CAPTURE(BM_QuickLook, tag##_paper, file, DecompositionMethod::paper)->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(BM_QuickLook, tag##_auto, file, DecompositionMethod::automatic)->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(BM_QuickRender, tag##_paper, file, DecompositionMethod::paper)->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(BM_QuickRender, tag##_auto, file, DecompositionMethod::automatic)->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(BM_FirstBuildStage, tag, file)->Unit(benchmark::kMillisecond)->Iterations(1);
DIFFEOMAP_QUICK_LOOK(scenario1, "scenario1.geojson")
DIFFEOMAP_QUICK_LOOK(scenario2, "scenario2.geojson")
DIFFEOMAP_QUICK_LOOK(comb5, "comb5.geojson")
DIFFEOMAP_QUICK_LOOK(deep_bay, "deep_bay.geojson")
DIFFEOMAP_QUICK_LOOK(bled, "bled.geojson")
DIFFEOMAP_QUICK_LOOK(narrow_907_3, "narrow-907-3")
DIFFEOMAP_QUICK_LOOK(narrow_907_5, "narrow-907-5")
DIFFEOMAP_QUICK_LOOK(narrow_907_9, "narrow-907-9")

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
