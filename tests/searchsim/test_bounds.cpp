// Bounds (issue 14): the lower bound on the time to find all is a floor under every algorithm's
// time, grows with the targets, and equals a hand computation on one UAV and one target; the
// min-makespan plan is the brute-force minimum; the oracle is safe and finds everything; the
// explanation counts what it says; the scenario generator hides its targets.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "bounds.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/formats/scenario.hpp"
#include "explain.hpp"
#include "mapcache.hpp"
#include "scenario_sets.hpp"
#include "sim.hpp"

using namespace searchsim;

namespace {

const std::string kTiny = std::string(DIFFEOMAP_TEST_DATA) + "/scenarios/tiny.json";

std::unique_ptr<World> tiny_world(diffeomap::formats::Scenario s = diffeomap::formats::read_scenario(kTiny)) {
  auto map = load_transform("identity", s.environment_path);
  return make_world(s, map, "");
}

Pose2 pose(double x, double y, double h = 0.0) {
  Pose2 p;
  p.position = Point2(x, y);
  p.heading_rad = h;
  return p;
}

}  // namespace

TEST_CASE("time bound: one UAV, one target, by hand", "[searchsim][bounds]") {
  diffeomap::formats::Scenario s = diffeomap::formats::read_scenario(kTiny);
  s.sigma = 1.0;  // prior 1/√(2π) ≈ 0.399 at the target: two positive looks needed
  const auto w = tiny_world(s);
  GroundTruth truth;
  truth.start = {pose(0.2, 0.2)};
  truth.means = {Point2(0.55, 1.55)};  // a cell centre: the target's cell centre is the target
  truth.targets = truth.means;
  // Table 1's footprint: d_x1 = 0.1·(tan 45° − tan 15°) = 0.0732 km, d_x2 = 0.1·(tan 75° − tan 45°)
  // = 0.2732 km, d_y = 0.1·tan 30° / cos 45° = 0.0816 km; far reach R = hypot(d_x2, d_y) = 0.2851.
  CHECK(fov_far_reach(w->fov) == Approx(0.2851).epsilon(1e-3));
  // Distance 1.3946 km − R = 1.1095 km at 0.1 km per step: 12 steps. Declaration: odds 0.399/0.601 =
  // 0.664, times P0·exp(−λ·d_x1²)/p_a = 8.95 per look: 5.94 after one look, 53.2 after two > 9
  // (P_max 0.9): two looks, one step after the first. 12 + 1 steps of 1 s.
  const auto looks = declaration_looks(1.0 / std::sqrt(2.0 * diffeomap::kPi), w->sensor, w->fov);
  REQUIRE(looks);
  CHECK(*looks == 2);
  const auto bound = time_bound_s(*w, truth);
  REQUIRE(bound);
  CHECK(*bound == Approx(13.0));
  // A second UAV may look in the same step: the two looks then need no extra step.
  truth.start.push_back(pose(0.2, 0.3));
  CHECK(*time_bound_s(*w, truth) <= 12.0);
  // A target inside the obstacle can never be declared: no bound.
  truth.targets = {Point2(1.05, 1.05)};
  CHECK_FALSE(time_bound_s(*w, truth));
}

TEST_CASE("time bound: grows with the targets (fixed seed)", "[searchsim][bounds]") {
  const auto w = tiny_world();
  std::mt19937_64 rng(14);
  for (int trial = 0; trial < 5; ++trial) {
    GroundTruth truth;
    truth.start = {pose(0.2, 0.2), pose(1.8, 1.8, diffeomap::kPi)};
    std::vector<Point2> all;
    while (all.size() < static_cast<size_t>(kMaxExactTargets)) all.push_back(*random_free_point(w->free, rng, 0.2));
    double previous = 0.0;
    for (size_t n = 1; n <= all.size(); ++n) {
      truth.targets.assign(all.begin(), all.begin() + n);
      truth.means = truth.targets;
      const auto b = time_bound_s(*w, truth);
      REQUIRE(b);
      CHECK(*b >= previous);
      previous = *b;
    }
  }
}

TEST_CASE("time bound: below every algorithm's time to find all", "[searchsim][bounds]") {
  const auto w = tiny_world();
  int successes = 0;
  for (AlgorithmKind a : {AlgorithmKind::coverage, AlgorithmKind::sweep, AlgorithmKind::random, AlgorithmKind::oracle})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const RunResult r = run_once(*w, a, seed, RunOptions{});
      const auto b = time_bound_s(*w, r.truth);
      REQUIRE(b);
      CHECK(*b > 0.0);
      if (!r.metrics.time_all_s) continue;
      ++successes;
      CHECK(*r.metrics.time_all_s >= *b);
    }
  CHECK(successes >= 6);  // the comparison was made, not skipped
}

TEST_CASE("min_makespan: the brute-force minimum over assignments and orders", "[searchsim][bounds]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> cost(0.0, 20.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int uavs = 2, n = 4;
    TourCosts c;
    c.from_start.assign(uavs, std::vector<double>(n));
    for (auto& row : c.from_start)
      for (double& x : row) x = std::round(cost(rng));
    c.between.assign(n, std::vector<double>(n, 0.0));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) c.between[i][j] = i == j ? 0.0 : std::round(cost(rng));
    c.declare.assign(n, 1.0);
    // Brute force: every split (UAV of each target) and every order within each tour.
    double best = std::numeric_limits<double>::infinity();
    for (int split = 0; split < (1 << n); ++split) {
      std::vector<int> a, b;
      for (int j = 0; j < n; ++j) ((split >> j) & 1 ? b : a).push_back(j);
      double best_a = std::numeric_limits<double>::infinity(), best_b = best_a;
      do best_a = std::min(best_a, tour_makespan(c, 0, a)); while (std::next_permutation(a.begin(), a.end()));
      do best_b = std::min(best_b, tour_makespan(c, 1, b)); while (std::next_permutation(b.begin(), b.end()));
      best = std::min(best, std::max(best_a, best_b));
    }
    const MakespanPlan plan = min_makespan(c);
    CHECK(plan.makespan == Approx(best));
    double worst = 0.0;
    int visited = 0;
    for (int u = 0; u < uavs; ++u) {
      worst = std::max(worst, tour_makespan(c, u, plan.tours[u]));
      visited += static_cast<int>(plan.tours[u].size());
    }
    CHECK(worst == Approx(plan.makespan));
    CHECK(visited == n);
  }
}

TEST_CASE("oracle: safe, finds every target, and no faster than the bound", "[searchsim][bounds][oracle]") {
  const auto w = tiny_world();
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const RunResult r = run_once(*w, AlgorithmKind::oracle, seed, RunOptions{});
    CHECK(r.metrics.incursions == 0);
    CHECK(r.metrics.kinematic_violations == 0);
    REQUIRE(r.metrics.time_all_s);
    CHECK(*r.metrics.time_all_s >= *time_bound_s(*w, r.truth));
  }
}

TEST_CASE("moving targets: the referee follows them, the oracle intercepts, the bound stays below", "[searchsim][motion]") {
  diffeomap::formats::Scenario s = diffeomap::formats::read_scenario(kTiny);
  // A drift towards the obstacle and the edge (3 m/s, km units) and a strong diffusion: the
  // targets cross several cells within the 120 s horizon.
  s.motion = diffeomap::formats::TargetMotion{{Vector2(0.003, 0.0), Vector2(0.0, 0.003)}, 2e-5};
  const auto w = tiny_world(s);
  int successes = 0;
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const RunResult oracle = run_once(*w, AlgorithmKind::oracle, seed, RunOptions{});
    REQUIRE(oracle.truth.paths.size() == 121);
    CHECK(oracle.truth.paths.front() != oracle.truth.paths.back());
    CHECK(oracle.metrics.target_incursions == 0);
    CHECK(oracle.metrics.incursions == 0);
    const auto bound = time_bound_s(*w, oracle.truth);
    REQUIRE(bound);
    // (A run can fail: the baselines' rule declares false targets, and a cell is judged once, so
    // a target that walks into a falsely declared cell is not found there.)
    if (oracle.success()) {
      ++successes;
      CHECK(*bound <= *oracle.metrics.time_all_s);
    }
    // The coverage search runs on the same moving truth (same streams) and predicts its maps.
    const RunResult coverage = run_once(*w, AlgorithmKind::coverage, seed, RunOptions{});
    CHECK(coverage.truth.paths == oracle.truth.paths);
    CHECK(coverage.metrics.target_incursions == 0);
  }
  CHECK(successes >= 3);
}

TEST_CASE("coverage bound: the whole mass when the swarm can sweep everything", "[searchsim][bounds]") {
  const auto w = tiny_world();
  const std::vector<Point2> means{Point2(0.5, 1.5), Point2(1.5, 0.5)};
  // Area of every cell: all of both targets' mass (normalised over the free cells).
  CHECK(expected_targets_in_best_area(*w, means, 4.0) == Approx(2.0).epsilon(1e-9));
  const double small = expected_targets_in_best_area(*w, means, 0.2), more = expected_targets_in_best_area(*w, means, 0.5);
  CHECK(small > 0.0);
  CHECK(small < more);
  CHECK(more < 2.0);
  // Table 1's swarm over 500 s: 5 × 0.163 km × 0.1 km/s × 500 s ≈ 41 km² (issue 14).
  diffeomap::formats::Scenario s = diffeomap::formats::read_scenario(kTiny);
  s.uav_count = 5;
  CHECK(sweepable_area(*tiny_world(s), 500.0) == Approx(40.8).epsilon(1e-2));
}

TEST_CASE("explain: goal switches, holds, detours and time near an undeclared target", "[searchsim][explain]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // A 10 × 10 grid of unit cells: the goal (0, 0) is in cell 0.
  const auto grid = diffeomap::runtime::CellGrid::over({Point2(0, 0), Point2(10, 10)}, 10, 10);
  ExplainRecorder rec(0.3, 1.0, 1, {Point2(1.0, 0.0)}, {7}, grid);
  Reading sees, blind;
  sees.cells.push_back({7, 0.9});
  sees.cells.push_back({0, 0.5});
  auto note = [](Point2 goal, bool held, bool detour) {
    UavStepNote n;
    n.goal = goal;
    n.held = held;
    n.detour = detour;
    return n;
  };
  rec.record(0.0, {pose(0.0, 0.0)}, {blind}, {note(Point2(5, 5), false, false)}, {nan});   // far
  rec.record(1.0, {pose(0.8, 0.0)}, {blind}, {note(Point2(5.1, 5), true, true)}, {nan});   // near, blind
  rec.record(2.0, {pose(0.9, 0.0)}, {sees}, {note(Point2(0, 0), false, true)}, {2.0});     // near, sees, declared
  rec.record(3.0, {pose(1.0, 0.0)}, {sees}, {note(Point2(0, 0.1), false, false)}, {2.0});  // declared: not near
  const Explanation& e = rec.result();
  REQUIRE(e.uavs.size() == 1);
  CHECK(e.goals_reported);
  CHECK(e.uavs[0].goal_switches == 1);  // (5.1, 5) → (0, 0) only: 0.1 jumps are drift
  CHECK(e.uavs[0].held_steps == 1);
  CHECK(e.uavs[0].detours == 1);
  CHECK(e.uavs[0].detour_steps == 2);
  CHECK(e.uavs[0].near_undeclared_s == Approx(2.0));
  CHECK(e.uavs[0].near_in_view_s == Approx(1.0));
  // Goals while the target was undeclared (t = 0, 1, 2): their distances to it, and one step with
  // the goal's cell in view.
  CHECK(e.uavs[0].goal_steps == 3);
  CHECK(e.uavs[0].mean_goal_to_target == Approx((std::hypot(4.0, 5.0) + std::hypot(4.1, 5.0) + 1.0) / 3.0));
  CHECK(e.uavs[0].goal_in_view_s == Approx(1.0));
  REQUIRE(e.targets.size() == 1);
  CHECK(*e.targets[0].declared_s == Approx(2.0));
  CHECK(e.targets[0].closest_undeclared == Approx(0.1));
  CHECK(e.targets[0].looks_undeclared == 1);
  CHECK(explanation_json(e)["uavs"][0]["held_steps"] == 1);
}

TEST_CASE("explain: a run's tallies are consistent", "[searchsim][explain]") {
  const auto w = tiny_world();
  RunOptions opt;
  opt.explain = true;
  const RunResult r = run_once(*w, AlgorithmKind::coverage, 2, opt);
  REQUIRE(r.explanation);
  const Explanation& e = *r.explanation;
  CHECK(e.goals_reported);
  CHECK(e.near_distance == Approx(fov_far_reach(w->fov)));
  double near = 0.0;
  int held = 0;
  for (const UavExplanation& u : e.uavs) {
    CHECK(u.near_in_view_s <= u.near_undeclared_s);
    CHECK(u.goal_in_view_s <= u.goal_steps * w->scenario.dt_s);
    CHECK(u.goal_steps <= r.steps + 1);
    CHECK(u.held_steps + u.shortened_steps <= r.steps + 1);
    near += u.near_undeclared_s;
    held += u.held_steps;
  }
  CHECK(near > 0.0);  // every target was found, so some UAV came near each
  // the run's own tally of held UAV-steps (bench JSON's held_s) is the explanation's sum, and it
  // is kept without --explain too
  CHECK(r.held_uav_steps == held);
  CHECK(run_once(*w, AlgorithmKind::coverage, 2, RunOptions{}).held_uav_steps == held);
  for (const TargetExplanation& t : e.targets) {
    CHECK(t.declared_s.has_value() == r.success());
    CHECK(t.looks_undeclared >= 1);
  }
}

TEST_CASE("scenario sets: targets free, apart, and more hidden than uniform points", "[searchsim][sets]") {
  // A 10 km square with a U (bay opening north) and a bar.
  const FreeSpace free({{0, 0}, {10, 0}, {10, 10}, {0, 10}},
                       {{{2, 2}, {5, 2}, {5, 6}, {4, 6}, {4, 3}, {3, 3}, {3, 6}, {2, 6}}, {{6, 7}, {9, 7}, {9, 7.5}, {6, 7.5}}});
  std::mt19937_64 rng(1402);
  const std::vector<Point2> t = hidden_targets(free, rng, 6);
  REQUIRE(t.size() == 6);
  double hidden = 0.0, uniform = 0.0;
  for (size_t i = 0; i < t.size(); ++i) {
    CHECK(free.contains(t[i], kTargetClearanceKm));
    for (size_t j = 0; j < i; ++j) CHECK((t[i] - t[j]).norm() >= kTargetSeparationKm);
    hidden += hiddenness(free, t[i]) / t.size();
  }
  const int samples = 200;
  for (int k = 0; k < samples; ++k) uniform += hiddenness(free, *random_free_point(free, rng, kTargetClearanceKm)) / samples;
  CHECK(hidden > uniform);
}
