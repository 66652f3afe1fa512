// Properties of mapcompiler::normalize_environment over random simple polygons
// (CGAL::random_polygon_2, fixed seeds): exact area, counter-clockwise rings, the region kept,
// invariance under winding, start vertex, collinear midpoints and duplicate vertices, and the
// to_geojson -> parse -> normalise round trip. Areas are compared exactly with CGAL Epeck.
#include <catch2/catch.hpp>

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Random.h>
#include <CGAL/random_polygon_2.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/environment.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"

using namespace diffeomap;
using namespace diffeomap::formats;

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using EK = CGAL::Exact_predicates_exact_constructions_kernel;

/// Exact signed area of a ring of doubles (Epeck: no rounding at all).
EK::FT exact_area(const std::vector<Point2>& ring) {
  CGAL::Polygon_2<EK> p;
  for (const auto& q : ring) p.push_back(EK::Point_2(q.x(), q.y()));
  return p.area();
}

/// Exact orientation of a ring.
CGAL::Orientation exact_orientation(const std::vector<Point2>& ring) {
  CGAL::Polygon_2<EK> p;
  for (const auto& q : ring) p.push_back(EK::Point_2(q.x(), q.y()));
  return p.orientation();
}

/// The ring rotated to start at its lexicographically smallest vertex (winding unchanged).
std::vector<Point2> canonical(std::vector<Point2> r) {
  auto less = [](const Point2& a, const Point2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  };
  std::rotate(r.begin(), std::min_element(r.begin(), r.end(), less), r.end());
  return r;
}

/// Bit-exact equality of vertex sequences.
bool same_ring(const std::vector<Point2>& a, const std::vector<Point2>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (!(a[i].x() == b[i].x() && a[i].y() == b[i].y())) return false;
  }
  return true;
}

/// A random simple polygon (counter-clockwise) of n distinct integer vertices in [-h, h]^2.
/// Integer vertices make edge midpoints exactly representable, hence exactly collinear.
std::vector<Point2> random_polygon(unsigned seed, int n, int h) {
  CGAL::Random rnd(seed);
  std::srand(seed);  // random_polygon_2 shuffles with std::rand
  std::set<std::pair<int, int>> seen;
  std::vector<K::Point_2> pts;
  while (static_cast<int>(pts.size()) < n) {
    const int x = rnd.get_int(-h, h + 1);
    const int y = rnd.get_int(-h, h + 1);
    if (seen.insert({x, y}).second) pts.emplace_back(x, y);
  }
  std::vector<K::Point_2> poly;
  CGAL::random_polygon_2(pts.size(), std::back_inserter(poly), pts.begin());
  std::vector<Point2> ring;
  for (const auto& p : poly) ring.emplace_back(p.x(), p.y());
  return ring;
}

/// True when no three consecutive vertices are collinear (exactly).
bool no_collinear_corner(const std::vector<Point2>& r) {
  const size_t n = r.size();
  for (size_t i = 0; i < n; ++i) {
    const auto& a = r[(i + n - 1) % n];
    const auto& b = r[i];
    const auto& c = r[(i + 1) % n];
    if (CGAL::orientation(K::Point_2(a.x(), a.y()), K::Point_2(b.x(), b.y()),
                          K::Point_2(c.x(), c.y())) == CGAL::COLLINEAR) {
      return false;
    }
  }
  return true;
}

SourceRing source(std::vector<Point2> pts, int feature) {
  SourceRing r;
  r.points = std::move(pts);
  r.feature = feature;
  return r;
}

std::vector<Point2> square(double h) { return {{-h, -h}, {h, -h}, {h, h}, {-h, h}}; }

/// An environment: the given region and obstacles (features 0, 1, 2...).
RawEnvironment raw_env(const std::vector<Point2>& region,
                       const std::vector<std::vector<Point2>>& obstacles) {
  RawEnvironment raw;
  raw.path = "random.geojson";
  raw.units = Units::m;
  raw.region = source(region, 0);
  for (size_t i = 0; i < obstacles.size(); ++i) {
    raw.obstacles.push_back(source(obstacles[i], static_cast<int>(i) + 1));
  }
  return raw;
}

std::vector<Point2> reversed(std::vector<Point2> r) {
  std::reverse(r.begin(), r.end());
  return r;
}

constexpr int kHalf = 1 << 20;  // random vertices in [-2^20, 2^20]^2: collinear triples are rare

/// Size of the i-th random polygon: 5..60 vertices.
int size_of(int i) { return 5 + (i * 7) % 56; }

}  // namespace

TEST_CASE("property: a random simple region keeps its exact area and vertices, made CCW",
          "[normalize][property]") {
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    const auto poly = random_polygon(1000u + static_cast<unsigned>(i), size_of(i), kHalf);
    INFO("seed " << 1000 + i << ", " << poly.size() << " vertices");
    REQUIRE(exact_orientation(poly) == CGAL::COUNTERCLOCKWISE);
    if (!no_collinear_corner(poly)) continue;  // would rightly lose a vertex; tested below
    const EK::FT area = exact_area(poly);
    for (bool cw : {false, true}) {
      const Environment env = mapcompiler::normalize_environment(
          raw_env(cw ? reversed(poly) : poly, {}));
      CHECK(exact_orientation(env.region) == CGAL::COUNTERCLOCKWISE);
      CHECK(exact_area(env.region) == area);
      CHECK(same_ring(canonical(env.region), canonical(poly)));
      CHECK(env.obstacles.empty());
      CHECK(env.warnings.empty());
      CHECK(env.units == Units::m);
    }
    ++checked;
  }
  CHECK(checked >= 190);
}

TEST_CASE("property: a random obstacle inside a square keeps its exact area, the region is kept",
          "[normalize][property]") {
  const auto region = square(2.0 * kHalf);
  const EK::FT region_area = exact_area(region);
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    const auto poly = random_polygon(5000u + static_cast<unsigned>(i), size_of(i), kHalf);
    INFO("seed " << 5000 + i << ", " << poly.size() << " vertices");
    if (!no_collinear_corner(poly)) continue;
    for (bool cw : {false, true}) {
      const Environment env = mapcompiler::normalize_environment(
          raw_env(cw ? reversed(region) : region, {cw ? reversed(poly) : poly}));
      CHECK(same_ring(canonical(env.region), canonical(region)));
      REQUIRE(env.obstacles.size() == 1);
      const auto& ob = env.obstacles[0].ring;
      CHECK(exact_orientation(ob) == CGAL::COUNTERCLOCKWISE);
      CHECK(exact_area(ob) == exact_area(poly));
      CHECK(exact_area(env.region) - exact_area(ob) == region_area - exact_area(poly));
      CHECK(same_ring(canonical(ob), canonical(poly)));
      CHECK(env.obstacles[0].features == std::vector<int>{1});
      CHECK(env.warnings.empty());
    }
    ++checked;
  }
  CHECK(checked >= 190);
}

TEST_CASE("property: every start vertex and both windings give the same environment",
          "[normalize][property]") {
  for (int i = 0; i < 8; ++i) {
    const int n = 5 + 5 * i;  // 5..40 vertices
    const auto poly = random_polygon(9000u + static_cast<unsigned>(i), n, kHalf);
    INFO("seed " << 9000 + i << ", " << n << " vertices");
    const Environment ref = mapcompiler::normalize_environment(raw_env(poly, {}));
    const Environment ref_ob = mapcompiler::normalize_environment(
        raw_env(square(2.0 * kHalf), {poly}));
    REQUIRE(ref_ob.obstacles.size() == 1);
    for (int start = 0; start < n; ++start) {
      for (bool cw : {false, true}) {
        std::vector<Point2> r = cw ? reversed(poly) : poly;
        std::rotate(r.begin(), r.begin() + start, r.end());
        INFO("start " << start << (cw ? " clockwise" : " counter-clockwise"));
        const Environment a = mapcompiler::normalize_environment(raw_env(r, {}));
        CHECK(same_ring(canonical(a.region), canonical(ref.region)));
        const Environment b = mapcompiler::normalize_environment(raw_env(square(2.0 * kHalf), {r}));
        REQUIRE(b.obstacles.size() == 1);
        CHECK(same_ring(canonical(b.obstacles[0].ring), canonical(ref_ob.obstacles[0].ring)));
        CHECK(exact_area(b.obstacles[0].ring) == exact_area(poly));
      }
    }
  }
}

TEST_CASE("property: inserted collinear midpoints and duplicate vertices change nothing",
          "[normalize][property]") {
  CGAL::Random rnd(42);
  for (int i = 0; i < 100; ++i) {
    const auto poly = random_polygon(13000u + static_cast<unsigned>(i), size_of(i), kHalf);
    INFO("seed " << 13000 + i << ", " << poly.size() << " vertices");
    const Environment ref = mapcompiler::normalize_environment(raw_env(poly, {}));
    const Environment ref_ob =
        mapcompiler::normalize_environment(raw_env(square(2.0 * kHalf), {poly}));
    // Every edge gets its exact midpoint (integer vertices: (a+b)/2 is exact) with probability
    // 1/2, and a repeated start vertex with probability 1/4.
    std::vector<Point2> noisy;
    int added = 0;
    for (size_t k = 0; k < poly.size(); ++k) {
      const Point2& a = poly[k];
      const Point2& b = poly[(k + 1) % poly.size()];
      noisy.push_back(a);
      if (k == 0) {
        // The first edge always gets a quarter point and its midpoint.
        noisy.push_back(0.75 * a + 0.25 * b);
        noisy.push_back(0.5 * (a + b));
        added += 2;
        continue;
      }
      const int roll = rnd.get_int(0, 4);
      if (roll == 0) {
        noisy.push_back(a);
        ++added;
      }
      if (roll >= 2) {
        noisy.push_back(0.5 * (a + b));
        ++added;
      }
    }
    for (bool cw : {false, true}) {
      const auto input = cw ? reversed(noisy) : noisy;
      const Environment a = mapcompiler::normalize_environment(raw_env(input, {}));
      CHECK(same_ring(canonical(a.region), canonical(ref.region)));
      CHECK(exact_area(a.region) == exact_area(ref.region));
      REQUIRE(a.warnings.size() == 1);
      CHECK(a.warnings[0].find("removed " + std::to_string(added) + " repeated or collinear") !=
            std::string::npos);
      const Environment b =
          mapcompiler::normalize_environment(raw_env(square(2.0 * kHalf), {input}));
      REQUIRE(b.obstacles.size() == 1);
      CHECK(same_ring(canonical(b.obstacles[0].ring), canonical(ref_ob.obstacles[0].ring)));
    }
  }
}

TEST_CASE("property: to_geojson -> parse -> normalise round-trips to the same environment",
          "[normalize][property]") {
  int with_obstacles = 0, with_bays = 0;
  for (int i = 0; i < 60; ++i) {
    // A random region with up to three random obstacles well inside its bounding square; those
    // that are not inside the region become bays or are united, which is all part of the test.
    const auto region = random_polygon(17000u + static_cast<unsigned>(i), size_of(i), kHalf);
    std::vector<std::vector<Point2>> obstacles;
    for (int k = 0; k < 1 + i % 3; ++k) {
      auto ob = random_polygon(18000u + static_cast<unsigned>(10 * i + k), 5 + (i + k) % 10,
                               kHalf / 8);
      const Point2 shift(k * (kHalf / 4.0), (k % 2) * (kHalf / 4.0));
      for (auto& p : ob) p += shift;
      obstacles.push_back(ob);
    }
    INFO("seed " << 17000 + i);
    Environment env;
    try {
      env = mapcompiler::normalize_environment(raw_env(region, obstacles));
    } catch (const std::exception& e) {
      // Random obstacles may rightly be rejected (outside, splitting the region...); the
      // round trip is then tested on the region alone.
      INFO(e.what());
      env = mapcompiler::normalize_environment(raw_env(region, {}));
    }
    if (!env.obstacles.empty()) ++with_obstacles;
    for (const auto& w : env.warnings) with_bays += w.find("bay") != std::string::npos ? 1 : 0;
    const std::string text = to_geojson(env);
    const Environment back =
        mapcompiler::normalize_environment(parse_environment(text, "roundtrip.geojson"));
    CHECK(back.units == env.units);
    CHECK(same_ring(canonical(back.region), canonical(env.region)));
    REQUIRE(back.obstacles.size() == env.obstacles.size());
    // Obstacles may come back in another order: match them by canonical ring.
    for (const auto& o : env.obstacles) {
      bool found = false;
      for (const auto& p : back.obstacles) {
        found = found || same_ring(canonical(o.ring), canonical(p.ring));
      }
      CHECK(found);
    }
    CHECK(back.warnings.empty());  // a normalised environment is a fixed point
  }
  // The random cases must exercise islands and bays, not only bare regions.
  CHECK(with_obstacles >= 10);  // 12 with these seeds
  CHECK(with_bays >= 25);  // 31 with these seeds
}

namespace {

/// Exact point-in-polygon: strictly inside / on the boundary / outside.
CGAL::Bounded_side side_of(const std::vector<Point2>& ring, const K::Point_2& p) {
  std::vector<K::Point_2> poly;
  for (const auto& q : ring) poly.emplace_back(q.x(), q.y());
  return CGAL::bounded_side_2(poly.begin(), poly.end(), p, K());
}

bool is_simple(const std::vector<Point2>& ring) {
  std::vector<K::Point_2> poly;
  for (const auto& q : ring) poly.emplace_back(q.x(), q.y());
  return CGAL::is_simple_2(poly.begin(), poly.end(), K());
}

}  // namespace

TEST_CASE("property: the normalised free space is the region minus the obstacles as read",
          "[normalize][property]") {
  // Random concave regions with random obstacles placed anywhere in the region's bounding box:
  // they overlap each other, cross the boundary (bays), lie outside (rejected)... Whatever the
  // normaliser accepts must be, point by point, exactly region minus the union of obstacles —
  // an oracle independent of the Boolean operations: exact point-in-polygon on the raw rings.
  CGAL::Random rnd(2024);
  int accepted = 0, rejected = 0, with_bays = 0, united = 0, points = 0;
  for (int i = 0; i < 200; ++i) {
    // Odd cases: a random (very concave) region; even ones: a square, so that the obstacles
    // mostly land inside it and overlap each other.
    const auto region = i % 2 == 1
                            ? random_polygon(21000u + static_cast<unsigned>(i), 5 + i % 26, kHalf)
                            : square(0.6 * kHalf);
    std::vector<std::vector<Point2>> obstacles;
    const int m = 1 + i % 4;
    for (int k = 0; k < m; ++k) {
      auto ob = random_polygon(22000u + static_cast<unsigned>(10 * i + k), 4 + (i + k) % 9,
                               kHalf / 4);
      const Point2 c(rnd.get_int(-kHalf, kHalf + 1) * 0.4, rnd.get_int(-kHalf, kHalf + 1) * 0.4);
      for (auto& p : ob) p += Point2(std::round(c.x()), std::round(c.y()));
      if (k % 2 == 1) std::reverse(ob.begin(), ob.end());
      obstacles.push_back(ob);
    }
    INFO("case " << i);
    Environment env;
    try {
      env = mapcompiler::normalize_environment(raw_env(region, obstacles));
    } catch (const diffeomap::Error& e) {
      ++rejected;
      // One line; or, for several problems of one kind, a first line with their count and then
      // one indented line per listed place (at most ten).
      const std::string m = e.what();
      int continuation = 0;
      for (size_t at = m.find('\n'); at != std::string::npos; at = m.find('\n', at + 1), ++continuation)
        CHECK(m.compare(at + 1, 2, "  ") == 0);
      CHECK(continuation <= 10);
      if (continuation > 0) CHECK_THAT(m.substr(0, m.find('\n')), Catch::Contains("in all; the first"));
      CHECK(m.rfind("random.geojson: ", 0) == 0);
      continue;
    }
    ++accepted;
    for (const auto& w : env.warnings) {
      with_bays += w.find("bay") != std::string::npos ? 1 : 0;
      united += w.find("united") != std::string::npos ? 1 : 0;
    }
    // Normal form: simple CCW rings, obstacles strictly inside the region and disjoint.
    CHECK(is_simple(env.region));
    CHECK(exact_orientation(env.region) == CGAL::COUNTERCLOCKWISE);
    for (size_t a = 0; a < env.obstacles.size(); ++a) {
      const auto& ra = env.obstacles[a].ring;
      CHECK(is_simple(ra));
      CHECK(exact_orientation(ra) == CGAL::COUNTERCLOCKWISE);
      for (const auto& q : ra) {
        CHECK(side_of(env.region, K::Point_2(q.x(), q.y())) == CGAL::ON_BOUNDED_SIDE);
        for (size_t b = 0; b < env.obstacles.size(); ++b) {
          if (b != a) {
            CHECK(side_of(env.obstacles[b].ring, K::Point_2(q.x(), q.y())) ==
                  CGAL::ON_UNBOUNDED_SIDE);
          }
        }
      }
    }
    // Membership oracle on random points of the bounding box (never exactly on an edge).
    for (int s = 0; s < 300; ++s) {
      const K::Point_2 p(rnd.get_double(-1.3 * kHalf, 1.3 * kHalf),
                         rnd.get_double(-1.3 * kHalf, 1.3 * kHalf));
      bool raw_free = side_of(region, p) == CGAL::ON_BOUNDED_SIDE;
      for (const auto& ob : obstacles) {
        raw_free = raw_free && side_of(ob, p) == CGAL::ON_UNBOUNDED_SIDE;
      }
      bool out_free = side_of(env.region, p) == CGAL::ON_BOUNDED_SIDE;
      for (const auto& ob : env.obstacles) {
        out_free = out_free && side_of(ob.ring, p) == CGAL::ON_UNBOUNDED_SIDE;
      }
      CHECK(raw_free == out_free);
      ++points;
    }
  }
  INFO(accepted << " accepted, " << rejected << " rejected, " << with_bays << " bays, " << united
                << " unions, " << points << " points");
  // With these seeds: 112 accepted, 88 rejected, 63 bays, 23 unions.
  CHECK(accepted >= 100);
  CHECK(with_bays >= 50);
  CHECK(united >= 20);
}
