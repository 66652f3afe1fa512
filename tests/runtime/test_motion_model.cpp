// The prediction step (motion_model.hpp), as properties with fixed seeds: mass is conserved,
// closed cells neither gain nor lose, drift into a wall piles mass against it and never through
// it, the result is non-negative for any dt, and in open space a point mass becomes the Gaussian
// of the analytic solution (mean x0 + v·t within half a cell, variance 2·D·t per axis).
#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "diffeomap/error.hpp"
#include "diffeomap/runtime/motion_model.hpp"
#include "diffeomap/runtime/swarm.hpp"
#include "diffeomap/runtime/transform.hpp"
#include "diffeomap/scenario/target_motion.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;

namespace {

double total(const std::vector<double>& m) { return std::accumulate(m.begin(), m.end(), 0.0); }

/// A grid of unit cells over [0, nx] × [0, ny].
CellGrid unit_grid(int nx, int ny) { return CellGrid::over({Point2(0, 0), Point2(nx, ny)}, nx, ny); }

MotionParams motion(double vx, double vy, double d) {
  MotionParams p;
  p.drift = Vector2(vx, vy);
  p.diffusion = d;
  return p;
}

}  // namespace

TEST_CASE("motion: mass is conserved and closed cells keep theirs", "[runtime][motion]") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const CellGrid g = unit_grid(40, 30);
    std::vector<double> mass(g.cells());
    std::vector<std::uint8_t> closed(g.cells());
    for (int c = 0; c < g.cells(); ++c) {
      closed[c] = u(rng) < 0.15;
      mass[c] = u(rng);
    }
    const std::vector<double> before = mass;
    const DriftDiffusion model(g, motion(0.7 * (u(rng) - 0.5), 0.7 * (u(rng) - 0.5), 0.2 * u(rng)));
    for (int k = 0; k < 500; ++k) model.predict(mass, closed, k, k + 1.0);
    CHECK(std::abs(total(mass) - total(before)) <= 1e-9 * total(before));
    for (int c = 0; c < g.cells(); ++c) {
      if (closed[c]) CHECK(mass[c] == before[c]);
      CHECK(mass[c] >= 0.0);
    }
  }
}

TEST_CASE("motion: 10^4 steps of drift into a wall leave no mass in it", "[runtime][motion]") {
  // A wall three cells thick across the middle (x = 20..22), mass west of it, drift east.
  const CellGrid g = unit_grid(40, 10);
  std::vector<double> mass(g.cells(), 0.0);
  std::vector<std::uint8_t> closed(g.cells(), 0);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      if (i >= 20 && i <= 22) closed[g.index(i, j)] = 1;
      if (i < 10) mass[g.index(i, j)] = 0.01;
    }
  const double start = total(mass);
  const DriftDiffusion model(g, motion(0.5, 0.0, 0.05));
  for (int k = 0; k < 10000; ++k) model.predict(mass, closed, k, k + 1.0);
  double in_wall = 0.0, beyond = 0.0, at_wall = 0.0;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const double m = mass[g.index(i, j)];
      if (i >= 20 && i <= 22) in_wall += m;
      if (i > 22) beyond += m;
      if (i == 19) at_wall += m;
    }
  CHECK(in_wall == 0.0);
  CHECK(beyond == 0.0);  // no flux through the wall, and none around it (it spans the grid)
  CHECK(std::abs(total(mass) - start) <= 1e-9 * start);
  CHECK(at_wall > 0.5 * start);  // piled against the wall
}

TEST_CASE("motion: a point mass in open space becomes the analytic Gaussian", "[runtime][motion]") {
  const CellGrid g = unit_grid(201, 201);
  std::vector<double> mass(g.cells(), 0.0);
  const std::vector<std::uint8_t> closed(g.cells(), 0);
  mass[g.index(100, 100)] = 1.0;
  const double vx = 0.3, vy = -0.2, d = 0.5, t = 100.0;
  const DriftDiffusion model(g, motion(vx, vy, d));
  for (int k = 0; k < 100; ++k) model.predict(mass, closed, k, k + 1.0);
  double mx = 0, my = 0;
  for (int c = 0; c < g.cells(); ++c) {
    mx += mass[c] * g.center(c).x();
    my += mass[c] * g.center(c).y();
  }
  double vxx = 0, vyy = 0, within = 0;
  for (int c = 0; c < g.cells(); ++c) {
    vxx += mass[c] * std::pow(g.center(c).x() - mx, 2);
    vyy += mass[c] * std::pow(g.center(c).y() - my, 2);
  }
  const double sigma = std::sqrt(2.0 * d * t);
  for (int c = 0; c < g.cells(); ++c)
    if (std::abs(g.center(c).x() - mx) <= sigma) within += mass[c];
  CHECK(std::abs(mx - (100.5 + vx * t)) <= 0.5);
  CHECK(std::abs(my - (100.5 + vy * t)) <= 0.5);
  CHECK(vxx == Approx(2.0 * d * t).epsilon(1e-6));  // the lattice walk's variance is exact
  CHECK(vyy == Approx(2.0 * d * t).epsilon(1e-6));
  CHECK(within == Approx(0.6827).margin(0.03));  // a Gaussian's share within one σ
}

TEST_CASE("motion: stable and non-negative for any dt", "[runtime][motion]") {
  const CellGrid g = unit_grid(30, 30);
  std::vector<double> mass(g.cells(), 0.0);
  std::vector<std::uint8_t> closed(g.cells(), 0);
  for (int i = 5; i < 25; ++i) closed[g.index(i, 15)] = 1;
  mass[g.index(3, 3)] = 1.0;
  const DriftDiffusion model(g, motion(0.0, 0.0, 2.0));
  // One step 500 times the explicit limit (D·dt/Δ² = 1000 against 1/4).
  model.predict(mass, closed, 0.0, 500.0);
  CHECK(std::abs(total(mass) - 1.0) <= 1e-9);
  for (double m : mass) CHECK(m >= 0.0);
  // Long enough to spread over the whole free space: nearly uniform, nothing behind the wall's
  // cells themselves.
  double mn = 1.0, mx = 0.0;
  for (int c = 0; c < g.cells(); ++c)
    if (!closed[c]) {
      mn = std::min(mn, mass[c]);
      mx = std::max(mx, mass[c]);
    } else {
      CHECK(mass[c] == 0.0);
    }
  CHECK(mx - mn < 0.2 * mx);
}

TEST_CASE("motion: the drift moves whole cells at round(v·t/Δ)", "[runtime][motion]") {
  const CellGrid g = unit_grid(10, 10);
  const DriftDiffusion model(g, motion(0.25, -0.6, 0.0));
  CHECK(model.shift_at(0.0) == std::make_pair(0L, 0L));
  CHECK(model.shift_at(1.0) == std::make_pair(0L, -1L));
  CHECK(model.shift_at(2.0) == std::make_pair(1L, -1L));  // 0.5 rounds away from zero
  std::vector<double> mass(g.cells(), 0.0);
  const std::vector<std::uint8_t> closed(g.cells(), 0);
  mass[g.index(2, 8)] = 1.0;
  for (int k = 0; k < 8; ++k) model.predict(mass, closed, k, k + 1.0);
  CHECK(mass[g.index(4, 3)] == 1.0);  // 0.25·8 = 2 cells east, 0.6·8 = 4.8 → 5 south
  CHECK_FALSE(MotionParams{}.moving());
  CHECK_THROWS_AS(DriftDiffusion(g, motion(std::nan(""), 0.0, 0.0)), Error);
  CHECK_THROWS_AS(DriftDiffusion(g, motion(0.0, 0.0, -1.0)), Error);
  CHECK_THROWS_AS(DriftDiffusion(g, motion(0.0, 0.0, 1e6)).substeps(1.0), Error);
  // A drift of 10¹⁸ cells a second shifts at most the grid's width (all mass against the wall).
  std::vector<double> far(g.cells(), 0.0);
  far[g.index(0, 0)] = 1.0;
  DriftDiffusion(g, motion(1e18, 0.0, 0.0)).predict(far, closed, 0.0, 1.0);
  CHECK(far[g.index(9, 0)] == 1.0);
  CHECK(motion(0, 0, 1).moving());
}

TEST_CASE("motion: a swarm's maps carry the prior with the drift where no UAV looks", "[runtime][motion]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p;
  p.cell_size = 0.25;
  p.target_means = {{2.0, 8.0}};
  p.motion.drift = Vector2(0.02, 0.0);  // 2 units (8 cells) east in 100 s
  p.motion.diffusion = 1e-4;
  std::vector<UavState> uavs(2);
  uavs[0].position = {9.0, 1.0};
  uavs[1].position = {8.5, 1.5};
  Swarm a(map, p, uavs), b(map, p, uavs);
  REQUIRE(a.composition().motion);
  const std::vector<Vector2> hold(2, Vector2(0.0, 0.0));  // the UAVs stay far from the mass
  // The cell rule moves each cell's expected number of targets, −ln(1 − TP).
  const auto expected_targets = [](const ProbabilityMap& m) {
    double n = 0.0;
    for (double v : m.tp()) n += -std::log1p(-v);
    return n;
  };
  const double start = expected_targets(a.probability_map(0));
  for (int k = 0; k <= 100; ++k) {
    a.step(a.cell_centre_sensor({}), StepOptions{hold});
    b.step(b.cell_centre_sensor({}), StepOptions{hold});
  }
  const ProbabilityMap& m = a.probability_map(0);
  const auto peak = std::max_element(m.tp().begin(), m.tp().end()) - m.tp().begin();
  const Point2 at = a.search_grid().grid.center(static_cast<int>(peak));
  CHECK((at - Point2(4.0, 8.0)).norm() <= 0.25);  // the mean moved with the drift
  CHECK(expected_targets(m) == Approx(start).epsilon(1e-3));  // only the few looked-at cells far away changed it
  // Deterministic: a second swarm with the same seed has the same maps, bit for bit.
  CHECK(a.probability_map(1).tp() == b.probability_map(1).tp());
  // Prediction off: the maps stay put (the engineer's way to measure what prediction buys).
  p.prediction.on = false;
  Swarm off(map, p, uavs);
  CHECK_FALSE(off.composition().motion);
  SwarmParams bad = p;
  bad.prediction.every_steps = 0;
  CHECK_THROWS_WITH(Swarm(map, bad, uavs), Catch::Matchers::Contains("prediction.every_steps = 0"));
  bad = p;
  bad.motion.diffusion = -1.0;
  CHECK_THROWS_WITH(Swarm(map, bad, uavs), Catch::Matchers::Contains("motion.diffusion = -1"));
  bad = p;
  bad.prediction.on = true;
  bad.motion.diffusion = 1e3;  // D·dt/Δ² = 16000: 64000 sub-steps a prediction
  CHECK_THROWS_WITH(Swarm(map, bad, uavs), Catch::Matchers::Contains("diffusion sub-steps (at most 5000)"));
}

TEST_CASE("motion: true targets reflect off walls and never leave F", "[runtime][motion][truth]") {
  // A 10 × 10 region with a U (bay opening north) and a bar; targets drift into them.
  const FreeSpace free({{0, 0}, {10, 0}, {10, 10}, {0, 10}},
                       {{{2, 2}, {5, 2}, {5, 6}, {4, 6}, {4, 3}, {3, 3}, {3, 6}, {2, 6}}, {{6, 7}, {9, 7}, {9, 7.5}, {6, 7.5}}});
  for (std::uint64_t seed : {11u, 12u}) {
    formats::TargetMotion m;
    m.drift = {Vector2(0.3, -0.2), Vector2(-0.1, 0.4), Vector2(0.0, 0.0)};
    m.diffusion = 0.05;
    const std::vector<Point2> start{{1.0, 1.0}, {3.5, 4.0}, {7.5, 8.5}};
    const auto paths = scenario::target_paths(m, free, 1.0, 3000, start, std::mt19937_64(seed));
    REQUIRE(paths.size() == 3001);
    int moved = 0;
    for (std::size_t t = 1; t < paths.size(); ++t)
      for (std::size_t k = 0; k < start.size(); ++k) {
        REQUIRE(free.contains(paths[t][k]));
        REQUIRE(free.segment_clearance(paths[t - 1][k], paths[t][k]) > 0.0);
        moved += paths[t][k] != paths[t - 1][k];
      }
    CHECK(moved > 0.9 * 3 * 3000);  // reflections, not a stuck target
    // Deterministic for a seed.
    CHECK(scenario::target_paths(m, free, 1.0, 3000, start, std::mt19937_64(seed)) == paths);
  }
  // A step straight into a wall comes back off it (mirrored about the wall).
  const Point2 p(2.5, 1.0), q = scenario::reflected_step(free, p, Vector2(0.5, 2.0));  // into the U's floor at y = 2
  CHECK(q.x() == Approx(3.0).margin(1e-6));
  CHECK(q.y() == Approx(1.0).margin(1e-6));
}
