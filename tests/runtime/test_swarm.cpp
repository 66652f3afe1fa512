// Whole-swarm runs on the identity map: targets found, no incursion, stage switch.
#include <catch2/catch.hpp>
#include <memory>
#include <cmath>
#include <limits>
#include <random>

#include "../common/error_checks.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/swarm.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;

namespace {
const Ring kSquare{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
const Ring kU{{3, 3}, {7, 3}, {7, 7}, {6, 7}, {6, 4.5}, {4, 4.5}, {4, 7}, {3, 7}};

bool crosses(const Ring& poly, const Segment2& s) {
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point2& c = poly[i];
    const Point2& d = poly[(i + 1) % poly.size()];
    const double d1 = cross(s.b - s.a, c - s.a), d2 = cross(s.b - s.a, d - s.a);
    const double d3 = cross(d - c, s.a - c), d4 = cross(d - c, s.b - c);
    if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
      return true;
  }
  return point_in_ring(s.b, poly);
}

SwarmParams scenario_params() {
  SwarmParams p;
  p.target_means = {{1.5, 1.5}, {8.5, 1.5}, {5, 5.8}, {1.5, 8.5}, {8.5, 8.5}, {5, 9}};
  p.seed = 11;
  return p;
}
std::vector<UavState> five() {
  std::vector<UavState> u(5);
  const Point2 start[5] = {{1, 5}, {2, 2}, {9, 5}, {5, 1}, {8, 9}};
  for (int i = 0; i < 5; ++i) {
    u[i].position = start[i];
    u[i].heading_rad = 0.3 * i;
  }
  return u;
}
}  // namespace

TEST_CASE("swarm: identity map, the loop declares true targets", "[runtime][swarm]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p = scenario_params();
  int true_found = 0, runs = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    p.seed = seed;
    Swarm swarm(map, p, five());
    std::vector<Point2> truth = p.target_means;
    for (int k = 0; k < 500 && !truth.empty(); ++k) {
      const StepReport r = swarm.step(swarm.cell_centre_sensor(truth));
      for (const Declaration& d : r.declared)
        for (std::size_t t = 0; t < truth.size(); ++t)
          if (swarm.search_grid().grid.cell_of(truth[t]) == d.cell) {
            truth.erase(truth.begin() + static_cast<long>(t));
            ++true_found;
            break;
          }
      for (const Segment2& s : r.moves) REQUIRE(point_in_ring(s.b, kSquare));
    }
    ++runs;
  }
  // Literal Lloyd (the paper's defaults) stalls near truncated Gaussians (search.md), and the
  // simulator measures Table 2; here the loop must declare true targets at all.
  CHECK(runs == 3);
  CHECK(true_found >= 2);
}

TEST_CASE("swarm: obstacles seen only by the safety step are never entered", "[runtime][swarm]") {
  // The identity map knows nothing of the U, so Lloyd drives UAVs straight at it: the safety
  // step alone has to keep every segment out.
  auto map = std::make_shared<IdentityTransform>(kSquare, std::vector<Ring>{kU});
  SwarmParams p = scenario_params();
  p.target_means = {{5, 3.9}, {5, 6.5}, {3.5, 7.5}};  // priors around and inside the U
  std::vector<UavState> u = five();
  Swarm swarm(map, p, u);
  int adjusted = 0;
  for (int k = 0; k < 300; ++k) {
    const StepReport r = swarm.step(swarm.cell_centre_sensor({}));
    for (std::size_t i = 0; i < r.moves.size(); ++i) {
      REQUIRE(!crosses(kU, r.moves[i]));
      if (r.safety[i] != SafetyAction::none) ++adjusted;
    }
  }
  CHECK(adjusted > 0);
}

TEST_CASE("swarm: stage switch T1 -> T2 when a UAV settles (eq. 8)", "[runtime][swarm]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(2.0));
  SwarmParams p;
  p.target_means = {{1.0, 1.0}};
  p.sigma = 0.3;
  p.stage.stop_tolerance = 0.12;
  std::vector<UavState> u(1);
  u[0].position = {0.3, 0.3};
  Swarm swarm(map, p, u);
  int switched_at = -1;
  for (int k = 0; k < 200 && switched_at < 0; ++k) {
    swarm.step(Sensor{});
    if (swarm.uavs()[0].stage == Stage::T2) switched_at = k;
  }
  CHECK(switched_at > 0);
  CHECK(swarm.probability_map(0).stage() == Stage::T2);
}

TEST_CASE("swarm: fov rule and information stage switch run", "[runtime][swarm]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p = scenario_params();
  p.probability_map.rule = UpdateRule::fov;
  p.cell_size = 0.25;
  p.stage_switch = StageSwitch::information;
  p.stage.stagnation_steps = 5;
  p.stage.stagnation_change = 1e-3;
  Swarm swarm(map, p, five());
  for (int k = 0; k < 60; ++k) swarm.step(swarm.cell_centre_sensor(p.target_means));
  double total = 0.0;
  for (double v : swarm.probability_map(0).tp()) total += v;
  CHECK(total == Catch::Detail::Approx(1.0).epsilon(0.05));  // single-target posterior, fused
}

TEST_CASE("swarm: step with velocities applies the speed and turn limits", "[runtime][swarm]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  std::vector<UavState> u(1);
  u[0].position = {5, 5};
  Swarm swarm(map, scenario_params(), u);
  // Slower than v_max: flown as asked.
  StepReport r = swarm.step(Sensor{}, {std::vector<Vector2>{Vector2(0.05, 0.0)}});
  CHECK((r.moves[0].b - Point2(5.05, 5.0)).norm() < 1e-12);
  CHECK(r.safety[0] == SafetyAction::none);
  CHECK(swarm.uavs()[0].heading_rad == 0.0);
  // Faster than v_max = 0.1 km/s: saturated (eq. 34).
  r = swarm.step(Sensor{}, {std::vector<Vector2>{Vector2(3.0, 0.0)}});
  CHECK((r.moves[0].b - r.moves[0].a).norm() == Catch::Detail::Approx(0.1));
  // A right angle from heading 0: turned by θ_max = 60° only (eq. 35-37).
  r = swarm.step(Sensor{}, {std::vector<Vector2>{Vector2(0.0, 0.1)}});
  CHECK(swarm.uavs()[0].heading_rad == Catch::Detail::Approx(kPi / 3.0));
  // Zero: the UAV hovers and keeps its heading.
  r = swarm.step(Sensor{}, {std::vector<Vector2>{Vector2(0.0, 0.0)}});
  CHECK(r.moves[0].a == r.moves[0].b);
  CHECK(swarm.uavs()[0].heading_rad == Catch::Detail::Approx(kPi / 3.0));
  CHECK(swarm.steps() == 4);
}

TEST_CASE("swarm: step with velocities senses and fuses as step() does", "[runtime][swarm]") {
  // Sensing, declarations and fusion come before the motion: from one state, one step of each
  // kind leaves the same maps, neighbours and generator (only the poses differ).
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p = scenario_params();
  std::vector<UavState> start = five();
  start[1].position = {1.5, 5.0};  // within R_C of UAV 0
  Swarm lloyd(map, p, start), flown(map, p, start);
  const StepReport a = lloyd.step(lloyd.cell_centre_sensor(p.target_means));
  const StepReport b = flown.step(flown.cell_centre_sensor(p.target_means), {std::vector<Vector2>(5, Vector2(0.0, 0.0))});
  CHECK(a.declared.size() == b.declared.size());
  CHECK(a.neighbours == b.neighbours);
  CHECK(lloyd.rng() == flown.rng());
  for (int i = 0; i < 5; ++i) {
    CHECK(lloyd.probability_map(i).tp() == flown.probability_map(i).tp());
    CHECK(flown.uavs()[i].position == start[i].position);
  }
}

TEST_CASE("swarm: no desired velocity takes a UAV into an obstacle", "[runtime][swarm]") {
  // Half the UAVs aim straight at the U's inside, half fly random velocities up to 3 v_max.
  auto map = std::make_shared<IdentityTransform>(kSquare, std::vector<Ring>{kU});
  Swarm swarm(map, scenario_params(), five());
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> v(-0.3, 0.3);
  int adjusted = 0;
  for (int k = 0; k < 2000; ++k) {
    std::vector<Vector2> desired(5);
    for (int i = 0; i < 5; ++i)
      desired[i] = i % 2 ? Vector2(v(rng), v(rng)) : Vector2(Point2(5, 4) - swarm.uavs()[i].position);
    const StepReport r = swarm.step(Sensor{}, {desired});
    for (std::size_t i = 0; i < r.moves.size(); ++i) {
      REQUIRE(!crosses(kU, r.moves[i]));
      REQUIRE(point_in_ring(r.moves[i].b, kSquare));
      if (r.safety[i] != SafetyAction::none) ++adjusted;
    }
  }
  CHECK(adjusted > 0);
}

TEST_CASE("swarm: an embedder's bad input throws one line naming the value", "[runtime][swarm][boundary]") {
  // Issue 32: these were assertions (an abort in Release builds' callers, no message in Python).
  using test::check_message;
  using test::error_of;
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto rejected = [&](auto edit, std::initializer_list<const char*> fragments) {
    SwarmParams p = scenario_params();
    std::vector<UavState> u = five();
    edit(p, u);
    check_message(error_of([&] { const Swarm swarm(map, p, u); }), "Swarm: ", fragments);
  };
  check_message(error_of([&] { const Swarm swarm(nullptr, scenario_params(), five()); }), "Swarm: ", {"no transform"});
  rejected([](SwarmParams&, std::vector<UavState>& u) { u.clear(); }, {"no UAVs"});
  rejected([](SwarmParams& p, auto&) { p.cell_size = 0.0; }, {"cell_size = 0", "> 0"});
  rejected([&](SwarmParams& p, auto&) { p.cell_size = nan; }, {"cell_size = nan"});
  rejected([](SwarmParams& p, auto&) { p.cell_size = 1e-4; }, {"cell_size = 0.0001 gives", "cells", "at most"});
  rejected([](SwarmParams& p, auto&) { p.control.dt_s = -1.0; }, {"dt_s = -1"});
  rejected([](SwarmParams& p, auto&) { p.control.v_max = 0.0; }, {"v_max = 0"});
  rejected([](SwarmParams& p, auto&) { p.control.max_turn_rad = -0.1; }, {"max_turn_rad = -0.1", ">= 0"});
  rejected([](SwarmParams& p, auto&) { p.control.clearance = -1e-3; }, {"clearance = -0.001"});
  rejected([](SwarmParams& p, auto&) { p.sigma = 0.0; }, {"sigma = 0"});
  rejected([](SwarmParams& p, auto&) { p.probability_map.confirm_looks = 300; }, {"confirm_looks = 300", "[0, 250]"});
  rejected([](SwarmParams& p, auto&) {
    p.route = RouteMode::roadmap;
    p.roadmap.margin = p.control.clearance;
  }, {"roadmap.margin", "must exceed clearance"});
  rejected([](SwarmParams&, std::vector<UavState>& u) { u[2].position = {12, 5}; },
           {"UAV 2 starts at (12, 5)", "not in the free space"});
  rejected([&](SwarmParams&, std::vector<UavState>& u) { u[1].position = {nan, 5}; }, {"UAV 1 starts at (nan, 5)"});
  rejected([&](SwarmParams&, std::vector<UavState>& u) { u[0].heading_rad = nan; }, {"UAV 0", "heading_rad = nan"});

  Swarm swarm(map, scenario_params(), five());
  std::vector<Vector2> velocities(5, Vector2::Zero());
  velocities[4].x() = std::numeric_limits<double>::infinity();
  check_message(error_of([&] { swarm.step(swarm.cell_centre_sensor({}), {velocities}); }),
                "Swarm::step: ", {"UAV 4", "not finite"});
  velocities.pop_back();
  check_message(error_of([&] { swarm.step(swarm.cell_centre_sensor({}), {velocities}); }),
                "Swarm::step: ", {"4 velocities for 5 UAVs"});
  CHECK(swarm.steps() == 0);  // every refusal left the swarm as it was
}
