// runtime::BoxGrid and its users (FreeSpace, MapChain) against brute-force scans of every item.
// The grid only narrows the candidates, so every answer must be the scan's: same candidates
// (at, for_each_in), same minimum (nearest), and bit-for-bit the same doubles from FreeSpace and
// MapChain as a loop over every edge or every elementary map. Fixed seeds; each CHECK can fail.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "diffeomap/geometry.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/runtime/box_grid.hpp"
#include "diffeomap/runtime/elementary.hpp"
#include "diffeomap/runtime/free_space.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Rng = std::mt19937_64;

double uni(Rng& r, double a, double b) { return std::uniform_real_distribution<double>(a, b)(r); }
int pick(Rng& r, int a, int b) { return std::uniform_int_distribution<int>(a, b)(r); }
template <class T>
const T& any_of(Rng& r, const std::vector<T>& v) { return v[static_cast<std::size_t>(pick(r, 0, static_cast<int>(v.size()) - 1))]; }

// Reproducers: doubles in hexfloat, so a failing case can be pasted back exactly.
std::string hex(double v) {
  std::ostringstream s;
  s << std::hexfloat << v;
  return s.str();
}
std::string hex(const Point2& p) { return "(" + hex(p.x()) + ", " + hex(p.y()) + ")"; }
std::string hex(const Box2& b) { return "[" + hex(b.min) + " .. " + hex(b.max) + "]"; }

bool valid(const Box2& b) {
  return b.min.x() <= b.max.x() && b.min.y() <= b.max.y() && b.min.allFinite() && b.max.allFinite();
}
// Closed boxes meet (a touching edge or corner counts).
bool meets(const Box2& a, const Box2& b) {
  return a.min.x() <= b.max.x() && b.min.x() <= a.max.x() && a.min.y() <= b.max.y() && b.min.y() <= a.max.y();
}

// Random boxes: ordinary, points, zero-width, on a coarse lattice (shared edges), inverted
// (must be left out), and (when `huge`) boxes a thousand to a million times the others.
std::vector<Box2> random_boxes(Rng& r, int n, bool huge) {
  std::vector<Box2> boxes;
  for (int k = 0; k < n; ++k) {
    const Point2 c(uni(r, -10, 10), uni(r, -10, 10));
    Box2 b;
    switch (pick(r, 0, 9)) {
      case 0:  // a point
        b = {c, c};
        break;
      case 1: {  // a zero-width segment
        const double h = uni(r, 0, 3);
        b = pick(r, 0, 1) ? Box2{c - Vector2(0, h), c + Vector2(0, h)} : Box2{c - Vector2(h, 0), c + Vector2(h, 0)};
        break;
      }
      case 2:  // inverted in x, y or both
        b = {c, c - Vector2(pick(r, 0, 1) ? uni(r, 0.01, 2) : -1.0, pick(r, 0, 1) ? uni(r, 0.01, 2) : -1.0)};
        if (b.min.x() <= b.max.x() && b.min.y() <= b.max.y()) std::swap(b.min, b.max);
        break;
      case 3:
        if (huge) {
          const double h = std::pow(10.0, uni(r, 3, 6));
          b = {c - Vector2(h, uni(r, 0, h)), c + Vector2(uni(r, 0, h), h)};
          break;
        }
        [[fallthrough]];
      case 4: {  // lattice: corners on multiples of 0.5, so boxes share edges exactly
        const Point2 lo = (c * 2).array().floor() / 2;
        b = {lo, lo + Vector2(0.5 * pick(r, 0, 4), 0.5 * pick(r, 0, 4))};
        break;
      }
      default: {
        const Vector2 h(uni(r, 0, 3), uni(r, 0, 3));
        b = {c - h, c + h};
      }
    }
    boxes.push_back(b);
  }
  return boxes;
}

// Points inside boxes, exactly on their edges and corners, on the union's box, outside it, NaN.
Point2 random_point(Rng& r, const std::vector<Box2>& boxes) {
  Box2 all{{-15, -15}, {15, 15}};
  for (const Box2& b : boxes)
    if (valid(b)) all = {all.min.cwiseMin(b.min), all.max.cwiseMax(b.max)};
  const int kind = boxes.empty() ? pick(r, 7, 10) : pick(r, 0, 10);
  const Box2& b = boxes.empty() ? all : any_of(r, boxes);
  const auto side = [&](double lo, double hi) { return pick(r, 0, 1) ? lo : hi; };
  switch (kind) {
    case 0:
    case 1: return {uni(r, std::min(b.min.x(), b.max.x()), std::max(b.min.x(), b.max.x())),
                    uni(r, std::min(b.min.y(), b.max.y()), std::max(b.min.y(), b.max.y()))};
    case 2: return {side(b.min.x(), b.max.x()), side(b.min.y(), b.max.y())};  // a corner
    case 3: return {side(b.min.x(), b.max.x()), uni(r, std::min(b.min.y(), b.max.y()), std::max(b.min.y(), b.max.y()))};
    case 4: return {uni(r, std::min(b.min.x(), b.max.x()), std::max(b.min.x(), b.max.x())), side(b.min.y(), b.max.y())};
    case 5: return {std::nextafter(side(b.min.x(), b.max.x()), side(-kInf, kInf)), side(b.min.y(), b.max.y())};
    case 6: return {0.5 * std::round(2 * uni(r, -10, 10)), 0.5 * std::round(2 * uni(r, -10, 10))};  // lattice
    case 7: return {side(all.min.x(), all.max.x()), uni(r, all.min.y(), all.max.y())};
    case 8: return {uni(r, -1, 1) * 1e7, uni(r, -1, 1) * 1e7};  // mostly outside
    case 9: return {pick(r, 0, 1) ? kNaN : uni(r, -10, 10), pick(r, 0, 1) ? kNaN : kInf};
    default: return {uni(r, all.min.x(), all.max.x()), uni(r, all.min.y(), all.max.y())};
  }
}

// A check in a hot loop: Catch's INFO and CHECK cost more than the queries themselves, so a
// failure is reported with its reproducer (`where`, streamed only then) and passes are not
// counted; each test case counts its comparisons instead. The first kReported failures of a test
// case are reported, and the test case ends with CHECK(expect_failures == 0) for the total.
int expect_failures = 0;
constexpr int kReported = 20;
#define EXPECT(cond, where)                                                 \
  do {                                                                      \
    if (!(cond) && ++expect_failures <= kReported) {                        \
      std::ostringstream expect_where_;                                     \
      expect_where_ << where;                                               \
      FAIL_CHECK("failed: " #cond "\n  at " << expect_where_.str());        \
    }                                                                       \
  } while (false)

std::vector<std::int32_t> ids_at(const BoxGrid& g, const Point2& p) {
  const BoxGrid::Items items = g.at(p);
  return {items.begin(), items.end()};
}
}  // namespace

// ---------------------------------------------------------------------------------------------
TEST_CASE("box_grid: at(p) lists every box that contains p, in increasing order", "[box_grid]") {
  expect_failures = 0;
  Rng rng(0xB0C5'0001);
  int checked = 0, hits = 0;
  for (const int n : {0, 1, 7, 300})
    for (int trial = 0; trial < 12; ++trial) {
      const std::vector<Box2> boxes = random_boxes(rng, n, trial % 3 == 2);
      const BoxGrid grid(boxes, trial % 2 ? 4.0 : 0.5);
      CHECK(grid.size() == boxes.size());
      Box2 all;
      bool any = false;
      for (const Box2& b : boxes)
        if (valid(b)) {
          all = any ? Box2{all.min.cwiseMin(b.min), all.max.cwiseMax(b.max)} : b;
          any = true;
        }
      if (!any) CHECK(grid.bucket_size() == 0.0);
      for (int q = 0; q < 400; ++q) {
        const Point2 p = random_point(rng, boxes);
        const std::vector<std::int32_t> ids = ids_at(grid, p);
        const auto where = [&] { return "n " + std::to_string(n) + " trial " + std::to_string(trial) + " p " + hex(p); };
        for (std::size_t k = 1; k < ids.size(); ++k) EXPECT(ids[k - 1] < ids[k], where() << " position " << k);
        for (std::int32_t id : ids) {
          REQUIRE((id >= 0 && id < n));
          // inverted boxes are left out
          EXPECT(valid(boxes[static_cast<std::size_t>(id)]), where() << " listed item " << id << " box " << hex(boxes[static_cast<std::size_t>(id)]));
        }
        if (!p.allFinite() || !any || !all.contains(p)) EXPECT(ids.empty(), where() << " (outside the grid)");
        for (int i = 0; i < n; ++i)
          if (valid(boxes[static_cast<std::size_t>(i)]) && boxes[static_cast<std::size_t>(i)].contains(p)) {
            EXPECT(std::binary_search(ids.begin(), ids.end(), i), where() << " item " << i << " box " << hex(boxes[static_cast<std::size_t>(i)]));
            ++hits;
          }
        ++checked;
      }
    }
  CHECK(checked == 4 * 12 * 400);
  CHECK(hits > 10000);  // the points do land in boxes, on their edges and corners
  CHECK(expect_failures == 0);
}

TEST_CASE("box_grid: boxes near the limits of double", "[box_grid]") {
  // Finite boxes whose extent overflows (max − min = ∞) or whose coordinates are huge.
  for (const double big : {1e300, 1e307, std::numeric_limits<double>::max()}) {
    INFO("boxes up to ±" << hex(big));
    const std::vector<Box2> boxes = {{{-big, -big}, {big, big}}, {{0, 0}, {1, 1}}, {{-big, 2}, {-big, 3}}};
    const BoxGrid grid(boxes);
    for (const Point2& p : {Point2(0.5, 0.5), Point2(big, big), Point2(-big, 2.5), Point2(0, -big)}) {
      INFO("p " << hex(p));
      const std::vector<std::int32_t> ids = ids_at(grid, p);
      for (int i = 0; i < 3; ++i)
        if (boxes[static_cast<std::size_t>(i)].contains(p)) CHECK(std::binary_search(ids.begin(), ids.end(), i));
    }
    int seen = 0;
    grid.for_each_in({{-1, -1}, {2, 2}}, [&](std::int32_t k) { seen |= 1 << k; });
    CHECK((seen & 3) == 3);
  }
}

// ---------------------------------------------------------------------------------------------
namespace {
struct Query {
  Box2 box;
  Point2 a, b;  // a point query has a == b
};

Query random_query(Rng& r, const std::vector<Box2>& boxes, bool segment) {
  Point2 a;
  switch (pick(r, 0, 5)) {
    case 0: {  // far outside the grid
      const double t = uni(r, 0, 2 * kPi);
      a = Point2(std::cos(t), std::sin(t)) * std::pow(10.0, uni(r, 2, 6));
      break;
    }
    case 1: {  // a corner of a box
      const Box2& b = any_of(r, boxes);
      a = {pick(r, 0, 1) ? b.min.x() : b.max.x(), pick(r, 0, 1) ? b.min.y() : b.max.y()};
      break;
    }
    default: a = {uni(r, -15, 15), uni(r, -15, 15)};
  }
  Point2 b = a;
  if (segment) {
    const int kind = pick(r, 0, 3);
    b = kind == 0 ? a : kind == 1 ? Point2(a + Vector2(uni(r, -1, 1), uni(r, -1, 1)))
                                  : Point2(uni(r, -15, 15), uni(r, -15, 15));
  }
  return {bounding_box(a, b), a, b};
}

// Checks nearest(query, distance) against the minimum over every valid item, with and without
// stop_below. `distance(i)` is the exact distance from the query to item i.
int checks = 0;  // nearest() comparisons made
template <class Distance>
void check_nearest(Rng& r, const BoxGrid& grid, const std::vector<Box2>& boxes, const Box2& query,
                   const Distance& distance, const std::string& label) {
  double brute = kInf;
  for (std::size_t i = 0; i < boxes.size(); ++i)
    if (valid(boxes[i])) brute = std::min(brute, distance(static_cast<std::int32_t>(i)));
  bool bad_id = false;
  const auto counted = [&](std::int32_t id) {
    if (id < 0 || static_cast<std::size_t>(id) >= boxes.size() || !valid(boxes[static_cast<std::size_t>(id)])) {
      bad_id = true;
      return kInf;
    }
    return distance(id);
  };
  const auto where = [&] { return label + " query " + hex(query) + " brute " + hex(brute); };
  const double got = grid.nearest(query, counted);
  EXPECT(got == brute, where() << " got " << hex(got));
  const std::vector<double> stops = {brute, std::nextafter(brute, kInf), std::nextafter(brute, -kInf),
                                     0.5 * brute, 2.0 * brute + 1e-3, 0.0, kInf, uni(r, 0, 5)};
  for (const double s : stops) {
    const double v = grid.nearest(query, counted, s);
    EXPECT((v < s) == (brute < s), where() << " stop_below " << hex(s) << " got " << hex(v));
    if (v < s) {
      EXPECT(v >= brute, where() << " stop_below " << hex(s) << " got " << hex(v));
      bool is_distance = false;
      for (std::size_t i = 0; i < boxes.size() && !is_distance; ++i)
        is_distance = valid(boxes[i]) && distance(static_cast<std::int32_t>(i)) == v;
      EXPECT(is_distance, where() << " stop_below " << hex(s) << " got " << hex(v));
    } else {
      EXPECT(v == brute, where() << " stop_below " << hex(s) << " got " << hex(v));  // the whole search ran
    }
  }
  EXPECT(!bad_id, where() << " (distance asked for an inverted or unknown item)");
  ++checks;
}
}  // namespace

TEST_CASE("box_grid: nearest equals the brute-force minimum (boxes and segments)", "[box_grid]") {
  expect_failures = 0;
  Rng rng(0xB0C5'0002);
  for (const int n : {1, 7, 300})
    for (int trial = 0; trial < 8; ++trial) {
      const std::string label = "n " + std::to_string(n) + " trial " + std::to_string(trial);
      // Items as boxes: distance from a point or a box to the box.
      {
        const std::vector<Box2> boxes = random_boxes(rng, n, trial == 7);
        const BoxGrid grid(boxes, trial % 2 ? 4.0 : 1.0);
        for (int q = 0; q < 36; ++q) {
          const Query Q = random_query(rng, boxes, q % 2 == 1);
          check_nearest(rng, grid, boxes, Q.box, [&](std::int32_t i) {
            return box_distance(Q.box, boxes[static_cast<std::size_t>(i)]);
          }, label + " boxes");
        }
      }
      // Items as segments (boxes = their bounding boxes): point-segment and segment-segment.
      {
        std::vector<Point2> a(static_cast<std::size_t>(n)), b(static_cast<std::size_t>(n));
        std::vector<Box2> boxes;
        for (int i = 0; i < n; ++i) {
          const std::size_t k = static_cast<std::size_t>(i);
          a[k] = i > 0 && pick(rng, 0, 3) == 0 ? b[k - 1] : Point2(uni(rng, -10, 10), uni(rng, -10, 10));  // chains
          switch (pick(rng, 0, 4)) {
            case 0: b[k] = a[k]; break;                                                      // zero length
            case 1: b[k] = a[k] + Vector2(uni(rng, -3, 3), 0.0); break;                       // horizontal
            case 2: b[k] = a[k] + Vector2(0.0, uni(rng, -3, 3)); break;                       // vertical
            default: b[k] = a[k] + Vector2(uni(rng, -3, 3), uni(rng, -3, 3));
          }
          boxes.push_back(bounding_box(a[k], b[k]));
        }
        const BoxGrid grid(boxes, 2.0);
        for (int q = 0; q < 36; ++q) {
          const bool segment = q % 2 == 1;
          Query Q = random_query(rng, boxes, segment);
          if (q % 7 == 0) {  // on an item's end point or inside an item
            const std::size_t k = static_cast<std::size_t>(pick(rng, 0, n - 1));
            Q.a = Q.b = a[k] + uni(rng, 0, 1) * (b[k] - a[k]);
            Q.box = bounding_box(Q.a, Q.b);
          }
          if (segment)
            check_nearest(rng, grid, boxes, Q.box, [&](std::int32_t i) {
              return segment_segment_distance(Q.a, Q.b, a[static_cast<std::size_t>(i)], b[static_cast<std::size_t>(i)]);
            }, label + " segments, segment query");
          else
            check_nearest(rng, grid, boxes, Q.box, [&](std::int32_t i) {
              return point_segment_distance(Q.a, a[static_cast<std::size_t>(i)], b[static_cast<std::size_t>(i)]);
            }, label + " segments, point query");
        }
      }
    }
  CHECK(checks == 3 * 8 * 72);
  const BoxGrid empty;
  CHECK(empty.nearest(Box2{}, [](std::int32_t) { return 0.0; }) == kInf);
  CHECK(expect_failures == 0);
}

TEST_CASE("box_grid: for_each_in visits every box that meets the query box", "[box_grid]") {
  expect_failures = 0;
  Rng rng(0xB0C5'0003);
  int met = 0;
  for (const int n : {0, 1, 7, 300})
    for (int trial = 0; trial < 10; ++trial) {
      const std::vector<Box2> boxes = random_boxes(rng, n, trial % 4 == 3);
      const BoxGrid grid(boxes, trial % 2 ? 4.0 : 0.7);
      for (int q = 0; q < 200; ++q) {
        Box2 query;
        const Point2 c = random_point(rng, boxes);
        switch (pick(rng, 0, 6)) {
          case 0: query = {c, c}; break;
          case 1: {  // touching a box from outside, exactly
            if (boxes.empty()) { query = {c, c}; break; }
            const Box2& b = any_of(rng, boxes);
            const double w = uni(rng, 0, 2);
            query = pick(rng, 0, 1) ? Box2{{b.max.x(), b.min.y() - w}, {b.max.x() + w, b.min.y()}}
                                    : Box2{{b.min.x() - w, b.max.y()}, {b.min.x(), b.max.y() + w}};
            break;
          }
          case 2: {  // infinite or huge query boxes
            const double big = pick(rng, 0, 1) ? kInf : 1e300;
            query = pick(rng, 0, 1) ? Box2{{-big, -big}, {big, big}} : Box2{{c.x(), -big}, {big, c.y()}};
            break;
          }
          default: {
            const Vector2 h(uni(rng, 0, 4), uni(rng, 0, 4));
            query = {c - h, c + h};
          }
        }
        if (!(query.min.x() <= query.max.x() && query.min.y() <= query.max.y())) continue;  // NaN
        std::vector<char> seen(static_cast<std::size_t>(n), 0);
        bool bad_id = false;
        grid.for_each_in(query, [&](std::int32_t k) {
          if (k < 0 || k >= n || !valid(boxes[static_cast<std::size_t>(k)])) bad_id = true;
          else seen[static_cast<std::size_t>(k)] = 1;
        });
        const auto where = [&] { return "n " + std::to_string(n) + " trial " + std::to_string(trial) + " query " + hex(query); };
        EXPECT(!bad_id, where() << " (visited an inverted or unknown item)");
        for (int i = 0; i < n; ++i)
          if (valid(boxes[static_cast<std::size_t>(i)]) && meets(query, boxes[static_cast<std::size_t>(i)])) {
            EXPECT(seen[static_cast<std::size_t>(i)], where() << " item " << i << " box " << hex(boxes[static_cast<std::size_t>(i)]));
            ++met;
          }
      }
    }
  CHECK(met > 50000);
  CHECK(expect_failures == 0);
}

// ---------------------------------------------------------------------------------------------
namespace {
// A convex polygon with n vertices on the circle (c, radius), angles jittered, CCW or CW.
Ring convex_polygon(Rng& r, const Point2& c, double radius, int n, bool ccw) {
  Ring ring;
  const double t0 = uni(r, 0, 2 * kPi);
  for (int k = 0; k < n; ++k) {
    const double t = t0 + 2 * kPi * (k + uni(r, -0.3, 0.3)) / n;
    ring.push_back(c + radius * Vector2(std::cos(t), std::sin(t)));
  }
  if (!ccw) std::reverse(ring.begin(), ring.end());
  return ring;
}

struct Scene {
  Ring region;
  std::vector<Ring> obstacles;
};

// A square or a star-shaped ("convex-ish") region and up to `count` small disjoint convex
// obstacles (axis-aligned squares or random convex polygons) placed by rejection.
Scene random_scene(Rng& r, int count) {
  Scene s;
  const bool square = pick(r, 0, 1) == 0;
  if (square) {
    s.region = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
    if (pick(r, 0, 1)) std::reverse(s.region.begin(), s.region.end());
  } else {
    const int n = pick(r, 5, 24);
    const double t0 = uni(r, 0, 2 * kPi);
    for (int k = 0; k < n; ++k) {
      const double t = t0 + 2 * kPi * (k + uni(r, -0.3, 0.3)) / n;
      s.region.push_back(Point2(5, 5) + 5 * uni(r, 0.75, 1.0) * Vector2(std::cos(t), std::sin(t)));
    }
    if (pick(r, 0, 1)) std::reverse(s.region.begin(), s.region.end());
  }
  std::vector<std::pair<Point2, double>> discs;
  for (int attempt = 0; attempt < 4000 && static_cast<int>(discs.size()) < count; ++attempt) {
    const double rho = uni(r, 0.1, 0.6);
    const Point2 c(uni(r, 0, 10), uni(r, 0, 10));
    if (!point_in_ring(c, s.region)) continue;
    double to_region = kInf;
    for (std::size_t i = 0; i < s.region.size(); ++i)
      to_region = std::min(to_region, point_segment_distance(c, s.region[i], s.region[(i + 1) % s.region.size()]));
    if (to_region < rho + 0.02) continue;
    bool clear = true;
    for (const auto& d : discs) clear = clear && (c - d.first).norm() > rho + d.second + 0.02;
    if (!clear) continue;
    discs.push_back({c, rho});
    const bool ccw = pick(r, 0, 1) == 0;
    if (pick(r, 0, 2) == 0) {  // axis-aligned square (points exactly on its edges are easy to make)
      const double h = 0.5 * std::round(rho / std::sqrt(2.0) * 64) / 32;  // a dyadic half-size
      const Point2 q = (c * 64).array().round() / 64;
      Ring sq = {q + Vector2(-h, -h), q + Vector2(h, -h), q + Vector2(h, h), q + Vector2(-h, h)};
      if (!ccw) std::reverse(sq.begin(), sq.end());
      s.obstacles.push_back(sq);
    } else {
      s.obstacles.push_back(convex_polygon(r, c, rho, pick(r, 3, 8), ccw));
    }
  }
  return s;
}

// The brute-force references: a scan of every edge in order, as FreeSpace documents.
struct BruteFree {
  struct Edge {
    Point2 a, b;
    Vector2 inward;
  };
  Ring region;
  std::vector<Ring> obstacles;
  std::vector<Edge> edges;
  Box2 box;

  BruteFree(const Ring& reg, const std::vector<Ring>& obs) : region(reg), obstacles(obs) {
    box = {region.front(), region.front()};
    for (const Point2& p : region) box = {box.min.cwiseMin(p), box.max.cwiseMax(p)};
    const auto add = [&](const Ring& ring, bool inward_left) {
      for (std::size_t i = 0; i < ring.size(); ++i) {
        const Point2& a = ring[i];
        const Point2& b = ring[(i + 1) % ring.size()];
        Vector2 t = b - a;
        const double len = t.norm();
        if (!(len > 0.0)) continue;
        t /= len;
        const Vector2 left(-t.y(), t.x());
        edges.push_back({a, b, inward_left ? left : Vector2(-left)});
      }
    };
    add(region, signed_area(region) > 0);
    for (const Ring& o : obstacles) add(o, signed_area(o) < 0);
  }
  bool contains(const Point2& p) const {
    if (!point_in_ring(p, region)) return false;
    for (const Ring& o : obstacles)
      if (point_in_ring(p, o)) return false;
    return true;
  }
  double clearance(const Point2& p) const {
    double best = kInf;
    for (const Edge& e : edges) best = std::min(best, point_segment_distance(p, e.a, e.b));
    return best;
  }
  double segment_clearance(const Point2& a, const Point2& b) const {
    double best = kInf;
    for (const Edge& e : edges) best = std::min(best, segment_segment_distance(a, b, e.a, e.b));
    return best;
  }
  bool is_edge_distance(const Point2& a, const Point2& b, double v) const {
    for (const Edge& e : edges)
      if (segment_segment_distance(a, b, e.a, e.b) == v) return true;
    return false;
  }
  Point2 nearest_boundary_point(const Point2& p) const {
    double best = kInf;
    Point2 q = p;
    for (const Edge& e : edges) {  // the first nearest edge in order
      const Vector2 ab = e.b - e.a;
      const double t = std::clamp((p - e.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      const Point2 c = e.a + t * ab;
      const double d = (p - c).norm();
      if (d < best) {
        best = d;
        q = c;
      }
    }
    return q;
  }
  Vector2 escape_direction(const Point2& p) const {
    const double d = clearance(p);
    const double tiny = 1e-12 * std::max(1.0, box.extent().norm());
    if (d > tiny) {
      const Vector2 away = (p - nearest_boundary_point(p)).normalized();
      return contains(p) ? away : Vector2(-away);
    }
    Vector2 sum(0.0, 0.0);
    for (const Edge& e : edges)
      if (point_segment_distance(p, e.a, e.b) <= tiny) sum += e.inward;
    if (sum.norm() < 1e-12) return Vector2(0.0, 0.0);
    return sum.normalized();
  }
};

// Points everywhere a query is delicate: on vertices and edges exactly, within and just beyond
// the on-boundary tolerance, near the boundary, outside, and anywhere.
Point2 free_space_point(Rng& r, const BruteFree& ref) {
  const auto& e = any_of(r, ref.edges);
  const double tiny = 1e-12 * std::max(1.0, ref.box.extent().norm());
  const Vector2 axis = any_of(r, std::vector<Vector2>{{1, 0}, {-1, 0}, {0, 1}, {0, -1}});
  switch (pick(r, 0, 11)) {
    case 0: return e.a;                                   // a vertex
    case 1: return 0.5 * (e.a + e.b);                     // exact on axis-aligned edges
    case 2: return e.a + uni(r, 0, 1) * (e.b - e.a);      // on an edge (to rounding)
    case 3: {                                             // exactly on an axis-aligned edge
      const double t = uni(r, 0, 1);
      return e.a.x() == e.b.x() ? Point2(e.a.x(), e.a.y() + t * (e.b.y() - e.a.y()))
                                : Point2(e.a.x() + t * (e.b.x() - e.a.x()), e.a.y());
    }
    case 4: return e.a + tiny * axis;                     // at the on-boundary tolerance
    case 5: return e.a + std::nextafter(tiny, kInf) * axis;
    case 6: return e.a + any_of(r, std::vector<double>{0.5, 1.0, 2.0, 1e3}) * tiny * Vector2(uni(r, -1, 1), uni(r, -1, 1));
    case 7: return 0.5 * (e.a + e.b) + uni(r, -1e-6, 1e-6) * e.inward;  // near an edge
    case 8: return {uni(r, -20, 30), uni(r, -20, 30)};    // partly outside Q
    default: return {uni(r, ref.box.min.x() - 0.5, ref.box.max.x() + 0.5), uni(r, ref.box.min.y() - 0.5, ref.box.max.y() + 0.5)};
  }
}

int free_checks = 0;  // points checked
void check_free_space(Rng& r, const Ring& region, const std::vector<Ring>& obstacles, int points,
                      const std::string& label) {
  const FreeSpace F(region, obstacles);
  const BruteFree ref(region, obstacles);
  for (int q = 0; q < points; ++q) {
    const Point2 p = free_space_point(r, ref);
    const auto where = [&] { return label + " point " + std::to_string(q) + " p " + hex(p); };
    EXPECT(F.contains(p) == ref.contains(p), where());
    EXPECT(F.clearance(p) == ref.clearance(p), where() << " clearance " << hex(F.clearance(p)) << " reference " << hex(ref.clearance(p)));
    const Point2 nb = F.nearest_boundary_point(p), nb_ref = ref.nearest_boundary_point(p);
    EXPECT(nb == nb_ref, where() << " nearest boundary point " << hex(nb) << " reference " << hex(nb_ref));
    const Vector2 esc = F.escape_direction(p), esc_ref = ref.escape_direction(p);
    EXPECT(esc == esc_ref, where() << " escape " << hex(esc) << " reference " << hex(esc_ref));

    // Segments from p: short, long, degenerate, to a vertex, along an edge.
    Point2 b;
    switch (pick(r, 0, 5)) {
      case 0: b = p; break;
      case 1: b = any_of(r, ref.edges).a; break;
      case 2: b = free_space_point(r, ref); break;
      case 3: b = p + Vector2(uni(r, -12, 12), uni(r, -12, 12)); break;
      default: b = p + Vector2(uni(r, -0.5, 0.5), uni(r, -0.5, 0.5));
    }
    const double brute = ref.segment_clearance(p, b);
    const auto seg = [&] { return where() + " segment to " + hex(b) + " brute clearance " + hex(brute); };
    EXPECT(F.segment_clearance(p, b) == brute, seg() << " got " << hex(F.segment_clearance(p, b)));
    for (const double t : {brute, std::nextafter(brute, kInf), std::nextafter(brute, -kInf), 0.5 * brute,
                           2.0 * brute, 0.0, 0.05, 1.0, uni(r, 0, 3), 1e300, kInf}) {
      const double v = F.segment_clearance_at_least(p, b, t);
      EXPECT((v < t) == (brute < t), seg() << " at_least(threshold " << hex(t) << ") = " << hex(v));
      if (v < t) {
        EXPECT(v >= brute, seg() << " at_least(threshold " << hex(t) << ") = " << hex(v));
        EXPECT(ref.is_edge_distance(p, b, v), seg() << " at_least(threshold " << hex(t) << ") = " << hex(v));
      }
    }
    ++free_checks;
  }
}
}  // namespace

TEST_CASE("box_grid: FreeSpace queries equal a scan of every edge", "[box_grid]") {
  expect_failures = 0;
  Rng rng(0xB0C5'0004);
  int obstacles_total = 0;
  for (int scene = 0; scene < 24; ++scene) {
    const int count = scene < 3 ? scene : pick(rng, 0, 60);
    const Scene s = random_scene(rng, count);
    obstacles_total += static_cast<int>(s.obstacles.size());
    check_free_space(rng, s.region, s.obstacles, 250, "scene " + std::to_string(scene) + " (" +
                     std::to_string(s.obstacles.size()) + " obstacles)");
  }
  CHECK(obstacles_total > 300);  // rejection sampling did place obstacles
  CHECK(free_checks >= 24 * 250);
  CHECK(expect_failures == 0);
}

namespace {
// A compiled map in the repository (the version-1 golden file of scenario 1: an edge-collapse
// chain and a point collapse). The samples' .dmap files are caches, absent from a fresh clone.
const formats::DmapFile& compiled_sample() {
  static const formats::DmapFile f =
      formats::read_dmap(std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap");
  return f;
}
}  // namespace

TEST_CASE("box_grid: FreeSpace of a compiled map equals a scan of every edge", "[box_grid]") {
  expect_failures = 0;
  const formats::DmapFile& f = compiled_sample();
  REQUIRE(!f.obstacles.empty());
  Rng rng(0xB0C5'0005);
  check_free_space(rng, f.region, f.obstacles, 1500, "golden scenario1");
  CHECK(expect_failures == 0);
}

// ---------------------------------------------------------------------------------------------
namespace {
// The chain as it was evaluated before the index: every map in order, with the box test.
bool in_tol_box(const ElementaryMap& m, const Point2& p) {
  const Box2& b = m.cell_box();
  const double tol = 1e-12 * (b.extent().norm() + 1.0);
  return p.x() >= b.min.x() - tol && p.x() <= b.max.x() + tol && p.y() >= b.min.y() - tol &&
         p.y() <= b.max.y() + tol;
}
Point2 brute_phi(const MapChain& c, const Point2& x, Matrix2* jacobian = nullptr) {
  Point2 p = x;
  if (jacobian) jacobian->setIdentity();
  Matrix2 J;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!in_tol_box(c[i], p)) continue;
    if (jacobian) {
      p = c[i].forward(p, &J);
      *jacobian = J * *jacobian;
    } else {
      p = c[i].forward(p);
    }
  }
  return p;
}
Point2 brute_phi_inv(const MapChain& c, const Point2& y) {
  Point2 p = y;
  for (std::size_t i = c.size(); i-- > 0;)
    if (in_tol_box(c[i], p)) p = c[i].inverse(p);
  return p;
}
std::uint64_t brute_signature(const MapChain& c, const Point2& x) {
  Point2 p = x;
  std::uint64_t s = 1469598103934665603ull;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!in_tol_box(c[i], p)) {
      s = (s ^ 0u) * 1099511628211ull;
      continue;
    }
    s = (s ^ c[i].signature(p)) * 1099511628211ull;
    p = c[i].forward(p);
  }
  return s;
}
// Bitwise equality that also holds for equal NaNs.
bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }
bool same(const Point2& a, const Point2& b) { return same(a.x(), b.x()) && same(a.y(), b.y()); }
bool same(const Matrix2& a, const Matrix2& b) {
  return same(a(0, 0), b(0, 0)) && same(a(0, 1), b(0, 1)) && same(a(1, 0), b(1, 0)) && same(a(1, 1), b(1, 1));
}

// Overlapping elementary maps: convex cells (vertices on a circle) with a convex piece around
// the centre; `count` of them over [0, 100]².
std::vector<formats::MapStep> random_steps(Rng& r, int count) {
  std::vector<formats::MapStep> steps;
  for (int k = 0; k < count; ++k) {
    formats::MapStep s;
    // Mostly eq. 23 maps; some of the other kinds on the same geometry (the chain's skipping
    // does not depend on the kind, and their evaluation is deterministic all the same).
    const int kind = pick(r, 0, 7);
    s.kind = kind < 5 ? formats::StepKind::point_collapse : static_cast<formats::StepKind>(kind - 4);
    const double t = uni(r, 0, 2 * kPi);
    s.direction = Vector2(std::cos(t), std::sin(t));
    const Point2 o(uni(r, 0, 100), uni(r, 0, 100));
    const double R = uni(r, 2, 15);
    if (pick(r, 0, 3) == 0) {  // an axis-aligned square cell, so points land on its box edges
      s.cell = {o + Vector2(-R, -R), o + Vector2(R, -R), o + Vector2(R, R), o + Vector2(-R, R)};
    } else {
      s.cell = convex_polygon(r, o, R, pick(r, 4, 9), true);
    }
    s.centre = o + 0.1 * R * Vector2(uni(r, -1, 1), uni(r, -1, 1));
    // Now and then the centre on a cell vertex (edge_front's apex) or outside the cell: the rays
    // from it then move points outside the cell too, which MapChain's occupancy bits must allow.
    switch (pick(r, 0, 5)) {
      case 0: s.centre = any_of(r, s.cell); break;
      case 1: s.centre = o + R * Vector2(uni(r, 1.2, 2.0), uni(r, -0.5, 0.5)); break;
      default: break;
    }
    s.piece = convex_polygon(r, s.centre, uni(r, 0.05, 0.3) * R, pick(r, 4, 8), true);
    s.obstacle = k;
    s.piece_index = 0;
    s.situation = 1;
    steps.push_back(s);
  }
  return steps;
}

Point2 chain_point(Rng& r, const MapChain& c, const Box2& range) {
  if (c.size() == 0 || pick(r, 0, 4) == 0) {
    switch (pick(r, 0, 3)) {
      case 0: return {kNaN, uni(r, range.min.y(), range.max.y())};
      case 1: return {kInf, -kInf};
      default: return {uni(r, range.min.x(), range.max.x()), uni(r, range.min.y(), range.max.y())};
    }
  }
  const ElementaryMap& m = c[static_cast<std::size_t>(pick(r, 0, static_cast<int>(c.size()) - 1))];
  const Box2& b = m.cell_box();
  const double tol = 1e-12 * (b.extent().norm() + 1.0);
  const auto side = [&](double lo, double hi) { return pick(r, 0, 1) ? lo : hi; };
  switch (pick(r, 0, 7)) {
    case 0: return {side(b.min.x(), b.max.x()), uni(r, b.min.y(), b.max.y())};             // on the box
    case 1: return {side(b.min.x() - tol, b.max.x() + tol), uni(r, b.min.y(), b.max.y())}; // on the tolerance
    case 2: return {side(std::nextafter(b.min.x() - tol, -kInf), std::nextafter(b.max.x() + tol, kInf)),
                    uni(r, b.min.y(), b.max.y())};                                           // just outside it
    case 3: return {side(b.min.x(), b.max.x()), side(b.min.y(), b.max.y())};                // a box corner
    case 4: return m.step().centre;
    case 5: return any_of(r, m.step().cell);
    default: return {uni(r, b.min.x(), b.max.x()), uni(r, b.min.y(), b.max.y())};
  }
}

int chain_checks = 0;  // points checked
void check_chain(Rng& r, const std::vector<formats::MapStep>& steps, int points, const std::string& label) {
  const MapChain c(steps);
  REQUIRE(c.size() == steps.size());
  Box2 range{{-5, -5}, {105, 105}};
  for (std::size_t i = 0; i < c.size(); ++i)
    range = {range.min.cwiseMin(c[i].cell_box().min), range.max.cwiseMax(c[i].cell_box().max)};
  range = {range.min - Vector2(5, 5), range.max + Vector2(5, 5)};
  for (int q = 0; q < points; ++q) {
    const Point2 x = chain_point(r, c, range);
    const auto where = [&] { return label + " point " + std::to_string(q) + " x " + hex(x); };
    Matrix2 J, J_ref;
    const Point2 y = c.phi(x, &J);
    const Point2 y_ref = brute_phi(c, x, &J_ref);
    EXPECT(same(y, y_ref), where() << " phi " << hex(y) << " reference " << hex(y_ref));
    EXPECT(same(J, J_ref), where() << " Jacobian of phi");
    EXPECT(same(c.phi(x), y_ref), where() << " phi without Jacobian " << hex(c.phi(x)) << " reference " << hex(y_ref));
    EXPECT(c.signature(x) == brute_signature(c, x), where() << " signature " << c.signature(x) << " reference " << brute_signature(c, x));
    // φ⁻¹ at the point itself and at its image (where the inverse is meaningful).
    for (const Point2& w : {x, y_ref}) {
      const Point2 v = c.phi_inv(w), v_ref = brute_phi_inv(c, w);
      EXPECT(same(v, v_ref), where() << " phi_inv at " << hex(w) << " = " << hex(v) << " reference " << hex(v_ref));
    }
    ++chain_checks;
    if (q % 8 == 0) {  // the Jacobian of φ⁻¹ is Jφ at φ⁻¹(y), inverted
      Matrix2 Ji, Jf;
      const Point2 v = c.phi_inv(y_ref, &Ji);
      brute_phi(c, brute_phi_inv(c, y_ref), &Jf);
      const double det = Jf.determinant();
      const Matrix2 Ji_ref = det != 0.0 && std::isfinite(det) ? Matrix2(Jf.inverse())
                                                             : Matrix2::Constant(kNaN);
      EXPECT(same(v, brute_phi_inv(c, y_ref)), where() << " phi_inv with Jacobian at " << hex(y_ref));
      EXPECT(same(Ji, Ji_ref), where() << " Jacobian of phi_inv at " << hex(y_ref));
    }
  }
}
}  // namespace

TEST_CASE("box_grid: MapChain equals the loop over every elementary map", "[box_grid]") {
  expect_failures = 0;
  Rng rng(0xB0C5'0006);
  for (const int count : {0, 1, 5, 60, 300}) {
    const std::vector<formats::MapStep> steps = random_steps(rng, count);
    check_chain(rng, steps, count >= 60 ? 2500 : 600, std::to_string(count) + " random maps");
  }
  CHECK(chain_checks == 3 * 600 + 2 * 2500);
  CHECK(expect_failures == 0);
}

TEST_CASE("box_grid: MapChain of a compiled map equals the loop over every elementary map", "[box_grid]") {
  expect_failures = 0;
  const formats::DmapFile& f = compiled_sample();
  REQUIRE(f.steps.size() >= 3);
  Rng rng(0xB0C5'0007);
  check_chain(rng, f.steps, 4000, "golden scenario1 (" + std::to_string(f.steps.size()) + " maps)");
  CHECK(expect_failures == 0);
}

// ---------------------------------------------------------------------------------------------
// Minimal reproducers of what the properties above found (each also fails there).
TEST_CASE("box_grid: for_each_in with an infinite box visits every item", "[box_grid]") {
  const BoxGrid grid({{{0, 0}, {1, 1}}, {{9, 9}, {10, 10}}});
  int seen = 0;
  grid.for_each_in({{-kInf, -kInf}, {kInf, kInf}}, [&](std::int32_t k) { seen |= 1 << k; });
  CHECK(seen == 3);
  // Through FreeSpace: with an infinite threshold every edge is closer than it, so the answer is
  // below it. Here the grid's lower-left bucket (the only one visited) holds no edge.
  const FreeSpace F({{10, 0}, {10, 10}, {0, 10}, {5, 5}}, {});
  const Point2 a(8, 8), b(9, 8);
  REQUIRE(F.segment_clearance(a, b) == 1.0);
  CHECK(F.segment_clearance_at_least(a, b, kInf) < kInf);
}

TEST_CASE("box_grid: segment_clearance_at_least one ulp above the clearance", "[box_grid]") {
  // The nearest boundary point is the corner (0, 10): the segment-edge distance (a norm) is one
  // ulp below the box distance (a hypot), which the prefilter compares with the threshold.
  const FreeSpace F({{0, 0}, {10, 0}, {10, 10}, {0, 10}}, {});
  const Point2 a(-0x1.7d19b670b046ep+2, 0x1.95b11852e2698p+4), b(-0x1.7eca651d781c6p+3, 0x1.c425d15b31f36p+4);
  const double c = F.segment_clearance(a, b);
  const double t = std::nextafter(c, kInf);
  INFO("clearance " << hex(c) << " threshold " << hex(t));
  CHECK(F.segment_clearance_at_least(a, b, t) < t);
}
