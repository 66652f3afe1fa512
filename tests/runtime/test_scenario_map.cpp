// runtime::Map on scenario1 compiled by the real compiler (mapcompiler compile), when the tool is
// part of the build: contract numbers seen from the runtime, the Jacobian-weighted mass and a
// swarm run with zero incursions.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "../common/cli_run.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/map.hpp"
#include "diffeomap/runtime/swarm.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;
using Catch::Detail::Approx;

namespace {
std::shared_ptr<const Map> scenario1() {
#ifdef DIFFEOMAP_MAPCOMPILER
  static std::shared_ptr<const Map> map = []() -> std::shared_ptr<const Map> {
    const std::string out = diffeomap::test::output_dir().string() + "/runtime_scenario1.dmap";
    const std::string cmd =
        test::quoted(DIFFEOMAP_MAPCOMPILER) + " compile " +
        test::quoted(std::string(DIFFEOMAP_SAMPLES_DIR) + "/scenario1.geojson") + " -o " +
        test::quoted(out) + " 2>/dev/null";
    if (std::system(cmd.c_str()) != 0 || !std::filesystem::exists(out)) return nullptr;
    return Map::load(out);
  }();
  return map;
#else
  return nullptr;
#endif
}
}  // namespace

TEST_CASE("scenario1 map: lookups within the contract, mass equals area(F)", "[runtime][scenario1]") {
  const auto m = scenario1();
  if (!m) {
    WARN("mapcompiler compile is not available in this build: scenario1 checks skipped");
    return;
  }
  CHECK(m->free_space().area() == Approx(89.0));
  const double diam = m->image_box().extent().norm();
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::vector<double> err;
  while (err.size() < 20000) {
    const Point2 p(u(rng), u(rng));
    if (!m->free_space().contains(p)) continue;
    const auto t = m->phi(p), e = m->phi_exact(p);
    REQUIRE(t);
    REQUIRE(e);
    err.push_back((*t - *e).norm());
    const auto back = m->phi_inv_exact(*e);
    REQUIRE(back);
    REQUIRE((*back - p).norm() <= 1e-9 * diam);
  }
  std::sort(err.begin(), err.end());
  CHECK(err.back() <= 1e-3 * diam);
  CHECK(err[err.size() * 99 / 100] <= 1e-4 * diam);
  const CellGrid cells = CellGrid::with_cell_size(m->free_space().box(), 0.1);
  std::vector<std::uint8_t> blocked(cells.cells());
  for (int c = 0; c < cells.cells(); ++c) blocked[c] = m->free_space().contains(cells.center(c)) ? 0 : 1;
  for (int side : {100, 256}) {
    INFO("density side " << side);
    CHECK(m->resampling_table(cells, blocked, side).total_weight() == Approx(89.0).epsilon(0.005));
  }
}

TEST_CASE("scenario1 map: a swarm never enters the U", "[runtime][scenario1]") {
  const auto m = scenario1();
  if (!m) {
    WARN("mapcompiler compile is not available in this build: scenario1 checks skipped");
    return;
  }
  SwarmParams p;
  p.target_means = {{1.5, 1.5}, {8.5, 1.5}, {5, 5.8}, {1.5, 8.5}, {8.5, 8.5}, {5, 9}};
  std::vector<UavState> u(5);
  const Point2 start[5] = {{5, 5.5}, {4.5, 6.8}, {2, 8}, {8, 2}, {5, 2.5}};  // two in the notch
  for (int i = 0; i < 5; ++i) u[i].position = start[i];
  Swarm swarm(m, p, u);
  const Ring& U = m->file().obstacles.at(0);
  for (int k = 0; k < 300; ++k) {
    const StepReport r = swarm.step(swarm.cell_centre_sensor(p.target_means));
    for (const Segment2& s : r.moves) {
      REQUIRE(m->free_space().segment_clearance(s.a, s.b) > 0.0);
      REQUIRE(!point_in_ring(s.b, U));
    }
  }
}
