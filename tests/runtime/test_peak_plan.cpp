// The belief-peak plan (GoalPlan::peaks): the min-makespan plan is never worse than the greedy
// one and visits every target once; belief peaks sit at the prior's means and vanish when found;
// drifting peaks keep their match; a swarm keeps its plan between replans and gives every peak
// one UAV.
#include <catch2/catch.hpp>

#include <algorithm>
#include <memory>
#include <numeric>
#include <random>

#include "diffeomap/runtime/makespan.hpp"
#include "diffeomap/runtime/peak_plan.hpp"
#include "diffeomap/runtime/swarm.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;

namespace {

/// Random costs of `uavs` UAVs and `n` targets from points in a 100-step square (so the triangle
/// inequality holds, as for path lengths).
TourCosts random_costs(std::mt19937_64& rng, int uavs, int n) {
  std::uniform_real_distribution<double> coord(0.0, 100.0);
  auto point = [&] { return Point2(coord(rng), coord(rng)); };
  std::vector<Point2> start(uavs), target(n);
  for (Point2& p : start) p = point();
  for (Point2& p : target) p = point();
  TourCosts c;
  c.from_start.assign(uavs, std::vector<double>(n));
  for (int u = 0; u < uavs; ++u)
    for (int j = 0; j < n; ++j) c.from_start[u][j] = (target[j] - start[u]).norm();
  c.between.assign(n, std::vector<double>(n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c.between[i][j] = (target[j] - target[i]).norm();
  c.declare.assign(n, 4.0);
  return c;
}

/// Every target index 0..n−1 in exactly one tour.
bool visits_each_once(const std::vector<std::vector<int>>& tours, int n) {
  std::vector<int> seen(n, 0);
  for (const auto& t : tours)
    for (int j : t) {
      if (j < 0 || j >= n) return false;
      ++seen[j];
    }
  return std::all_of(seen.begin(), seen.end(), [](int k) { return k == 1; });
}

SwarmParams peak_params() {
  SwarmParams p;
  p.target_means = {{1.5, 1.5}, {8.5, 1.5}, {5, 5.8}, {1.5, 8.5}, {8.5, 8.5}, {5, 9}};
  p.sigma = 1.0;
  p.plan = GoalPlan::peaks;
  p.goal = GoalMode::footprint;
  p.pick = GoalPick::greedy;
  p.probability_map.confirm_looks = 3;
  p.probability_map.found_clear_radius = 1.0;
  p.seed = 5;
  return p;
}

/// The 10 km square without obstacles, 0.1 km cells, with the paper's prior of `p`.
SearchGrid open_grid(const SwarmParams& p) {
  SearchGrid g;
  g.grid = CellGrid::with_cell_size(Box2{{0, 0}, {10, 10}}, 0.1);
  g.blocked.assign(static_cast<std::size_t>(g.grid.cells()), 0);
  g.prior = make_prior(g.grid, g.blocked, PriorKind::paper, p.target_means, p.sigma);
  g.prepare();
  return g;
}

std::vector<UavState> three() {
  std::vector<UavState> u(3);
  const Point2 start[3] = {{1, 5}, {9, 5}, {5, 1}};
  for (int i = 0; i < 3; ++i) {
    u[i].position = start[i];
    u[i].heading_rad = 0.5 * i;
  }
  return u;
}

}  // namespace

TEST_CASE("makespan: the plan never loses to the greedy plan and visits every target once", "[runtime][plan]") {
  std::mt19937_64 rng(14);
  for (int trial = 0; trial < 30; ++trial) {
    const int uavs = 1 + trial % 4, n = trial % 9;  // up to kMaxExactTargets: exact
    const TourCosts c = random_costs(rng, uavs, n);
    std::vector<int> all(n);
    std::iota(all.begin(), all.end(), 0);
    const MakespanPlan greedy = extend_greedily(c, std::vector<std::vector<int>>(uavs), all);
    const MakespanPlan plan = min_makespan(c);
    CHECK(plan.makespan <= greedy.makespan + 1e-9);
    CHECK(plan.makespan == Approx(plan_makespan(c, plan.tours)));
    CHECK(visits_each_once(plan.tours, n));
    CHECK(visits_each_once(greedy.tours, n));
  }
}

TEST_CASE("makespan: extending a plan keeps its tours as prefixes", "[runtime][plan]") {
  std::mt19937_64 rng(3);
  const TourCosts c = random_costs(rng, 3, 7);
  const std::vector<std::vector<int>> kept{{4}, {}, {0, 2}};
  const MakespanPlan p = extend_greedily(c, kept, {1, 3, 5, 6});
  CHECK(visits_each_once(p.tours, 7));
  for (std::size_t u = 0; u < kept.size(); ++u)
    CHECK(std::equal(kept[u].begin(), kept[u].end(), p.tours[u].begin()));
  CHECK(p.makespan == Approx(plan_makespan(c, p.tours)));
}

TEST_CASE("belief peaks: one per prior mean, gone when found", "[runtime][plan]") {
  const SwarmParams p = peak_params();
  const SearchGrid g = open_grid(p);
  std::vector<ProbabilityMap> maps;
  for (int i = 0; i < 2; ++i) maps.emplace_back(g, p.probability_map);
  const double top = *std::max_element(g.prior.begin(), g.prior.end());
  const std::vector<std::int32_t> peaks = belief_peaks(g.grid, fused_tp(g, maps), 0.7 * top, 1.0, 8);
  REQUIRE(peaks.size() == p.target_means.size());
  for (const Point2& m : p.target_means)
    CHECK(std::any_of(peaks.begin(), peaks.end(), [&](std::int32_t c) { return (g.grid.center(c) - m).norm() < 0.1; }));
  // Declared by one UAV only: the fused belief drops the peak; at 0.7 × the top the prior is
  // above the threshold only within 0.85 σ of a mean, well inside the 1 km cleared around a find.
  maps[1].declare(*g.grid.cell_of(p.target_means[2]));
  const std::vector<std::int32_t> after = belief_peaks(g.grid, fused_tp(g, maps), 0.7 * top, 1.0, 8);
  CHECK(after.size() == p.target_means.size() - 1);
  CHECK(belief_peaks(g.grid, fused_tp(g, maps), 0.7 * top, 1.0, 2).size() == 2);
}

TEST_CASE("belief peaks, exhausted reference: the ring around a cleared mean gives the next peaks", "[runtime][plan]") {
  SwarmParams p = peak_params();
  p.target_means = {{5, 5}};
  const SearchGrid g = open_grid(p);
  std::vector<ProbabilityMap> maps;
  for (int i = 0; i < 2; ++i) maps.emplace_back(g, p.probability_map);
  const double prior_top = *std::max_element(g.prior.begin(), g.prior.end());
  CHECK(fused_top_tp(fused_tp(g, maps)) == Approx(prior_top));
  const std::int32_t found = *g.grid.cell_of(p.target_means[0]);
  maps[0].declare(found);  // clears 1 km around the found cell
  // The prior's level: nothing left. The current top: peaks on the ring just outside the disc.
  CHECK(belief_peaks(g.grid, fused_tp(g, maps), 0.7 * prior_top, 1.0, 8).empty());
  const double top = fused_top_tp(fused_tp(g, maps));
  CHECK(top > 0.0);
  CHECK(top < prior_top);
  const std::vector<std::int32_t> ring = belief_peaks(g.grid, fused_tp(g, maps), 0.7 * top, 1.0, 8);
  CHECK(ring.size() >= 3);  // at least three around the circle, 1 km (the separation) apart
  for (std::int32_t c : ring) {
    const double r = (g.grid.center(c) - g.grid.center(found)).norm();
    CHECK(r > p.probability_map.found_clear_radius);
    CHECK(r < p.probability_map.found_clear_radius + 0.3);
  }
}

TEST_CASE("swarm, exhausted reference: UAVs keep planned goals after the prior's peaks are gone", "[runtime][plan][swarm]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p = peak_params();
  p.target_means = {{5, 5}};
  // No target and no false alarm: looks only lower the belief, so the mean's peak sinks below the
  // prior's level and nothing is ever cleared (a sampled target far from its mean, as the plan
  // sees it).
  p.sensor.false_alarm = 0.0;
  const std::vector<Point2> truth;
  auto planned_uavs_after = [&](PeakReference reference, int steps) {
    p.peaks.reference = reference;
    Swarm swarm(map, p, three());
    for (int k = 0; k < steps; ++k) swarm.step(swarm.cell_centre_sensor(truth));
    const auto& tours = swarm.peak_plan().tours;
    return std::count_if(tours.begin(), tours.end(), [](const std::vector<int>& t) { return !t.empty(); });
  };
  // At first both plan the mean; once it is looked at and its TP drops, only `exhausted` plans.
  CHECK(planned_uavs_after(PeakReference::prior, 1) == 1);
  CHECK(planned_uavs_after(PeakReference::exhausted, 1) == 1);
  CHECK(planned_uavs_after(PeakReference::prior, 200) == 0);
  CHECK(planned_uavs_after(PeakReference::exhausted, 200) > 0);
}

TEST_CASE("match_peaks: drifted peaks keep their match, a lost or new one changes the set", "[runtime][plan]") {
  const std::vector<Point2> planned{{1, 1}, {5, 5}, {9, 1}};
  const std::vector<Point2> drifted{{5.3, 5.1}, {1.2, 0.9}, {8.8, 1.0}};
  const std::vector<int> m = match_peaks(planned, drifted, 1.0);
  CHECK(m == std::vector<int>{1, 0, 2});
  CHECK(same_peaks(m, drifted.size()));
  const std::vector<Point2> lost{{5.3, 5.1}, {8.8, 1.0}};
  const std::vector<int> ml = match_peaks(planned, lost, 1.0);
  CHECK(ml == std::vector<int>{-1, 0, 1});
  CHECK_FALSE(same_peaks(ml, lost.size()));
  CHECK_FALSE(same_peaks(match_peaks(planned, {{1, 1}, {5, 5}, {9, 1}, {2, 8}}, 1.0), 4));
}

TEST_CASE("swarm, belief-peak plan: every peak planned once, the plan kept between replans", "[runtime][plan][swarm]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p = peak_params();
  p.peaks.replan_s = 15.0;
  Swarm swarm(map, p, three());
  std::vector<Point2> truth = p.target_means;
  PeakPlan previous;
  int kept_steps = 0;
  for (int k = 0; k < 60; ++k) {
    swarm.step(swarm.cell_centre_sensor(truth));
    const PeakPlan& plan = swarm.peak_plan();
    REQUIRE(plan.tours.size() == 3);
    CHECK(visits_each_once(plan.tours, static_cast<int>(plan.peaks.size())));
    if (plan.planned_step != k) {
      // Not replanned this step: the same tours as before (the peaks may have drifted).
      CHECK(plan.tours == previous.tours);
      CHECK(plan.peaks.size() == previous.peaks.size());
      ++kept_steps;
    }
    for (int i = 0; i < 3; ++i)
      if (!plan.tours[i].empty()) CHECK(swarm.uavs()[i].goal == plan.peaks[plan.tours[i].front()]);
    previous = plan;
  }
  CHECK(kept_steps > 30);  // the plan is mostly kept, not redone every step
}
