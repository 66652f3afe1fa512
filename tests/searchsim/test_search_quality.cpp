// The cooperative search still finds its targets: seeds 1-20 of the cooperative algorithm on the
// two samples, each on its map compiled into the test output folder. (scenario3 and scenario4 of
// samples/searchsim/scenarios/ stay out of every test: they measure environments the
// engineering was not tuned on.) A regression guard, not the measurement (docs/results.md has that, over
// 50 and 200 runs): at the commit that added it both found all targets in all 20 runs; the bound
// is 18. With the pull-back quadrature, whose blind cells hide the target in the comb's right bay,
// scenario2 succeeds in 7 of these 20 runs.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "diffeomap/formats/scenario.hpp"
#include "mapcache.hpp"
#include "sim.hpp"
#include "../common/test_output.hpp"

#ifdef DIFFEOMAP_MAPCOMPILER
namespace {

namespace fs = std::filesystem;

/// Copies the scenario and its environment into the test output folder (so that the compiled map
/// is cached there, not in the source tree) and builds its world on the compiled map.
std::unique_ptr<searchsim::World> world_of(const fs::path& scenario_file) {
  const fs::path dir = diffeomap::test::output_dir() / "search_quality" / scenario_file.stem();
  fs::create_directories(dir);
  const diffeomap::formats::Scenario original = diffeomap::formats::read_scenario(scenario_file.string());
  const fs::path env = dir / fs::path(original.environment_path).filename();
  fs::copy_file(original.environment_path, env, fs::copy_options::update_existing);
  const fs::path copy = dir / scenario_file.filename();
  fs::copy_file(scenario_file, copy, fs::copy_options::update_existing);
  const diffeomap::formats::Scenario s = diffeomap::formats::read_scenario(copy.string());
  REQUIRE(fs::path(s.environment_path) == env);
  setenv("DIFFEOMAP_MAPCOMPILER", DIFFEOMAP_MAPCOMPILER, 1);
  const std::string map = searchsim::ensure_map(s.environment_path, true);
  return searchsim::make_world(s, searchsim::load_transform(map, s.environment_path), map);
}

}  // namespace

TEST_CASE("search quality: the cooperative search finds every target in at least 18 of seeds 1-20, "
          "with no incursion and no kinematic violation",
          "[searchsim][quality]") {
  const fs::path samples(DIFFEOMAP_SAMPLES_DIR);
  const fs::path scenario = GENERATE_COPY(samples / "scenario1.json", samples / "scenario2.json");
  INFO(scenario.string());
  const auto world = world_of(scenario);
  int successes = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const searchsim::RunResult r = run_once(*world, searchsim::AlgorithmKind::coverage, seed, {});
    INFO("seed " << seed);
    REQUIRE(r.metrics.incursions == 0);
    REQUIRE(r.metrics.kinematic_violations == 0);
    if (r.success()) ++successes;
  }
  CHECK(successes >= 18);
}
#endif
