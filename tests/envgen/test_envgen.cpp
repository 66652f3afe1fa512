// envgen: fixed seeds, ≥ 200 environments per tier. The validity checks here are the test's own
// (exact integer orientation tests on the 1 m grid, brute-force distances), not the generator's.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <string>

#include "diffeomap/formats/environment.hpp"
#include "envgen/envgen.hpp"

using diffeomap::Point2;
using diffeomap::Ring;
using envgen::Environment;
using envgen::Tier;

namespace {

constexpr int kEnvironments = 200;  // per tier
constexpr std::uint64_t kSeed = 1;

/// A coordinate in whole metres (the generator rounds to the 1 m grid).
long long metres(double km) { return std::llround(km * 1000.0); }

struct IntPoint {
  long long x, y;
};

IntPoint grid_point(const Point2& p) { return {metres(p.x()), metres(p.y())}; }

/// Sign of the turn a → b → c (exact on the grid).
int orientation(const IntPoint& a, const IntPoint& b, const IntPoint& c) {
  const long long v = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  return (v > 0) - (v < 0);
}

bool on_segment(const IntPoint& a, const IntPoint& b, const IntPoint& p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

/// True when the closed segments [a, b] and [c, d] share a point (exact).
bool segments_meet(const Point2& pa, const Point2& pb, const Point2& pc, const Point2& pd) {
  const IntPoint a = grid_point(pa), b = grid_point(pb), c = grid_point(pc), d = grid_point(pd);
  const int o1 = orientation(a, b, c), o2 = orientation(a, b, d), o3 = orientation(c, d, a), o4 = orientation(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) || (o3 == 0 && on_segment(c, d, a)) ||
         (o4 == 0 && on_segment(c, d, b));
}

/// True when every coordinate lies on the 1 m grid.
bool on_grid(const Ring& r) {
  for (const Point2& p : r)
    for (double v : {p.x(), p.y()})
      if (std::abs(v * 1000.0 - std::round(v * 1000.0)) > 1e-6) return false;
  return true;
}

/// Simple: ≥ 3 vertices, no repeated or straight (collinear) consecutive vertices, and no two
/// non-adjacent edges meet.
bool ring_simple(const Ring& r) {
  const std::size_t n = r.size();
  if (n < 3) return false;
  for (std::size_t i = 0; i < n; ++i)
    if (orientation(grid_point(r[i]), grid_point(r[(i + 1) % n]), grid_point(r[(i + 2) % n])) == 0) return false;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = i + 2; k < n; ++k) {
      if (i == 0 && k == n - 1) continue;
      if (segments_meet(r[i], r[(i + 1) % n], r[k], r[(k + 1) % n])) return false;
    }
  return true;
}

/// Even-odd point in polygon by ray casting to +x.
bool inside(const Point2& p, const Ring& r) {
  bool in = false;
  for (std::size_t i = 0, j = r.size() - 1; i < r.size(); j = i++)
    if ((r[i].y() > p.y()) != (r[j].y() > p.y()) &&
        p.x() < r[i].x() + (p.y() - r[i].y()) * (r[j].x() - r[i].x()) / (r[j].y() - r[i].y()))
      in = !in;
  return in;
}

double point_segment(const Point2& p, const Point2& a, const Point2& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

/// Brute-force distance between two rings' boundaries (0 when they meet), km.
double ring_distance(const Ring& a, const Ring& b) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t k = 0; k < b.size(); ++k) {
      const Point2 &p = a[i], &q = a[(i + 1) % a.size()], &s = b[k], &t = b[(k + 1) % b.size()];
      if (segments_meet(p, q, s, t)) return 0.0;
      d = std::min({d, point_segment(p, s, t), point_segment(q, s, t)});
      d = std::min({d, point_segment(s, p, q), point_segment(t, p, q)});
    }
  return d;
}

/// Every property of a generated environment that holds whatever its tier; `clearance` is the
/// smallest distance it must keep between features.
void require_valid(const Environment& env, double clearance) {
  INFO(env.name);
  REQUIRE(on_grid(env.region));
  REQUIRE(diffeomap::signed_area(env.region) > 0.0);
  REQUIRE(ring_simple(env.region));
  REQUIRE(env.shapes.size() == env.obstacles.size());
  for (std::size_t k = 0; k < env.obstacles.size(); ++k) {
    INFO("obstacle " << k << " (" << env.shapes[k] << ")");
    const Ring& o = env.obstacles[k];
    REQUIRE(on_grid(o));
    REQUIRE(diffeomap::signed_area(o) > 0.0);
    REQUIRE(ring_simple(o));
    for (const Point2& p : o) REQUIRE(inside(p, env.region));
    REQUIRE(ring_distance(o, env.region) >= clearance);
    for (std::size_t m = k + 1; m < env.obstacles.size(); ++m) {
      INFO("and obstacle " << m);
      REQUIRE_FALSE(inside(o.front(), env.obstacles[m]));
      REQUIRE_FALSE(inside(env.obstacles[m].front(), o));
      REQUIRE(ring_distance(o, env.obstacles[m]) >= clearance);
    }
  }
  REQUIRE(env.min_gap_km == envgen::min_feature_distance(env.region, env.obstacles));
  REQUIRE(env.min_gap_km >= clearance);
}

std::string base_family(const std::string& shape) { return shape.substr(0, shape.find(" (cluster)")); }

}  // namespace

TEST_CASE("envgen: the same tier, seed and index give the same environment", "[envgen]") {
  for (Tier tier : {Tier::wide, Tier::narrow})
    for (int index = 0; index < kEnvironments; ++index) {
      INFO(envgen::to_string(tier) << " " << index);
      const std::string once = envgen::to_geojson(envgen::random_environment(tier, kSeed, index));
      REQUIRE(envgen::to_geojson(envgen::random_environment(tier, kSeed, index)) == once);
      REQUIRE(envgen::to_geojson(envgen::random_environment(tier, kSeed + 1, index)) != once);
    }
  // The tiers draw from different streams.
  REQUIRE(envgen::to_geojson(envgen::random_environment(Tier::wide, kSeed, 1)) !=
          envgen::to_geojson(envgen::random_environment(Tier::narrow, kSeed, 1)));
}

TEST_CASE("envgen: the GeoJSON is a region feature and one obstacle feature each, in km", "[envgen]") {
  const Environment env = envgen::random_environment(Tier::narrow, kSeed, 4);
  const auto raw = diffeomap::formats::parse_environment(envgen::to_geojson(env), env.name + ".geojson");
  REQUIRE(raw.units == diffeomap::formats::Units::km);
  REQUIRE(raw.region.points == env.region);
  REQUIRE(raw.obstacles.size() == env.obstacles.size());
  for (std::size_t k = 0; k < env.obstacles.size(); ++k) REQUIRE(raw.obstacles[k].points == env.obstacles[k]);
}

TEST_CASE("envgen: wide and narrow environments are valid and keep their tier's clearance", "[envgen]") {
  for (Tier tier : {Tier::wide, Tier::narrow}) {
    const double clearance = envgen::clearance_km(tier);
    for (int index = 0; index < kEnvironments; ++index)
      require_valid(envgen::random_environment(tier, kSeed, index), clearance);
  }
}

TEST_CASE("envgen: obstacle counts stay within the tier's limits and use them", "[envgen]") {
  for (Tier tier : {Tier::wide, Tier::narrow}) {
    INFO(envgen::to_string(tier));
    std::map<std::size_t, int> counts;
    for (int index = 0; index < kEnvironments; ++index) {
      const std::size_t n = envgen::random_environment(tier, kSeed, index).obstacles.size();
      REQUIRE(n >= 1);
      REQUIRE(n <= static_cast<std::size_t>(envgen::max_obstacles(tier)));
      ++counts[n];
    }
    // Uniform counts in [1, max], a few dropped by the rejection: both ends are drawn.
    REQUIRE(counts.count(1) == 1);
    REQUIRE(counts.rbegin()->first >= static_cast<std::size_t>(envgen::max_obstacles(tier)) - 1);
  }
  REQUIRE(envgen::max_obstacles(Tier::wide) == 10);
  REQUIRE(envgen::max_obstacles(Tier::narrow) == 16);
  REQUIRE(envgen::clearance_km(Tier::wide) == Approx(1e-2 * std::hypot(10.0, 10.0)));
  REQUIRE(envgen::clearance_km(Tier::narrow) == Approx(2e-3 * std::hypot(10.0, 10.0)));
}

TEST_CASE("envgen: every shape family, region kind and clusters appear in each tier", "[envgen]") {
  for (Tier tier : {Tier::wide, Tier::narrow}) {
    INFO(envgen::to_string(tier));
    std::set<std::string> families, kinds;
    int clustered = 0;
    for (int index = 0; index < kEnvironments; ++index) {
      const Environment env = envgen::random_environment(tier, kSeed, index);
      kinds.insert(env.region_kind);
      bool cluster = false;
      for (const std::string& s : env.shapes) {
        families.insert(base_family(s));
        cluster |= s != base_family(s);
      }
      clustered += cluster ? 1 : 0;
    }
    for (const char* f : envgen::kShapeFamilies) {
      INFO(f);
      REQUIRE(families.count(f) == 1);
    }
    REQUIRE(families.size() == envgen::kShapeFamilies.size());  // nothing else
    for (const char* k : envgen::kRegionKinds) {
      INFO(k);
      REQUIRE(kinds.count(k) == 1);
    }
    REQUIRE(kinds.size() == envgen::kRegionKinds.size());
    // Probability 0.3 when there are two obstacles or more (about 0.27 of all environments).
    REQUIRE(clustered > kEnvironments / 8);
    REQUIRE(clustered < kEnvironments / 2);
  }
}

TEST_CASE("envgen: the narrow tier comes closer than the wide tier allows", "[envgen]") {
  // The narrow tier's clusters, comb bays and spiral corridors go below the wide clearance.
  int below_wide = 0;
  for (int index = 0; index < kEnvironments; ++index)
    if (envgen::random_environment(Tier::narrow, kSeed, index).min_gap_km < envgen::clearance_km(Tier::wide))
      ++below_wide;
  REQUIRE(below_wide > kEnvironments / 4);
}

TEST_CASE("envgen: min_feature_distance on hand-built rings", "[envgen]") {
  const Ring square{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  const Ring a{{2, 2}, {3, 2}, {3, 3}, {2, 3}}, b{{4, 2}, {5, 2}, {5, 3}, {4, 3}};
  REQUIRE(envgen::min_feature_distance(square, {a}) == Approx(2.0));
  REQUIRE(envgen::min_feature_distance(square, {a, b}) == Approx(1.0));
  // Rings that cross are 0 apart.
  const Ring c{{2.5, 2.5}, {3.5, 2.5}, {3.5, 3.5}, {2.5, 3.5}};
  REQUIRE(envgen::min_feature_distance(square, {a, c}) == 0.0);
  // A deep bay 0.1 km wide counts (its mouth is 2 km along the ring from the bottom)…
  const Ring deep_u{{2, 2}, {5, 2}, {5, 5}, {3.55, 5}, {3.55, 3}, {3.45, 3}, {3.45, 5}, {2, 5}};
  REQUIRE(envgen::ring_self_distance(deep_u) == Approx(0.1));
  REQUIRE(envgen::min_feature_distance(square, {deep_u}) == Approx(0.1));
  // … a shallow wide one does not: it is no narrow passage, only a dent.
  const Ring dent{{2, 2}, {5, 2}, {5, 5}, {4, 5}, {4, 4.5}, {3, 4.5}, {3, 5}, {2, 5}};
  REQUIRE(envgen::ring_self_distance(dent) == std::numeric_limits<double>::infinity());
  REQUIRE(envgen::min_feature_distance(square, {dent}) == Approx(2.0));
  // A convex ring has no within-ring feature.
  REQUIRE(envgen::ring_self_distance(square) == std::numeric_limits<double>::infinity());
  // A self-crossing ring (a bow tie) is 0 from itself.
  REQUIRE(envgen::ring_self_distance(Ring{{0, 0}, {1, 1}, {1, 0}, {0, 1}}) == 0.0);
}

TEST_CASE("envgen: l_in_l and square_spiral are valid with the gaps they name", "[envgen]") {
  const Environment l = envgen::l_in_l();
  require_valid(l, 0.5);
  REQUIRE(l.obstacles.size() == 1);
  REQUIRE(l.min_gap_km == Approx(0.5));
  REQUIRE(l.region.size() == 6);
  REQUIRE(l.obstacles[0].size() == 6);
  for (double corridor : {0.4, 0.25, 0.1}) {
    INFO("corridor " << corridor);
    const Environment s = envgen::square_spiral(corridor);
    require_valid(s, corridor - 1e-9);
    REQUIRE(s.obstacles.size() == 1);
    REQUIRE(s.min_gap_km == Approx(corridor));
    // A spiral of several turns: at least 4 legs a turn, two sides and ends.
    REQUIRE(s.obstacles[0].size() >= 2 * (4 * 2 + 1));
    for (const Point2& p : s.obstacles[0]) {
      REQUIRE(p.x() >= 0.5 * (10.0 - 8.0) - 1e-9);
      REQUIRE(p.x() <= 10.0 - 0.5 * (10.0 - 8.0) + 1e-9);
    }
  }
  REQUIRE(envgen::square_spiral().min_gap_km == Approx(0.4));
}
