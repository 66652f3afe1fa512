// The visibility roadmap (runtime/roadmap.hpp) and the swarm options built on it: detours around
// obstacles (RouteMode::roadmap), the footprint mode's yaw onto the goal, greedy-goal hysteresis.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/roadmap.hpp"
#include "diffeomap/runtime/swarm.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;

namespace {
const Ring kSquare{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
// scenario1's U (the notch opens upwards) and a clockwise triangle.
const Ring kU{{3, 3}, {7, 3}, {7, 7}, {6, 7}, {6, 4.5}, {4, 4.5}, {4, 7}, {3, 7}};
const Ring kTriangle{{8, 8}, {8.5, 9.5}, {9.2, 8.2}};

double length(const std::vector<Point2>& path) {
  double s = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) s += (path[k] - path[k - 1]).norm();
  return s;
}
// Independent of the roadmap's own test: dense samples along the leg are in F.
bool leg_free(const FreeSpace& f, const Point2& a, const Point2& b) {
  for (int k = 0; k <= 400; ++k)
    if (!f.contains(a + (b - a) * (k / 400.0))) return false;
  return true;
}
Point2 random_free(const FreeSpace& f, std::mt19937_64& rng, double clearance) {
  std::uniform_real_distribution<double> u(0.0, 10.0);
  for (;;) {
    const Point2 p(u(rng), u(rng));
    if (f.contains(p) && f.clearance(p) >= clearance) return p;
  }
}
double wrap(double a) { return std::remainder(a, 2.0 * kPi); }
}  // namespace

TEST_CASE("roadmap: every path is admissible, from a to b, no shorter than the straight line",
          "[runtime][roadmap]") {
  const FreeSpace free(kSquare, {kU, kTriangle});
  const double clearance = 1e-4;
  const Roadmap map(free, 0.1, clearance);
  REQUIRE(map.nodes().size() >= 8);
  for (const Point2& n : map.nodes()) REQUIRE(free.clearance(n) >= 0.05);
  std::mt19937_64 rng(7);
  int detours = 0;
  for (int k = 0; k < 300; ++k) {
    const Point2 a = random_free(free, rng, 0.01), b = random_free(free, rng, 0.01);
    const std::vector<Point2> path = map.path(a, b);
    INFO("a = (" << a.x() << ", " << a.y() << "), b = (" << b.x() << ", " << b.y() << ")");
    REQUIRE(path.size() >= 2);
    REQUIRE(path.front() == a);
    REQUIRE(path.back() == b);
    REQUIRE(length(path) >= (b - a).norm() - 1e-12);
    for (std::size_t s = 1; s < path.size(); ++s) {
      REQUIRE(free.segment_clearance(path[s - 1], path[s]) >= 0.5 * clearance);
      REQUIRE(leg_free(free, path[s - 1], path[s]));
    }
    if (map.visible(a, b)) REQUIRE(path.size() == 2);
    else ++detours;
    const Point2 w = map.waypoint(a, b);
    REQUIRE(map.visible(a, w));
  }
  CHECK(detours > 30);  // the sample really exercises detours
}

TEST_CASE("roadmap: from below the U into its notch goes over an arm", "[runtime][roadmap]") {
  const FreeSpace free(kSquare, {kU});
  const Roadmap map(free, 0.1, 1e-4);
  const Point2 a(5, 2), b(5, 5.5);
  REQUIRE_FALSE(map.visible(a, b));
  const std::vector<Point2> path = map.path(a, b);
  REQUIRE(path.size() >= 4);
  double top = 0.0;
  for (const Point2& p : path) top = std::max(top, p.y());
  CHECK(top > 7.0);  // around an arm's end, the only way in
  // Shortest: (5,2) → below a bottom corner → up the side → over the arm's end → down to b.
  const double expected = (Point2(3, 3) - a).norm() + 4.0 + (b - Point2(4, 7)).norm() + 1.0;
  CHECK(length(path) == Approx(expected).margin(0.5));
  CHECK(map.waypoint(a, b) != b);
  CHECK(map.waypoint(a, Point2(8, 2)) == Point2(8, 2));  // in sight: the goal itself
}

TEST_CASE("roadmap: an empty roadmap finds nothing, points outside F have no path",
          "[runtime][roadmap]") {
  const Roadmap none;
  CHECK(none.path({1, 1}, {2, 2}).empty());
  CHECK(none.waypoint({1, 1}, {2, 2}) == Point2(2, 2));
  const FreeSpace free(kSquare, {kU});
  const Roadmap map(free, 0.1, 1e-4);
  CHECK(map.path({5, 3.5}, {1, 1}).empty());  // inside the U
  CHECK(map.path({1, 1}, {11, 1}).empty());   // outside Q
}

namespace {
// One UAV below the U whose only target mean lies in the notch: the straight pull drives it into
// the U's bottom wall.
struct WallCase {
  std::shared_ptr<IdentityTransform> map = std::make_shared<IdentityTransform>(kSquare, std::vector<Ring>{kU});
  SwarmParams params(RouteMode route) const {
    SwarmParams p;
    p.target_means = {{5.05, 5.55}};
    p.pick = GoalPick::greedy;
    p.control.gain = 0.3;
    p.route = route;
    p.probability_map.confirm_looks = 100;  // nothing is declared: the goal stays
    p.seed = 5;
    return p;
  }
  double closest_approach(RouteMode route, int steps, int* violations) const {
    UavState u;
    u.position = {5.0, 2.0};
    u.heading_rad = kPi / 2;
    Swarm s(map, params(route), {u});
    double best = 1e9;
    const double theta = s.params().control.max_turn_rad;
    for (int k = 0; k < steps; ++k) {
      const double before = s.uavs()[0].heading_rad;
      const StepReport r = s.step(Sensor{});
      const Segment2& m = r.moves[0];
      if (map->free_space().segment_clearance(m.a, m.b) <= 0.0) ++*violations;
      if (std::abs(wrap(s.uavs()[0].heading_rad - before)) > theta + 1e-9) ++*violations;
      best = std::min(best, (s.uavs()[0].position - Point2(5.05, 5.55)).norm());
    }
    return best;
  }
};
}  // namespace

TEST_CASE("route = roadmap: a UAV held by a wall detours round the obstacle to its goal",
          "[runtime][roadmap][swarm]") {
  const WallCase c;
  int violations = 0;
  // Regression: the direct law presses the UAV against the U's bottom wall (y = 3) for good.
  CHECK(c.closest_approach(RouteMode::direct, 200, &violations) > 2.0);
  CHECK(c.closest_approach(RouteMode::roadmap, 200, &violations) < 0.5);
  CHECK(violations == 0);  // no segment into an obstacle, no turn beyond θ_max
}

TEST_CASE("goal = footprint: a hovering UAV yaws onto its goal within the turn limit",
          "[runtime][swarm]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p;
  p.target_means = {{4.85, 5.05}};  // a cell centre
  p.pick = GoalPick::greedy;
  p.goal = GoalMode::footprint;
  p.control.gain = 0.3;
  p.probability_map.confirm_looks = 100;
  const double d = FovShape::from(p.sensor).center_offset();
  UavState u;
  u.position = {4.85 + d, 5.05};  // at the stand-off distance, but facing away from the goal
  u.heading_rad = 0.0;
  Swarm s(map, p, {u});
  const double theta = p.control.max_turn_rad;
  const std::int32_t goal_cell = *s.search_grid().grid.cell_of(Point2(4.85, 5.05));
  bool seen = false;
  for (int k = 0; k < 6 && !seen; ++k) {
    const double before = s.uavs()[0].heading_rad;
    s.step(Sensor{});
    REQUIRE(std::abs(wrap(s.uavs()[0].heading_rad - before)) <= theta + 1e-9);
    for (const FovCell& c : s.view(0)) seen = seen || c.cell == goal_cell;
  }
  CHECK(seen);
  CHECK((s.uavs()[0].position - Point2(4.85 + d, 5.05)).norm() < 0.1);  // it turned, not flew
}

namespace {
// A UAV wedged into the inner corner (4, 4.5) of the U's notch, a hair over δ/2 from both walls
// (where the safety step's bisection leaves a UAV pressed into a corner), facing into the corner:
// every direction within ±θ_max of its heading (165°..285°) meets a wall after ~1e-9 km. Its goal
// (the single target mean, in the notch) lies behind it.
struct CornerCase {
  std::shared_ptr<IdentityTransform> map = std::make_shared<IdentityTransform>(kSquare, std::vector<Ring>{kU});
  Point2 goal{5.05, 6.05};  // a cell centre: the greedy goal
  SwarmParams params(RouteMode route) const {
    SwarmParams p;
    p.target_means = {goal};
    p.pick = GoalPick::greedy;
    p.control.gain = 0.3;
    p.route = route;
    p.probability_map.confirm_looks = 100;
    p.seed = 5;
    return p;
  }
  UavState uav(const SwarmParams& p) const {
    UavState u;
    const double h = 0.5 * p.control.clearance + 1e-9;
    u.position = {4.0 + h, 4.5 + h};
    u.heading_rad = -3.0 * kPi / 4.0;  // 225°: into the corner
    return u;
  }
};
}  // namespace

/// Regression: a UAV held in a concave corner by the safety step (no admissible step within the
/// turn limit) yaws in place by θ_max towards its desired direction and leaves the corner, on both
/// routes (the goal is in sight, so the direct law escapes as well once it faces the goal): it is
/// more than 0.5 km away within 60 steps, never turns by more than θ_max, never leaves F. Before
/// the held-UAV yaw it kept heading into the corner and stayed there for good.
TEST_CASE("a UAV held in a concave corner yaws in place and leaves it", "[runtime][roadmap][swarm]") {
  const CornerCase c;
  const RouteMode route = GENERATE(RouteMode::direct, RouteMode::roadmap);
  INFO((route == RouteMode::direct ? "direct" : "roadmap"));
  const SwarmParams p = c.params(route);
  const UavState u0 = c.uav(p);
  const FreeSpace& free = c.map->free_space();
  // The setting: every direction the turn limit allows runs into a wall within 1e-3 km.
  const double theta = p.control.max_turn_rad;
  for (int k = -12; k <= 12; ++k) {
    const double a = u0.heading_rad + theta * k / 12.0;
    CHECK_FALSE(leg_free(free, u0.position, u0.position + 1e-3 * Vector2(std::cos(a), std::sin(a))));
  }
  Swarm s(c.map, p, {u0});
  // The first step is the held one: the safety step finds no admissible move (or one of rounding
  // size), the UAV stays and turns by exactly θ_max towards the goal side (clockwise from 225°).
  {
    const StepReport r = s.step(Sensor{});
    CHECK(r.safety[0] != SafetyAction::none);
    CHECK((s.uavs()[0].position - u0.position).norm() < 1e-6 * p.control.v_max * p.control.dt_s);
    CHECK(wrap(s.uavs()[0].heading_rad - u0.heading_rad) == Approx(-theta).margin(1e-12));
    CHECK((s.uavs()[0].goal - c.goal).norm() < 1e-12);
  }
  int violations = 0;
  double farthest = 0.0;
  for (int k = 1; k < 60; ++k) {
    const double before = s.uavs()[0].heading_rad;
    const StepReport r = s.step(Sensor{});
    const Segment2& m = r.moves[0];
    if (free.segment_clearance(m.a, m.b) <= 0.0 || !leg_free(free, m.a, m.b)) ++violations;
    if (std::abs(wrap(s.uavs()[0].heading_rad - before)) > theta + 1e-9) ++violations;
    farthest = std::max(farthest, (s.uavs()[0].position - u0.position).norm());
  }
  CHECK(farthest > 0.5);
  CHECK(violations == 0);
}

/// Footprint mode: a UAV 0.03 km from its greedy goal (closer than the footprint's near edge
/// d_x1 ≈ 0.073 km, so it cannot see it from there, whichever way it faces) brings the goal into
/// its footprint within 30 steps, within the turn limit, for start positions on four sides of the
/// goal and four headings. Regression: with the line of approach re-taken from the position every
/// step and the yaw onto the goal at any distance (before the fix), a UAV facing its goal from
/// there chased a stand-off point that turned with it and hovered by the goal for good.
TEST_CASE("goal = footprint: a UAV next to its goal backs off until it sees it",
          "[runtime][swarm]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  const Point2 goal(4.85, 5.05);  // a cell centre: the single-cell density peak
  SwarmParams p;
  p.target_means = {goal};
  p.pick = GoalPick::greedy;
  p.goal = GoalMode::footprint;
  p.control.gain = 0.3;
  p.probability_map.confirm_looks = 100;
  const int side = GENERATE(0, 1, 2, 3);     // the UAV east, north, west, south of the goal
  const int facing = GENERATE(0, 1, 2, 3);   // heading 0°, 90°, 180°, 270°
  INFO("side " << side << ", facing " << facing);
  const double a = side * kPi / 2.0;
  UavState u;
  u.position = goal + 0.03 * Vector2(std::cos(a), std::sin(a));
  u.heading_rad = facing * kPi / 2.0;
  Swarm s(map, p, {u});
  const FovShape& fov = s.fov_shape();
  REQUIRE(fov.dx1 > 0.03);  // the goal is not in view from the start
  REQUIRE_FALSE(in_fov(fov, p.sensor.orientation, u.position, u.heading_rad, goal));
  const double theta = p.control.max_turn_rad;
  const FreeSpace& free = map->free_space();
  int steps = -1;
  for (int k = 0; k < 30 && steps < 0; ++k) {
    const double before = s.uavs()[0].heading_rad;
    const StepReport r = s.step(Sensor{});
    INFO("step " << k);
    REQUIRE((s.uavs()[0].goal - goal).norm() < 1e-12);  // the goal stays the peak until seen
    REQUIRE(std::abs(wrap(s.uavs()[0].heading_rad - before)) <= theta + 1e-9);
    REQUIRE(free.segment_clearance(r.moves[0].a, r.moves[0].b) > 0.0);
    if (in_fov(fov, p.sensor.orientation, s.uavs()[0].position, s.uavs()[0].heading_rad, goal)) steps = k + 1;
  }
  CHECK(steps > 0);
}

/// Footprint mode, regression (found in review): when the stand-off point d̄ short of the goal on
/// the fixed line of approach falls inside an obstacle, the line is turned until its stand-off
/// point is in F. Before, the UAV aimed at the goal itself, sat on it (closer than the footprint's
/// near edge, so the yaw never fired and the line was never re-chosen) and never saw it again: here
/// from step 3 to the end of a 300-step run. Now no goal stays out of view for 60 steps.
TEST_CASE("goal = footprint: a stand-off point inside an obstacle turns the line of approach",
          "[runtime][swarm]") {
  const Ring block{{4.99, 4.82}, {5.11, 4.82}, {5.11, 4.94}, {4.99, 4.94}};
  auto map = std::make_shared<IdentityTransform>(kSquare, std::vector<Ring>{block});
  SwarmParams p;
  p.target_means = {{5.05, 5.05}};
  p.pick = GoalPick::greedy;
  p.goal = GoalMode::footprint;
  p.control.gain = 0.3;
  p.probability_map.confirm_looks = 100;
  // Roadmap only: with the direct law this UAV first runs into the block's underside, desired
  // direction straight into it, and stays there (the limitation RouteMode::roadmap exists for).
  p.route = RouteMode::roadmap;
  UavState u;
  u.position = {5.05, 4.75};
  u.heading_rad = kPi / 2.0;
  Swarm s(map, p, {u});
  const double theta = p.control.max_turn_rad;
  // The longest run of steps with one goal that is not in view (a new goal, or a look, ends it).
  int longest = 0, run = 0;
  Point2 held_goal = s.uavs()[0].goal;
  for (int k = 0; k < 300; ++k) {
    const double before = s.uavs()[0].heading_rad;
    const StepReport r = s.step(Sensor{});
    REQUIRE(map->free_space().segment_clearance(r.moves[0].a, r.moves[0].b) > 0.0);
    REQUIRE(std::abs(wrap(s.uavs()[0].heading_rad - before)) <= theta + 1e-9);
    const Point2 goal = s.uavs()[0].goal;
    const auto goal_cell = s.search_grid().grid.cell_of(goal);
    REQUIRE(goal_cell);
    bool seen = false;
    for (const FovCell& c : s.view(0)) seen = seen || c.cell == *goal_cell;
    run = (seen || (goal - held_goal).norm() > 1e-12) ? 0 : run + 1;
    held_goal = goal;
    longest = std::max(longest, run);
  }
  CHECK(longest < 60);
}

TEST_CASE("roadmap: path_lengths equals the length of path() for every pair", "[runtime][roadmap]") {
  const FreeSpace free(kSquare, {kU, kTriangle});
  const Roadmap map(free, 0.1, 1e-4);
  std::mt19937_64 rng(11);
  std::vector<Point2> from, to;
  for (int k = 0; k < 12; ++k) from.push_back(random_free(free, rng, 0.01));
  for (int k = 0; k < 15; ++k) to.push_back(random_free(free, rng, 0.01));
  from.push_back({5.0, 3.5});  // inside the U: no path from it
  to.push_back({8.5, 8.6});    // inside the triangle: no path to it
  const std::vector<std::vector<double>> lengths = map.path_lengths(from, to);
  REQUIRE(lengths.size() == from.size());
  int detours = 0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    REQUIRE(lengths[i].size() == to.size());
    for (std::size_t j = 0; j < to.size(); ++j) {
      const std::vector<Point2> path = map.path(from[i], to[j]);
      INFO("pair " << i << ", " << j);
      if (path.empty()) {
        CHECK(std::isinf(lengths[i][j]));
        continue;
      }
      CHECK(lengths[i][j] == Approx(length(path)).epsilon(1e-12));
      detours += path.size() > 2;
    }
  }
  CHECK(detours > 20);  // most pairs go round the U or the triangle
}

namespace {
// The shortest route from a to b over the roadmap's nodes, by brute force: every leg from a and
// into b tested with visible(), node_legs[i][k] the legs between nodes, then Dijkstra on the
// dense matrix.
double brute_force_length(const Roadmap& map, const std::vector<std::vector<double>>& node_legs, const Point2& a,
                          const Point2& b) {
  const std::vector<Point2>& nodes = map.nodes();
  const std::size_t n = nodes.size();
  const double none = std::numeric_limits<double>::infinity();
  if (map.visible(a, b)) return (b - a).norm();
  std::vector<double> dist(n, none);
  std::vector<std::uint8_t> done(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (map.visible(a, nodes[i])) dist[i] = (a - nodes[i]).norm();
  double best = none;
  for (;;) {
    std::size_t i = n;
    for (std::size_t k = 0; k < n; ++k)
      if (!done[k] && dist[k] < none && (i == n || dist[k] < dist[i])) i = k;
    if (i == n) break;
    done[i] = 1;
    if (map.visible(nodes[i], b)) best = std::min(best, dist[i] + (b - nodes[i]).norm());
    for (std::size_t k = 0; k < n; ++k) dist[k] = std::min(dist[k], dist[i] + node_legs[i][k]);
  }
  return best;
}
}  // namespace

TEST_CASE("roadmap: path() and path_lengths() over a field of obstacles are the brute-force shortest routes",
          "[runtime][roadmap]") {
  // A jittered 5 × 5 lattice of rotated squares: over 64 nodes, so the raster pre-test is on,
  // and most pairs are hidden. path() and path_lengths() test the legs at their ends lazily and
  // stop early; the brute force tests every leg.
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3), half(0.25, 0.45), turn(0.0, kPi);
  std::vector<Ring> blocks;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      const Point2 c(1.0 + 2.0 * i + jitter(rng), 1.0 + 2.0 * j + jitter(rng));
      const double h = half(rng), t = turn(rng);
      Ring r;
      for (int k = 0; k < 4; ++k)
        r.push_back(c + h * std::sqrt(2.0) * Vector2(std::cos(t + k * kPi / 2), std::sin(t + k * kPi / 2)));
      blocks.push_back(r);
    }
  const FreeSpace free(kSquare, blocks);
  const Roadmap map(free, 0.05, 1e-4);
  const std::vector<Point2>& nodes = map.nodes();
  REQUIRE(nodes.size() > 64);
  const double none = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> node_legs(nodes.size(), std::vector<double>(nodes.size(), none));
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (std::size_t k = 0; k < nodes.size(); ++k)
      if (i != k && map.visible(nodes[i], nodes[k])) node_legs[i][k] = (nodes[i] - nodes[k]).norm();
  std::vector<Point2> from, to;
  for (int k = 0; k < 12; ++k) from.push_back(random_free(free, rng, 0.01));
  for (int k = 0; k < 12; ++k) to.push_back(random_free(free, rng, 0.01));
  const std::vector<std::vector<double>> lengths = map.path_lengths(from, to);
  int detours = 0;
  for (std::size_t i = 0; i < from.size(); ++i)
    for (std::size_t j = 0; j < to.size(); ++j) {
      INFO("pair " << i << ", " << j);
      const double reference = brute_force_length(map, node_legs, from[i], to[j]);
      const std::vector<Point2> path = map.path(from[i], to[j]);
      if (std::isinf(reference)) {
        CHECK(path.empty());
        CHECK(std::isinf(lengths[i][j]));
        continue;
      }
      REQUIRE(path.size() >= 2);
      CHECK(path.front() == from[i]);
      CHECK(path.back() == to[j]);
      CHECK(length(path) == Approx(reference).epsilon(1e-12));
      CHECK(lengths[i][j] == Approx(reference).epsilon(1e-12));
      for (std::size_t s = 1; s < path.size(); ++s) CHECK(map.visible(path[s - 1], path[s]));
      detours += path.size() > 2;
    }
  CHECK(detours > 80);  // most of the 144 pairs go round a block
}
