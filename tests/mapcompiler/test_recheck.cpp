// recheck_map: compile's quick re-verification of a try that differs from the last in a few
// elementary maps measures what the full check measures on the items it covers, where the
// change is confined to the maps that changed and their neighbours (as in these cases).
#include <catch2/catch.hpp>
#include <map>
#include <set>
#include <string>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"

using namespace diffeomap;

namespace {
formats::DmapFile golden(const char* name) {
  return formats::read_dmap(std::string(DIFFEOMAP_TESTS_DIR) + "/golden/" + name);
}

mapcompiler::CheckOptions exact_options() {
  mapcompiler::CheckOptions o;
  o.samples_per_side = 60;
  o.scope = mapcompiler::CheckScope::exact;
  o.skip_costly_after_failure = true;
  o.threads = 2;
  return o;
}

std::map<std::string, const mapcompiler::CheckMetric*> by_id(const mapcompiler::CheckReport& r) {
  std::map<std::string, const mapcompiler::CheckMetric*> out;
  for (const auto& m : r.metrics) out[m.id] = &m;
  return out;
}

/// The items recheck_map measures.
const char* const kQuickItems[] = {"1", "2.backward", "2.forward", "5", "6.cover", "7"};

std::set<std::string> failing_quick_items(const mapcompiler::CheckReport& r) {
  std::set<std::string> out;
  const auto m = by_id(r);
  for (const char* id : kQuickItems)
    if (m.count(id) && !m.at(id)->pass) out.insert(id);
  return out;
}

/// recheck's items have the full check's values, verdicts and failing points: it measures
/// check_map's own samples and probes, in check_map's order.
void require_same_verdict(const mapcompiler::CheckReport& recheck, const mapcompiler::CheckReport& full) {
  const auto a = by_id(recheck), b = by_id(full);
  for (const char* id : kQuickItems) {
    INFO("item " << id);
    REQUIRE(a.count(id) == 1);
    REQUIRE(b.count(id) == 1);
    CHECK(a.at(id)->pass == b.at(id)->pass);
    CHECK(a.at(id)->value == b.at(id)->value);
    CHECK(a.at(id)->where.has_value() == b.at(id)->where.has_value());
    if (a.at(id)->where && b.at(id)->where) CHECK(*a.at(id)->where == *b.at(id)->where);
    CHECK(a.at(id)->failing == b.at(id)->failing);
  }
}

/// The map with the k-th point collapse's centre moved by 30 % of its cell: it folds there. The
/// collapse point it made (K) moves with it, so the samples around it are drawn anew.
formats::DmapFile damaged(formats::DmapFile map, int k) {
  for (auto& step : map.steps)
    if (formats::is_point_collapse(step.kind) && k-- == 0) {
      const Point2 before = step.centre;
      step.centre += 0.3 * bounding_box(step.cell).extent();
      for (Point2& c : map.collapse_points)
        if (c == before) c = step.centre;
      return map;
    }
  FAIL("no such point collapse");
  return map;
}

int point_collapses(const formats::DmapFile& map) {
  int n = 0;
  for (const auto& step : map.steps) n += formats::is_point_collapse(step.kind) ? 1 : 0;
  return n;
}
}  // namespace

TEST_CASE("recheck of the same map: the full check's quick items", "[check][recheck]") {
  const formats::DmapFile map = golden("scenario1-v1.dmap");
  const mapcompiler::CheckOptions o = exact_options();
  mapcompiler::CheckMemory memory;
  const mapcompiler::CheckReport full = mapcompiler::check_map(map, o, memory);
  REQUIRE(memory.state);
  const std::optional<mapcompiler::CheckReport> again = mapcompiler::recheck_map(map, o, memory);
  REQUIRE(again.has_value());
  require_same_verdict(*again, full);
  CHECK(again->free_samples == full.free_samples);
  CHECK(again->target_samples == full.target_samples);
}

TEST_CASE("recheck after one map changed: the full check's verdict, both ways", "[check][recheck]") {
  const formats::DmapFile good = golden("bled-v2.dmap");
  const mapcompiler::CheckOptions o = exact_options();
  const int collapses = point_collapses(good);
  REQUIRE(collapses >= 2);
  const mapcompiler::CheckReport full_good = mapcompiler::check_map(good, o);
  REQUIRE(failing_quick_items(full_good).empty());
  for (int k = 0; k < collapses; ++k) {
    INFO("point collapse " << k << " damaged");
    const formats::DmapFile bad = damaged(good, k);
    const mapcompiler::CheckReport full_bad = mapcompiler::check_map(bad, o);
    REQUIRE_FALSE(failing_quick_items(full_bad).empty());

    // The good map remembered, the damaged one rechecked: it fails as in full.
    mapcompiler::CheckMemory memory;
    mapcompiler::check_map(good, o, memory);
    const std::optional<mapcompiler::CheckReport> bad_again = mapcompiler::recheck_map(bad, o, memory);
    REQUIRE(bad_again.has_value());
    require_same_verdict(*bad_again, full_bad);

    // Then repaired: the failures it remembers are measured again, and it passes as in full.
    const std::optional<mapcompiler::CheckReport> repaired = mapcompiler::recheck_map(good, o, memory);
    REQUIRE(repaired.has_value());
    require_same_verdict(*repaired, full_good);
  }
}

TEST_CASE("recheck declines what it cannot carry over", "[check][recheck]") {
  const formats::DmapFile map = golden("bled-v2.dmap");
  mapcompiler::CheckOptions o = exact_options();
  mapcompiler::CheckMemory memory;
  CHECK_FALSE(mapcompiler::recheck_map(map, o, memory).has_value());  // nothing remembered
  mapcompiler::check_map(map, o, memory);
  const auto state = memory.state;

  mapcompiler::CheckOptions other_seed = o;
  other_seed.seed = o.seed + 1;
  CHECK_FALSE(mapcompiler::recheck_map(map, other_seed, memory).has_value());

  formats::DmapFile moved_region = map;
  moved_region.region[0] += Vector2(1e-3, 0.0);
  CHECK_FALSE(mapcompiler::recheck_map(moved_region, o, memory).has_value());

  formats::DmapFile rebuilt = map;  // every map changed: a whole new stage
  for (auto& step : rebuilt.steps) step.concentration += 1.0;
  CHECK_FALSE(mapcompiler::recheck_map(rebuilt, o, memory).has_value());
  CHECK(memory.state == state);  // declined: the memory is untouched

  mapcompiler::CheckOptions tables = o;
  tables.scope = mapcompiler::CheckScope::tables;
  mapcompiler::check_map(map, tables, memory);  // the tables' check measures no exact samples
  CHECK(memory.state == state);
}
