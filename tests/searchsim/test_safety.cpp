// searchsim safety: the random environments are valid (simple, disjoint obstacles inside the
// region, accepted by `mapcompiler validate`), replayable, and a small suite (≥ 10⁴ UAV-steps,
// every algorithm) has no incursion and no kinematic violation. The full run (≥ 10⁶ UAV-steps,
// `./run safety`) is recorded in docs/robustness.md.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "../common/cli_run.hpp"
#include "geometry.hpp"
#include "report.hpp"
#include "safety.hpp"
#include "../common/test_output.hpp"

using namespace searchsim;
namespace fs = std::filesystem;
using diffeomap::test::quoted;

namespace {

/// Smallest distance between the edges of two rings.
double ring_distance(const Ring& a, const Ring& b) {
  double d = 1e300;
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t k = 0; k < b.size(); ++k)
      d = std::min(d, segment_segment_distance(a[i], a[(i + 1) % a.size()], b[k], b[(k + 1) % b.size()]));
  return d;
}

/// True when no two non-adjacent edges of the ring meet.
bool ring_simple(const Ring& r) {
  const size_t n = r.size();
  for (size_t i = 0; i < n; ++i)
    for (size_t k = i + 2; k < n; ++k) {
      if (i == 0 && k == n - 1) continue;
      if (segment_segment_distance(r[i], r[(i + 1) % n], r[k], r[(k + 1) % n]) == 0.0) return false;
    }
  return true;
}

std::string output_dir(const std::string& name) {
  const fs::path dir = diffeomap::test::output_dir() / (name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

}  // namespace

TEST_CASE("safety environments: simple obstacles, inside the region, pairwise apart, replayable", "[searchsim][safety]") {
  int obstacles = 0, concave = 0;
  for (int index = 0; index < 120; ++index) {
    INFO("environment " << index);
    const SafetyEnvironment env = safety_environment(1, index);
    REQUIRE(env.region.size() >= 4);
    REQUIRE(ring_area(env.region) > 0.0);
    REQUIRE(ring_simple(env.region));
    REQUIRE_FALSE(env.obstacles.empty());
    for (size_t k = 0; k < env.obstacles.size(); ++k) {
      const Ring& o = env.obstacles[k];
      REQUIRE(o.size() >= 3);
      REQUIRE(ring_area(o) > 0.0);
      REQUIRE(ring_simple(o));
      for (const Point2& p : o) REQUIRE(point_in_ring(p, env.region));
      // Passages of at least 0.3 km (three steps at 0.1 km/s): a 1 m rounding aside.
      REQUIRE(ring_distance(o, env.region) >= 0.15 - 1e-3);
      for (size_t m = k + 1; m < env.obstacles.size(); ++m) REQUIRE(ring_distance(o, env.obstacles[m]) >= 0.3 - 2e-3);
      ++obstacles;
      for (size_t i = 0; i < o.size(); ++i) {
        const Point2 &a = o[(i + o.size() - 1) % o.size()], &b = o[i], &c = o[(i + 1) % o.size()];
        if ((b - a).x() * (c - b).y() - (b - a).y() * (c - b).x() < 0.0) {
          ++concave;
          break;
        }
      }
    }
    // Same suite seed and index, same environment; another suite seed, another one.
    REQUIRE(safety_geojson(safety_environment(1, index)) == safety_geojson(env));
    REQUIRE(safety_geojson(safety_environment(2, index)) != safety_geojson(env));
  }
  WARN("120 environments: " << obstacles << " obstacles, " << concave << " of them concave");
  REQUIRE(concave > obstacles / 2);
}

TEST_CASE("safety environments are valid environment files (mapcompiler validate)", "[searchsim][safety]") {
  const std::string dir = output_dir("safety-validate");
  for (int index = 0; index < 12; ++index) {
    const SafetyEnvironment env = safety_environment(1, index);
    const std::string path = dir + "/" + env.name + ".geojson";
    write_text_atomically(path, safety_geojson(env));
    const std::string cmd =
        quoted(DIFFEOMAP_MAPCOMPILER) + " validate " + quoted(path) + " >/dev/null 2>&1";
    INFO(cmd);
    REQUIRE(std::system(cmd.c_str()) == 0);
  }
}

TEST_CASE("safety: a small suite (10^4 UAV-steps, every algorithm) has no incursion and no kinematic violation",
          "[searchsim][safety]") {
  SafetyOptions o;
  o.environments = 2;
  o.seeds = 1;
  o.horizon_s = 340;  // 2 environments × 3 algorithms × 5 UAVs × 340 steps = 10 200 UAV-steps
  o.threads = 2;
  o.dir = output_dir("safety-small");
  const SafetyReport r = run_safety(o);
  for (const auto& why : r.rejected) WARN("not compiled: " << why);
  for (const auto& f : r.faults)
    UNSCOPED_INFO("fault: searchsim run " << f.scenario << " -a " << f.algorithm << " --seed " << f.seed
                                          << " --full: " << f.incursions << " incursions, "
                                          << f.kinematic_violations << " kinematic violations");
  CHECK(r.environments == 2);
  CHECK(r.runs == 6);
  CHECK(r.uav_steps >= 10000);
  for (const auto& a : r.per_algorithm) CHECK(a.uav_steps == 2 * 5 * 340);
  CHECK(r.incursions == 0);
  CHECK(r.kinematic_violations == 0);
}
