// check's condition report (issue 20 item 1): the puncture estimate and cond(Jφ) beside it.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>

#include "diffeomap/geometry.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/runtime/elementary.hpp"

using namespace diffeomap;
using Catch::Matchers::WithinRel;

namespace {
Ring square(const Point2& corner, double side) {
  return {corner, corner + Vector2(side, 0), corner + Vector2(side, side), corner + Vector2(0, side)};
}

/// The estimate by its definition, over every obstacle.
double estimate_by_definition(const formats::DmapFile& map, const Point2& p) {
  const std::vector<double> L = mapcompiler::obstacle_perimeters(map);
  double best = 1.0;
  for (std::size_t i = 0; i < map.obstacles.size(); ++i)
    best = std::max(best, L[i] / (4.0 * kPi * runtime::distance_to_ring(map.obstacles[i], p)));
  return best;
}
}  // namespace

TEST_CASE("puncture estimate: L/(4 pi d) next to a square, the floor 1 far away", "[check][condition]") {
  formats::DmapFile map;
  map.obstacles = {square({0, 0}, 1.0)};
  const std::vector<double> L = mapcompiler::obstacle_perimeters(map);
  REQUIRE_THAT(L[0], WithinRel(4.0, 1e-15));
  int owner = -2;
  CHECK_THAT(mapcompiler::puncture_estimate(map, L, {1.1, 0.5}, &owner), WithinRel(4.0 / (4.0 * kPi * 0.1), 1e-12));
  CHECK(owner == 0);
  CHECK(mapcompiler::puncture_estimate(map, L, {10.0, 0.5}, &owner) == 1.0);
  CHECK(owner == -1);
}

TEST_CASE("puncture estimate: the box pruning gives the definition's value (seed 5)", "[check][condition]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  formats::DmapFile map;
  for (int k = 0; k < 30; ++k) map.obstacles.push_back(square({20 * U(rng), 20 * U(rng)}, 0.05 + 2 * U(rng)));
  const std::vector<double> L = mapcompiler::obstacle_perimeters(map);
  for (int s = 0; s < 500; ++s) {
    const Point2 p(-2 + 24 * U(rng), -2 + 24 * U(rng));
    const double expected = estimate_by_definition(map, p);
    INFO("sample " << s);
    CHECK_THAT(mapcompiler::puncture_estimate(map, L, p), WithinRel(expected, 1e-12));
  }
}

TEST_CASE("check's condition report on scenario 1's golden map", "[check][condition]") {
  const formats::DmapFile map = formats::read_dmap(std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap");
  mapcompiler::CheckOptions o;
  o.samples_per_side = 60;
  const mapcompiler::CheckReport rep = mapcompiler::check_map(map, o);
  const mapcompiler::ConditionReport& c = rep.condition;
  REQUIRE(c.measured.samples > 1000);
  CHECK(c.estimate.samples == c.measured.samples);
  for (const auto& m : rep.metrics)
    if (m.id == "8") CHECK(m.value == c.measured.p99);
  // The floor: the estimate is at least 1 and a puncture-free map cannot beat it by much.
  CHECK(c.estimate.p50 >= 1.0);
  CHECK(c.measured.p99 >= 0.5 * c.estimate.p99);
  CHECK_THAT(c.p99_ratio, WithinRel(c.measured.p99 / c.estimate.p99, 1e-12));
  // Scenario 1 has one interior obstacle (the U): it sets the estimate wherever it exceeds 1.
  REQUIRE(c.obstacles.size() == map.obstacles.size());
  for (const auto& ob : c.obstacles) {
    CHECK(ob.measured.samples == ob.estimate.samples);
    CHECK_THAT(ob.perimeter, WithinRel(mapcompiler::obstacle_perimeters(map)[static_cast<std::size_t>(ob.obstacle)], 1e-15));
  }
  // Every worst sample names the elementary map with the largest own cond (cond(AB) ≤
  // cond(A)·cond(B): where Jφ is ill-conditioned some factor is), and it is one of the U's.
  int named = 0;
  for (const auto& m : c.contributors) {
    CHECK(m.step >= 0);
    CHECK(static_cast<std::size_t>(m.step) < map.steps.size());
    CHECK(m.max_cond > 1.0);
    CHECK(m.obstacle == 0);
    named += m.worst_samples;
  }
  CHECK(named == c.worst_samples);
  CHECK(c.worst_samples == std::max(1, c.measured.samples / 100));
}

namespace {
/// The report's metrics by id.
std::map<std::string, mapcompiler::CheckMetric> by_id(const mapcompiler::CheckReport& rep) {
  std::map<std::string, mapcompiler::CheckMetric> out;
  for (const auto& m : rep.metrics) out.emplace(m.id, m);
  return out;
}

/// Every metric of `part` is in `full` with the same value and verdict, in the same order.
void require_same_metrics(const mapcompiler::CheckReport& part, const mapcompiler::CheckReport& full) {
  std::size_t at = 0;  // where the last metric of `part` was found in `full`
  for (const auto& m : part.metrics) {
    INFO(m.id);
    while (at < full.metrics.size() && full.metrics[at].id != m.id) ++at;
    REQUIRE(at < full.metrics.size());
    CHECK(full.metrics[at].value == m.value);
    CHECK(full.metrics[at].pass == m.pass);
  }
}

bool fails_cheap_item(const mapcompiler::CheckReport& rep) {
  for (const auto& m : rep.metrics)
    if (!m.pass && !m.informational && (m.id.rfind("1", 0) == 0 || m.id.rfind("2.", 0) == 0 || m.id == "5"))
      return true;
  return false;
}
}  // namespace

TEST_CASE("check's skip_costly_after_failure: the same metrics, the costly ones only on a pass", "[check]") {
  formats::DmapFile map = formats::read_dmap(std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap");
  mapcompiler::CheckOptions full;
  full.samples_per_side = 60;
  full.scope = mapcompiler::CheckScope::exact;
  mapcompiler::CheckOptions quick = full;
  quick.skip_costly_after_failure = true;

  SECTION("a map that passes: every metric is measured") {
    const mapcompiler::CheckReport a = mapcompiler::check_map(map, full), b = mapcompiler::check_map(map, quick);
    REQUIRE_FALSE(fails_cheap_item(a));
    REQUIRE(a.metrics.size() == b.metrics.size());
    require_same_metrics(b, a);
  }
  SECTION("a damaged map: what is measured is the same, items 4, 6.area and 8 are skipped") {
    // Every point collapse's centre moved by 30 % of its cell: the maps fold (det ≤ 0) and
    // round-trip badly.
    for (auto& step : map.steps)
      if (formats::is_point_collapse(step.kind)) step.centre += 0.3 * bounding_box(step.cell).extent();
    const mapcompiler::CheckReport a = mapcompiler::check_map(map, full), b = mapcompiler::check_map(map, quick);
    REQUIRE(fails_cheap_item(a));
    require_same_metrics(b, a);
    const auto skipped = by_id(b);
    for (const char* id : {"4.det", "4.fd", "6.area", "8"}) CHECK(skipped.count(id) == 0);
    for (const char* id : {"1", "2.backward", "2.forward", "5", "6.cover", "7"}) CHECK(skipped.count(id) == 1);
    CHECK(by_id(a).count("4.det") == 1);
    CHECK(b.metrics.size() < a.metrics.size());
  }
}

TEST_CASE("check's failing round trips and coverage name the points compile blames", "[check]") {
  formats::DmapFile map = formats::read_dmap(std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap");
  // One obstacle is left uncollapsed: the points of conv(Q) over it have their preimages
  // inside it, not in F.
  const auto point_collapse = std::find_if(map.steps.begin(), map.steps.end(),
                                           [](const auto& step) { return formats::is_point_collapse(step.kind); });
  REQUIRE(point_collapse != map.steps.end());
  map.steps.erase(point_collapse);
  mapcompiler::CheckOptions o;
  o.samples_per_side = 60;
  o.scope = mapcompiler::CheckScope::exact;
  const mapcompiler::CheckReport rep = mapcompiler::check_map(map, o);
  const auto metrics = by_id(rep);
  const Box2 box = inflated(bounding_box(map.region), 1e-9 * map.stats.diameter);
  REQUIRE(metrics.count("6.cover") == 1);
  REQUIRE_FALSE(metrics.at("6.cover").pass);
  for (const char* id : {"1", "2.backward", "2.forward", "6.cover"}) {
    const mapcompiler::CheckMetric& m = metrics.at(id);
    if (m.pass) continue;
    INFO("item " << id);
    // compile's local rebuilds blame the polygons along these points' paths: a failing item
    // without them sends the whole map to the next build stage.
    REQUIRE(m.where.has_value());
    REQUIRE_FALSE(m.failing.empty());
    for (const Point2& p : m.failing) {
      CHECK(std::isfinite(p.x()));
      CHECK(box.contains(p));
    }
  }
}
