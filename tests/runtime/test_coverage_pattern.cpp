// The spiral coverage pattern (CoveragePattern::spiral): its lanes cover the disc around each
// mean within the swath, no point lies outside F, chunks are consecutive arcs in ring-major
// order; pattern_goal skips seen and blind points; a swarm gives each UAV its own chunk, flies
// towards unseen points and leaves UAVs with a planned peak on their peak.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <set>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/coverage_pattern.hpp"
#include "diffeomap/runtime/swarm.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;

namespace {

const auto kEverywhere = [](const Point2&) { return true; };

/// Distance from p to the nearest point of any chunk.
double nearest_point_km(const std::vector<PatternChunk>& chunks, const Point2& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const PatternChunk& c : chunks)
    for (const Point2& q : c.points) best = std::min(best, (q - p).norm());
  return best;
}

}  // namespace

TEST_CASE("spiral_chunks: the lanes cover the disc around each mean within half a swath", "[runtime][pattern]") {
  std::mt19937_64 rng(1401);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 4; ++trial) {
    SpiralShape shape;
    shape.radius = 0.5 + 1.5 * unit(rng);
    shape.lane_width = 0.1 + 0.15 * unit(rng);
    shape.spacing = 0.02;
    shape.chunk_length = 1.0 + 4.0 * unit(rng);
    const std::vector<Point2> means{{10.0 * unit(rng), 10.0 * unit(rng)}, {30.0, 30.0}};
    const std::vector<PatternChunk> chunks = spiral_chunks(means, shape, kEverywhere);
    INFO("radius " << shape.radius << " lane " << shape.lane_width);
    // Every point of the disc (inside the last full turn) lies within half a lane of the spiral,
    // up to the spacing of its points: a footprint 2 d_y = lane wide flown along it covers it.
    for (int k = 0; k < 300; ++k) {
      const double r = (shape.radius - shape.lane_width) * std::sqrt(unit(rng)), a = 2.0 * kPi * unit(rng);
      const Point2& m = means[static_cast<std::size_t>(k % 2)];
      const Point2 p = m + r * Vector2(std::cos(a), std::sin(a));
      CHECK(nearest_point_km(chunks, p) <= 0.5 * shape.lane_width + shape.spacing);
    }
    // And it stays within the radius.
    for (const PatternChunk& c : chunks)
      for (const Point2& q : c.points)
        CHECK((q - means[static_cast<std::size_t>(c.mean)]).norm() <= shape.radius + 1e-9);
  }
}

TEST_CASE("spiral_chunks: consecutive arcs of at most chunk_length, innermost chunks first", "[runtime][pattern]") {
  SpiralShape shape;
  shape.radius = 1.5;
  shape.lane_width = 0.16;
  shape.spacing = 0.05;
  shape.chunk_length = 3.0;
  const std::vector<Point2> means{{2, 2}, {8, 8}, {2, 8}};
  const std::vector<PatternChunk> chunks = spiral_chunks(means, shape, kEverywhere);
  REQUIRE(chunks.size() > 3);
  for (std::size_t j = 0; j < chunks.size(); ++j) {
    const PatternChunk& c = chunks[j];
    CHECK(c.points.size() <= static_cast<std::size_t>(shape.chunk_length / shape.spacing) + 1);
    for (std::size_t k = 1; k < c.points.size(); ++k)
      CHECK((c.points[k] - c.points[k - 1]).norm() <= 1.1 * shape.spacing);  // no gap in F
    if (j > 0) CHECK(chunks[j - 1].ring <= c.ring);
  }
  // Each mean's rings appear in order, each once.
  for (int m = 0; m < 3; ++m) {
    int ring = 0;
    for (const PatternChunk& c : chunks)
      if (c.mean == m) CHECK(c.ring == ring++);
    CHECK(ring * shape.chunk_length >= kPi * shape.radius * shape.radius / shape.lane_width - shape.chunk_length);
  }
}

TEST_CASE("spiral_chunks: points outside F are skipped, the others kept", "[runtime][pattern]") {
  SpiralShape shape;
  shape.radius = 1.2;
  shape.lane_width = 0.15;
  const std::vector<Point2> means{{5, 5}};
  // An obstacle: the square [5, 6] × [4.5, 5.5] beside the mean.
  const auto in_obstacle = [](const Point2& p) { return p.x() >= 5.0 && p.x() <= 6.0 && p.y() >= 4.5 && p.y() <= 5.5; };
  const auto all = spiral_chunks(means, shape, kEverywhere);
  const auto some = spiral_chunks(means, shape, [&](const Point2& p) { return !in_obstacle(p); });
  std::size_t inside = 0, total = 0, kept = 0;
  for (const auto& c : all)
    for (const Point2& p : c.points) {
      ++total;
      inside += in_obstacle(p) ? 1 : 0;
    }
  for (const auto& c : some)
    for (const Point2& p : c.points) {
      CHECK_FALSE(in_obstacle(p));
      ++kept;
    }
  CHECK(inside > 0);
  CHECK(kept == total - inside);
}

TEST_CASE("pattern_goal: the first unseen point, skipping the blind zone beside the UAV", "[runtime][pattern]") {
  const std::vector<Point2> points{{0, 0}, {0.1, 0}, {0.2, 0}, {0.3, 0}, {1.0, 0}};
  std::vector<bool> seen(points.size(), false);
  const auto is_seen = [&](std::size_t k) { return static_cast<bool>(seen[k]); };
  // Heading +x from (0, −0.05): (0, 0) is 0.05 away, 90° off the heading: blind; (0.1, 0) is ahead.
  CHECK(pattern_goal(points, is_seen, Point2(0.0, -0.05), 0.0, 0.27) == std::optional<std::size_t>(1));
  // Heading −y: everything is off to the side, nothing ahead within the blind radius but (1, 0).
  CHECK(pattern_goal(points, is_seen, Point2(0.0, -0.05), -0.5 * kPi, 0.27) == std::optional<std::size_t>(3));
  seen[1] = seen[2] = seen[3] = seen[4] = true;
  // Only blind points left: the first of them.
  CHECK(pattern_goal(points, is_seen, Point2(0.0, -0.05), 0.0, 0.27) == std::optional<std::size_t>(0));
  seen[0] = true;
  CHECK_FALSE(pattern_goal(points, is_seen, Point2(0.0, -0.05), 0.0, 0.27));
}

TEST_CASE("swarm, spiral pattern: one chunk per UAV without a peak, flown towards unseen points", "[runtime][pattern][swarm]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p;
  p.target_means = {{2.5, 2.5}, {7.5, 7.5}};
  p.sigma = 1.0;
  p.plan = GoalPlan::peaks;
  p.pattern = CoveragePattern::spiral;
  p.goal = GoalMode::footprint;
  p.pick = GoalPick::greedy;
  p.probability_map.confirm_looks = 3;
  p.seed = 14;
  // No false alarm: looked-at cells only lose belief, so once the means' peaks are looked at the
  // UAVs are left to the pattern.
  p.sensor.false_alarm = 0.0;
  std::vector<UavState> uavs(3);
  const Point2 start[3] = {{2.5, 2.4}, {7.4, 7.5}, {5, 5}};
  for (int i = 0; i < 3; ++i) uavs[static_cast<std::size_t>(i)].position = start[i];
  Swarm swarm(map, p, uavs);
  REQUIRE_FALSE(swarm.pattern_chunks().empty());
  const std::vector<Point2> no_target;
  int flown = 0;
  for (int k = 0; k < 200; ++k) {
    swarm.step(swarm.cell_centre_sensor(no_target));
    std::set<int> held;
    for (int i = 0; i < 3; ++i) {
      const auto& tour = swarm.pattern_tours()[static_cast<std::size_t>(i)];
      CHECK(tour.size() <= 1);
      for (int j : tour) CHECK(held.insert(j).second);  // no chunk held by two UAVs
      if (!swarm.peak_plan().tours[static_cast<std::size_t>(i)].empty()) {
        // A planned peak comes first.
        const auto& plan = swarm.peak_plan();
        CHECK(swarm.uavs()[static_cast<std::size_t>(i)].goal == plan.peaks[plan.tours[static_cast<std::size_t>(i)].front()]);
      } else if (!tour.empty()) {
        // The goal is a point of its chunk whose cell no map has observed (or its blind first).
        const PatternChunk& c = swarm.pattern_chunks()[static_cast<std::size_t>(tour.front())];
        const Point2 goal = swarm.uavs()[static_cast<std::size_t>(i)].goal;
        CHECK(std::find(c.points.begin(), c.points.end(), goal) != c.points.end());
        ++flown;
      }
    }
  }
  CHECK(flown > 60);  // of 600 UAV steps (the rest chase the eroding peaks at the means)  // the spirals were flown, not only the peaks
}
