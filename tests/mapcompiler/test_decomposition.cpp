// Properties of the convex decomposition and the global partition, checked with exact
// arithmetic: pieces convex and tiling their polygon, cells convex and tiling conv(Q), at most one
// piece per cell. Random polygons come from CGAL::random_polygon_2 with fixed seeds.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/point_generators_2.h>
#include <CGAL/random_polygon_2.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <tuple>

#include "diffeomap/error.hpp"
#include "diffeomap/mapcompiler/partition.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using namespace diffeomap::mapcompiler;

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using P = K::Point_2;
using Polygon = CGAL::Polygon_2<K>;

P kp(const Point2& p) { return P(p.x(), p.y()); }

Polygon to_polygon(const Ring& r) {
  Polygon poly;
  for (const auto& p : r) poly.push_back(kp(p));
  return poly;
}

EK::FT exact_area(const Ring& r) {
  EK::FT a = 0;
  const std::size_t n = r.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = r[i];
    const auto& q = r[(i + 1) % n];
    a += EK::FT(p.x()) * EK::FT(q.y()) - EK::FT(q.x()) * EK::FT(p.y());
  }
  return a / 2;
}

std::string ring_str(const Ring& r) {
  std::ostringstream s;
  s.precision(17);
  for (const auto& p : r) s << "(" << p.x() << "," << p.y() << ") ";
  return s.str();
}

/// Weakly convex (no right turn), counter-clockwise, simple, positive area.
bool is_convex_ccw(const Ring& r) {
  if (r.size() < 3) return false;
  const Polygon poly = to_polygon(r);
  if (!poly.is_simple()) return false;
  if (poly.orientation() != CGAL::COUNTERCLOCKWISE) return false;
  const std::size_t n = r.size();
  for (std::size_t i = 0; i < n; ++i)
    if (CGAL::orientation(kp(r[(i + n - 1) % n]), kp(r[i]), kp(r[(i + 1) % n])) == CGAL::RIGHT_TURN)
      return false;
  return true;
}

/// Separating-axis test on a convex CCW polygon: true when the closed half-plane right of some
/// edge of `a` contains all of `b` (so their interiors are disjoint).
bool separated_by_edge_of(const Ring& a, const Ring& b) {
  const std::size_t n = a.size();
  for (std::size_t i = 0; i < n; ++i) {
    const P p0 = kp(a[i]), p1 = kp(a[(i + 1) % n]);
    bool all_right = true;
    for (const auto& q : b)
      if (CGAL::orientation(p0, p1, kp(q)) == CGAL::LEFT_TURN) {
        all_right = false;
        break;
      }
    if (all_right) return true;
  }
  return false;
}

bool interiors_disjoint(const Ring& a, const Ring& b) {
  return separated_by_edge_of(a, b) || separated_by_edge_of(b, a);
}

/// A segment meets the interior of a convex CCW polygon (separating-axis test).
bool segment_meets_interior(const Point2& s0, const Point2& s1, const Ring& c) {
  const std::size_t n = c.size();
  for (std::size_t i = 0; i < n; ++i) {
    const P p0 = kp(c[i]), p1 = kp(c[(i + 1) % n]);
    if (CGAL::orientation(p0, p1, kp(s0)) != CGAL::LEFT_TURN &&
        CGAL::orientation(p0, p1, kp(s1)) != CGAL::LEFT_TURN)
      return false;
  }
  bool left = false, right = false;
  for (const auto& q : c) {
    const auto o = CGAL::orientation(kp(s0), kp(s1), kp(q));
    left |= o == CGAL::LEFT_TURN;
    right |= o == CGAL::RIGHT_TURN;
  }
  return left && right;
}

/// The convex ring c lies in the closed simple polygon `poly`.
bool convex_inside(const Ring& c, const Ring& poly) {
  const Polygon q = to_polygon(poly);
  for (const auto& p : c)
    if (q.bounded_side(kp(p)) == CGAL::ON_UNBOUNDED_SIDE) return false;
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i)
    if (segment_meets_interior(poly[i], poly[(i + 1) % n], c)) return false;
  return true;
}

/// Checks that `pieces` are convex and tile `poly` exactly; returns an empty string or a reason.
std::string check_tiling(const Ring& poly, const std::vector<Ring>& pieces) {
  EK::FT sum = 0;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    if (!is_convex_ccw(pieces[i])) return "piece " + std::to_string(i) + " not convex: " + ring_str(pieces[i]);
    if (!convex_inside(pieces[i], poly)) return "piece " + std::to_string(i) + " leaves the polygon";
    sum += exact_area(pieces[i]);
    for (std::size_t j = 0; j < i; ++j)
      if (!interiors_disjoint(pieces[i], pieces[j]))
        return "pieces " + std::to_string(j) + " and " + std::to_string(i) + " overlap";
  }
  if (sum != exact_area(poly)) return "piece areas do not add up to the polygon's area";
  // conforming: every piece edge inside the polygon is an edge of exactly one other piece
  std::map<std::pair<std::pair<double, double>, std::pair<double, double>>, int> edges;
  for (const auto& pc : pieces)
    for (std::size_t k = 0; k < pc.size(); ++k) {
      const auto& a = pc[k];
      const auto& b = pc[(k + 1) % pc.size()];
      ++edges[{{a.x(), a.y()}, {b.x(), b.y()}}];
    }
  for (const auto& [e, count] : edges) {
    const P a(e.first.first, e.first.second), b(e.second.first, e.second.second);
    bool on_boundary = false;
    for (std::size_t k = 0; k < poly.size() && !on_boundary; ++k) {
      const P p0 = kp(poly[k]), p1 = kp(poly[(k + 1) % poly.size()]);
      on_boundary = CGAL::collinear(p0, p1, a) && CGAL::collinear(p0, p1, b) &&
                    CGAL::collinear_are_ordered_along_line(p0, a, p1) &&
                    CGAL::collinear_are_ordered_along_line(p0, b, p1);
    }
    if (on_boundary) continue;
    const auto twin = edges.find({e.second, e.first});
    if (count != 1 || twin == edges.end() || twin->second != 1)
      return "cut edge (" + std::to_string(a.x()) + "," + std::to_string(a.y()) + ")-(" + std::to_string(b.x()) +
             "," + std::to_string(b.y()) + ") is not shared by exactly two pieces (T-junction)";
  }
  return {};
}

/// Drops consecutive repeated and collinear vertices (exact) and makes the ring CCW.
Ring normalise(Ring r) {
  bool changed = true;
  while (changed && r.size() >= 3) {
    changed = false;
    for (std::size_t i = 0; i < r.size() && r.size() >= 3; ++i) {
      const std::size_t n = r.size();
      if (CGAL::collinear(kp(r[(i + n - 1) % n]), kp(r[i]), kp(r[(i + 1) % n]))) {
        r.erase(r.begin() + static_cast<long>(i));
        changed = true;
        break;
      }
    }
  }
  if (to_polygon(r).orientation() == CGAL::CLOCKWISE) std::reverse(r.begin(), r.end());
  return r;
}

/// A random simple polygon with n vertices in [-size/2, size/2]² (general position), fixed seed.
Ring random_polygon(int n, unsigned seed, double size) {
  CGAL::Random rnd(seed);
  CGAL::Random_points_in_square_2<P> gen(size / 2, rnd);
  std::vector<P> raw;
  while (static_cast<int>(raw.size()) < n) raw.push_back(*gen++);
  Polygon poly;
  CGAL::random_polygon_2(n, std::back_inserter(poly), raw.begin());
  Ring r;
  for (auto it = poly.vertices_begin(); it != poly.vertices_end(); ++it) r.emplace_back(it->x(), it->y());
  return normalise(r);
}

/// A random orthogonal "double histogram" with k integer-height columns, scaled by `scale`
/// (0.1 makes every coordinate inexact in binary): many reflex vertices, collinear vertices
/// across the polygon, and reflex vertices that see only the inside of an edge.
Ring random_histogram(int k, unsigned seed, double scale) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> top(1, 8), bottom(-8, -1);
  std::vector<int> t(k), b(k);
  for (int i = 0; i < k; ++i) {
    t[i] = top(rng);
    b[i] = bottom(rng);
  }
  Ring r;
  for (int i = 0; i < k; ++i) {
    r.emplace_back(scale * i, scale * b[i]);
    r.emplace_back(scale * (i + 1), scale * b[i]);
  }
  for (int i = k - 1; i >= 0; --i) {
    r.emplace_back(scale * (i + 1), scale * t[i]);
    r.emplace_back(scale * i, scale * t[i]);
  }
  return normalise(r);
}

const DecompositionMethod kMethods[] = {DecompositionMethod::paper, DecompositionMethod::optimal,
                                        DecompositionMethod::approx};

}  // namespace

TEST_CASE("decompose_polygon: random simple polygons tile exactly with convex pieces", "[decomposition]") {
  int polygons = 0, steiner = 0;
  for (unsigned seed = 1; seed <= 2200; ++seed) {
    const int n = 4 + static_cast<int>(seed % 23);
    const Ring poly = seed % 3 == 0 ? random_histogram(2 + static_cast<int>(seed % 7), seed, seed % 2 ? 0.1 : 1.0)
                                    : random_polygon(n, seed, 10.0);
    REQUIRE(to_polygon(poly).is_simple());
    ++polygons;
    for (const auto method : kMethods) {
      if (method == DecompositionMethod::optimal && poly.size() > 16) continue;  // O(n^4)
      const auto d = decompose_polygon(poly, method);
      const std::string why = check_tiling(poly, d.pieces);
      INFO("seed " << seed << " method " << to_string(method) << " polygon " << ring_str(poly));
      REQUIRE(why == "");
      if (method == DecompositionMethod::paper) steiner += d.steiner_points;
    }
  }
  CHECK(polygons >= 2000);
  WARN("random polygons: " << polygons << ", Steiner cuts (paper): " << steiner);
}

namespace {
Ring ring(std::initializer_list<std::pair<double, double>> pts) {
  Ring r;
  for (const auto& [x, y] : pts) r.emplace_back(x, y);
  return r;
}
}  // namespace

TEST_CASE("decompose_polygon: named shapes", "[decomposition]") {
  struct Case {
    const char* name;
    Ring poly;
    std::size_t paper_pieces;  // expected piece count of the paper method, 0 = do not check
  };
  const std::vector<Case> cases = {
      {"U (scenario 1)", ring({{3, 3}, {7, 3}, {7, 7}, {6, 7}, {6, 4.5}, {4, 4.5}, {4, 7}, {3, 7}}), 3},
      {"comb (scenario 2)",
       ring({{4.5, 2}, {5.3, 2}, {5.3, 5}, {6.5, 5}, {6.5, 2.5}, {7.3, 2.5}, {7.3, 5}, {8.2, 5}, {8.2, 3}, {9, 3}, {9, 6}, {4.5, 6}}),
       0},
      {"spiral", ring({{0, 0}, {10, 0}, {10, 10}, {2, 10}, {2, 4}, {6, 4}, {6, 6}, {4, 6}, {4, 8}, {8, 8}, {8, 2}, {0, 2}}), 0},
      {"star", ring({{0, -5}, {1.2, -1.6}, {4.8, -1.5}, {1.9, 0.6}, {2.9, 4}, {0, 2}, {-2.9, 4}, {-1.9, 0.6}, {-4.8, -1.5}, {-1.2, -1.6}}), 0},
      {"Z", ring({{0, 0}, {6, 0}, {6, 1}, {2, 1}, {6, 4}, {6, 5}, {0, 5}, {0, 4}, {4, 4}, {0, 1}}), 0},
      {"L", ring({{0, 0}, {4, 0}, {4, 1}, {1, 1}, {1, 4}, {0, 4}}), 2},
      {"convex hexagon", ring({{0, 0}, {2, 0}, {3, 1}, {2, 2}, {0, 2}, {-1, 1}}), 1},
      {"triangle", ring({{0, 0}, {1, 0}, {0, 1}}), 1},
      // a reflex vertex whose resolving cone sees no vertex: needs a Steiner point
      {"crack", ring({{0, 0}, {10, 0}, {10, 10}, {5.1, 10}, {5, 1}, {4.9, 10}, {0, 10}}), 0},
      {"T", ring({{0, 0}, {1, 0}, {1, 3}, {3, 3}, {3, 4}, {-2, 4}, {-2, 3}, {0, 3}}), 3},
  };
  for (const auto& c : cases) {
    for (const auto method : kMethods) {
      INFO(c.name << " / " << to_string(method));
      const auto d = decompose_polygon(c.poly, method);
      CHECK(check_tiling(c.poly, d.pieces) == "");
      if (method == DecompositionMethod::paper && c.paper_pieces) CHECK(d.pieces.size() == c.paper_pieces);
      // each cut is a segment between two piece vertices
      for (const auto& cut : d.decomposing_lines) CHECK((cut.a - cut.b).norm() > 0);
    }
  }
}

TEST_CASE("decompose_polygon: the U is cut along its minimal-weight diagonals", "[decomposition]") {
  const Ring u = ring({{3, 3}, {7, 3}, {7, 7}, {6, 7}, {6, 4.5}, {4, 4.5}, {4, 7}, {3, 7}});
  const auto d = decompose_polygon(u, DecompositionMethod::paper);
  REQUIRE(d.decomposing_lines.size() == 2);
  REQUIRE(d.steiner_points == 0);
  // eq. 22 prefers (4,4.5)-(3,3) (weight 0.28) to the axis-parallel Steiner cut (weight 1)
  bool left = false, right = false;
  for (const auto& c : d.decomposing_lines) {
    const auto has = [&](double x, double y) {
      return (c.a == Point2(x, y)) || (c.b == Point2(x, y));
    };
    left |= has(4, 4.5) && has(3, 3);
    right |= has(6, 4.5) && has(7, 3);
  }
  CHECK(left);
  CHECK(right);
}

TEST_CASE("decompose_polygon: Steiner fallback is reported", "[decomposition]") {
  // a thin crack: the resolving cone of its tip sees only the inside of the bottom edge
  const Ring notch = ring({{0, 0}, {10, 0}, {10, 10}, {5.1, 10}, {5, 1}, {4.9, 10}, {0, 10}});
  const auto d = decompose_polygon(notch, DecompositionMethod::paper);
  CHECK(check_tiling(notch, d.pieces) == "");
  CHECK(d.steiner_points >= 1);
}

TEST_CASE("parse_method", "[decomposition]") {
  CHECK(parse_method("paper") == DecompositionMethod::paper);
  CHECK(parse_method("optimal") == DecompositionMethod::optimal);
  CHECK(parse_method("approx") == DecompositionMethod::approx);
  CHECK_THROWS_AS(parse_method("best"), diffeomap::Error);
  CHECK(std::string(to_string(DecompositionMethod::approx)) == "approx");
}

// ---------------------------------------------------------------------------------------------
// Global partition
// ---------------------------------------------------------------------------------------------
namespace {

/// Signed distance of p from the line a→b (positive on the left), in floating point.
double side(const Point2& a, const Point2& b, const Point2& p) {
  const Point2 e = b - a;
  return (e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x())) / e.norm();
}

/// Convex and counter-clockwise up to `eps` (cell vertices are rounded intersection points).
bool is_convex_tol(const Ring& r, double eps) {
  if (r.size() < 3 || exact_area(r) <= 0) return false;
  if (!to_polygon(r).is_simple()) return false;
  const std::size_t n = r.size();
  for (std::size_t i = 0; i < n; ++i)
    if (CGAL::orientation(kp(r[(i + n - 1) % n]), kp(r[i]), kp(r[(i + 1) % n])) == CGAL::RIGHT_TURN &&
        side(r[(i + n - 1) % n], r[i], r[(i + 1) % n]) < -eps)
      return false;
  return true;
}

/// Every point of `pts` lies in the convex CCW ring c, up to eps.
bool inside_tol(const Ring& pts, const Ring& c, double eps) {
  for (std::size_t i = 0; i < c.size(); ++i)
    for (const auto& p : pts)
      if (side(c[i], c[(i + 1) % c.size()], p) < -eps) return false;
  return true;
}

/// Interiors of two convex CCW rings are disjoint up to eps (separating-axis test).
bool disjoint_tol(const Ring& a, const Ring& b, double eps) {
  auto sep = [eps](const Ring& x, const Ring& y) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      bool all = true;
      for (const auto& p : y)
        if (side(x[i], x[(i + 1) % x.size()], p) > eps) {
          all = false;
          break;
        }
      if (all) return true;
    }
    return false;
  };
  return sep(a, b) || sep(b, a);
}

/// Checks every property of a partition; returns an empty string or the first failure.
/// Cell vertices that are constructed intersections are rounded to doubles, so cell convexity,
/// containment and disjointness are checked to 1e-12·diam(conv Q) and areas to 1e-12 relative.
/// Pieces are checked exactly.
std::string check_partition(const formats::Environment& env, const Partition& part) {
  if (!is_convex_ccw(part.hull)) return "hull not convex";
  const double hull_area = CGAL::to_double(exact_area(part.hull));
  // pieces tile their polygons
  for (std::size_t i = 0; i < env.obstacles.size(); ++i) {
    const std::string why = check_tiling(env.obstacles[i].ring, part.obstacles[i].pieces);
    if (!why.empty()) return "obstacle " + std::to_string(i) + ": " + why;
  }
  for (std::size_t i = 0; i < part.bays.size(); ++i) {
    const std::string why = check_tiling(part.bays[i], part.bay_pieces[i].pieces);
    if (!why.empty()) return "bay " + std::to_string(i) + ": " + why;
  }
  // region + bays = hull, exactly
  EK::FT material = exact_area(env.region);
  for (const auto& b : part.bays) material += exact_area(b);
  if (material != exact_area(part.hull)) return "region and bays do not add up to conv(Q)";
  // cells convex, inside the hull, pairwise disjoint, areas add up
  double sum = 0.0;
  std::map<std::tuple<bool, int, int>, int> holder;
  double diam = 0.0;
  for (const auto& p : part.hull)
    for (const auto& q : part.hull) diam = std::max(diam, (p - q).norm());
  const double eps = 1e-12 * diam;
  for (std::size_t c = 0; c < part.cells.size(); ++c) {
    const Cell& cell = part.cells[c];
    if (!is_convex_tol(cell.ring, eps)) return "cell " + std::to_string(c) + " not convex: " + ring_str(cell.ring);
    if (!inside_tol(cell.ring, part.hull, eps)) return "cell " + std::to_string(c) + " leaves conv(Q)";
    sum += CGAL::to_double(exact_area(cell.ring));
    for (std::size_t d = 0; d < c; ++d)
      if (!disjoint_tol(cell.ring, part.cells[d].ring, eps))
        return "cells " + std::to_string(d) + " and " + std::to_string(c) + " overlap";
    if (cell.piece) {
      const auto& pr = *cell.piece;
      const auto key = std::make_tuple(pr.bay, pr.polygon, pr.piece);
      if (holder.count(key)) return "piece held by two cells";
      holder[key] = static_cast<int>(c);
      const Ring& piece = pr.bay ? part.bay_pieces.at(pr.polygon).pieces.at(pr.piece)
                                 : part.obstacles.at(pr.polygon).pieces.at(pr.piece);
      if (!inside_tol(piece, cell.ring, eps))
        return "cell " + std::to_string(c) + " does not contain its piece: cell " + ring_str(cell.ring) +
               " piece " + ring_str(piece);
      if (cell.situation == Situation::none) return "bad situation";
    } else if (cell.situation != Situation::none) {
      return "empty cell with a situation";
    }
  }
  if (std::abs(sum - hull_area) > 1e-12 * hull_area) return "cell areas do not add up to conv(Q)";
  // every piece is in exactly one cell, and no cell holds material of another piece
  std::size_t pieces = 0;
  for (const auto& d : part.obstacles) pieces += d.pieces.size();
  for (const auto& d : part.bay_pieces) pieces += d.pieces.size();
  if (holder.size() != pieces) return "some piece has no cell";
  auto check_foreign = [&](const Ring& piece, bool bay, int poly, int k) -> std::string {
    for (std::size_t c = 0; c < part.cells.size(); ++c) {
      const auto& pr = part.cells[c].piece;
      if (pr && pr->bay == bay && pr->polygon == poly && pr->piece == k) continue;
      if (!disjoint_tol(piece, part.cells[c].ring, eps))
        return "cell " + std::to_string(c) + " overlaps a piece it does not hold";
    }
    return {};
  };
  for (std::size_t i = 0; i < part.obstacles.size(); ++i)
    for (std::size_t k = 0; k < part.obstacles[i].pieces.size(); ++k) {
      const auto why = check_foreign(part.obstacles[i].pieces[k], false, static_cast<int>(i), static_cast<int>(k));
      if (!why.empty()) return why;
    }
  for (std::size_t i = 0; i < part.bay_pieces.size(); ++i)
    for (std::size_t k = 0; k < part.bay_pieces[i].pieces.size(); ++k) {
      const auto why = check_foreign(part.bay_pieces[i].pieces[k], true, static_cast<int>(i), static_cast<int>(k));
      if (!why.empty()) return why;
    }
  return {};
}

std::string to_wkt(const formats::Environment& env) {
  std::ostringstream s;
  s.precision(17);
  auto ring_wkt = [&](const Ring& r) {
    s << "(";
    for (const auto& p : r) s << p.x() << " " << p.y() << ",";
    s << r[0].x() << " " << r[0].y() << ")";
  };
  s << "POLYGON(";
  ring_wkt(env.region);
  for (const auto& o : env.obstacles) {
    s << ",";
    ring_wkt(o.ring);
  }
  s << ")\n";
  return s.str();
}

formats::Environment env_from_wkt(const std::string& wkt, const std::string& name) {
  return normalize_environment(formats::parse_environment(wkt, name));
}

/// Random environment: a region (square, or a random simple polygon) and random simple
/// obstacles placed in disjoint slots that lie inside the region.
formats::Environment random_environment(unsigned seed) {
  std::mt19937 rng(seed);
  formats::Environment env;
  env.path = "random-" + std::to_string(seed);
  const bool square = seed % 2 == 0;
  if (square) {
    env.region = ring({{0, 0}, {100, 0}, {100, 100}, {0, 100}});
  } else {
    env.region = random_polygon(8 + static_cast<int>(seed % 10), seed * 7919u, 100.0);
    for (auto& p : env.region) p += Point2(50, 50);
  }
  const int slots = 4;
  const double w = 100.0 / slots;
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < slots; ++i)
    for (int j = 0; j < slots; ++j) {
      if (u(rng) < 0.4) continue;
      const double x0 = i * w + 1, y0 = j * w + 1, x1 = (i + 1) * w - 1, y1 = (j + 1) * w - 1;
      if (!convex_inside(ring({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}), env.region)) continue;
      const int n = 3 + static_cast<int>(rng() % 12);
      Ring ob = (rng() % 3 == 0) ? random_histogram(2 + static_cast<int>(rng() % 4), rng(), 1.0)
                                 : random_polygon(n, rng(), 1.0);
      // scale into the slot
      double minx = 1e300, miny = 1e300, maxx = -1e300, maxy = -1e300;
      for (const auto& p : ob) {
        minx = std::min(minx, p.x());
        miny = std::min(miny, p.y());
        maxx = std::max(maxx, p.x());
        maxy = std::max(maxy, p.y());
      }
      const double s = std::min((x1 - x0) / (maxx - minx), (y1 - y0) / (maxy - miny));
      for (auto& p : ob) p = Point2(x0 + (p.x() - minx) * s, y0 + (p.y() - miny) * s);
      ob = normalise(ob);
      if (ob.size() < 3 || !to_polygon(ob).is_simple()) continue;
      formats::Obstacle o;
      o.ring = ob;
      env.obstacles.push_back(o);
    }
  return env;
}

}  // namespace

TEST_CASE("decompose: random environments partition into convex cells with at most one piece", "[partition]") {
  int envs = 0, cells = 0, bays = 0;
  // DIFFEOMAP_STRESS_SEEDS=N runs N seeds instead of 120 (for a long soak, not in CI)
  const char* stress = std::getenv("DIFFEOMAP_STRESS_SEEDS");
  const unsigned last = stress ? static_cast<unsigned>(std::atoi(stress)) : 120u;
  for (unsigned seed = 1; seed <= last; ++seed) {
    const auto env = random_environment(seed);
    for (const auto method : kMethods) {
      if (method == DecompositionMethod::optimal && seed % 4) continue;
      INFO("seed " << seed << " method " << to_string(method));
      const Partition part = decompose(env, method);
      const std::string why = check_partition(env, part);
      if (!why.empty()) {
        const std::string path = diffeomap::test::output_dir().string() + "/partition-failure-" + std::to_string(seed) + ".wkt";
        std::ofstream(path) << to_wkt(env);
        WARN("environment written to " << path);
      }
      REQUIRE(why == "");
      cells += static_cast<int>(part.cells.size());
      bays += static_cast<int>(part.bays.size());
    }
    ++envs;
  }
  WARN("random environments: " << envs << ", cells: " << cells << ", bays: " << bays);
}

TEST_CASE("decompose: named environments", "[partition]") {
  struct Case {
    const char* name;
    std::string wkt;
  };
  const std::vector<Case> cases = {
      {"U", "POLYGON((0 0,10 0,10 10,0 10,0 0),(3 3,7 3,7 7,6 7,6 4.5,4 4.5,4 7,3 7,3 3))"},
      {"comb", "POLYGON((0 0,10 0,10 10,0 10,0 0),(4.5 2,5.3 2,5.3 5,6.5 5,6.5 2.5,7.3 2.5,7.3 5,8.2 5,8.2 3,9 3,9 6,4.5 6,4.5 2))"},
      {"spiral", "POLYGON((-2 -2,12 -2,12 12,-2 12,-2 -2),(0 0,10 0,10 10,2 10,2 4,6 4,6 6,4 6,4 8,8 8,8 2,0 2,0 0))"},
      {"star", "POLYGON((-10 -10,10 -10,10 10,-10 10,-10 -10),(0 -5,1.2 -1.6,4.8 -1.5,1.9 0.6,2.9 4,0 2,-2.9 4,-1.9 0.6,-4.8 -1.5,-1.2 -1.6,0 -5))"},
      {"Z", "POLYGON((-2 -2,8 -2,8 7,-2 7,-2 -2),(0 0,6 0,6 1,2 1,6 4,6 5,0 5,0 4,4 4,0 1,0 0))"},
      {"interlocking L's", "POLYGON((0 0,10 0,10 10,0 10,0 0),(2 2,6 2,6 3,3 3,3 7,2 7,2 2),(4 4,8 4,8 8,7 8,7 5,4 5,4 4))"},
      {"narrow gap", "POLYGON((0 0,10 0,10 10,0 10,0 0),(2 2,4.99 2,4.99 8,2 8,2 2),(5.01 2,8 2,8 8,5.01 8,5.01 2))"},
      {"obstacle touching the boundary", "POLYGON((0 0,10 0,10 10,0 10,0 0),(4 0,6 0,6 5,4 5,4 0),(2 7,3 7,3 8,2 8,2 7))"},
      {"nonconvex region", "POLYGON((0 0,10 0,10 10,6 10,6 4,4 4,4 10,0 10,0 0),(1 1,2 1,2 2,1 2,1 1))"},
      {"collinear and repeated vertices", "POLYGON((0 0,5 0,10 0,10 0,10 10,0 10,0 5,0 0),(3 3,5 3,7 3,7 7,7 7,3 7,3 3))"},
      {"empty region", "POLYGON((0 0,10 0,10 10,0 10,0 0))"},
  };
  for (const auto& c : cases) {
    const auto env = env_from_wkt(c.wkt, c.name);
    for (const auto method : kMethods) {
      INFO(c.name << " / " << to_string(method));
      const Partition part = decompose(env, method);
      CHECK(check_partition(env, part) == "");
      CHECK(!part.cells.empty());
    }
  }
}

TEST_CASE("decompose: the samples", "[partition]") {
  for (const char* name : {"scenario1.geojson", "scenario2.geojson"}) {
    const auto env = load_environment(std::string(DIFFEOMAP_SAMPLES_DIR) + "/" + name);
    for (const auto method : kMethods) {
      INFO(name << " / " << to_string(method));
      const Partition part = decompose(env, method);
      CHECK(check_partition(env, part) == "");
    }
  }
  // scenario 1: the U gives three pieces, each in its own cell, with the two cuts as common edges
  const auto env = load_environment(std::string(DIFFEOMAP_SAMPLES_DIR) + "/scenario1.geojson");
  const Partition part = decompose(env, DecompositionMethod::paper);
  REQUIRE(part.obstacles.size() == 1);
  CHECK(part.obstacles[0].pieces.size() == 3);
  int with_piece = 0;
  for (const auto& cell : part.cells)
    if (cell.piece) {
      ++with_piece;
      CHECK(cell.common_edges >= 1);
    }
  CHECK(with_piece == 3);
  CHECK(part.bays.empty());
}

TEST_CASE("decompose: bays of a nonconvex region touch the hull", "[partition]") {
  const auto env = env_from_wkt("POLYGON((0 0,10 0,10 10,6 10,6 4,4 4,4 10,0 10,0 0))", "notch");
  const Partition part = decompose(env, DecompositionMethod::paper);
  REQUIRE(part.bays.size() == 1);
  CHECK(CGAL::to_double(exact_area(part.bays[0])) == Approx(12.0));
  CHECK(part.hull.size() == 4);
  int bay_cells = 0;
  for (const auto& cell : part.cells)
    if (cell.piece && cell.piece->bay) {
      ++bay_cells;
      CHECK(cell.common_edges >= 1);  // the lid
    }
  CHECK(bay_cells == 1);
}

namespace {
/// DATA/decomposition/randomKK.wkt, the k-th random environment file below the test data folder.
std::filesystem::path random_environment_file(const std::filesystem::path& data, int k) {
  return data / "decomposition" / ((k < 10 ? "random0" : "random") + std::to_string(k) + ".wkt");
}
}  // namespace

TEST_CASE("decompose: the random environment files under tests/data/decomposition", "[partition]") {
  int files = 0;
  for (int k = 0; k < 20; ++k) {
    const std::string name = random_environment_file(DIFFEOMAP_TEST_DATA, k).string();
    const auto env = load_environment(name);
    for (const auto method : {DecompositionMethod::paper, DecompositionMethod::approx}) {
      INFO(name << " / " << to_string(method));
      CHECK(check_partition(env, decompose(env, method)) == "");
    }
    ++files;
  }
  CHECK(files == 20);
}

// Issue 18: the file name was formatted into a 64-byte buffer and cut off below a checkout whose
// path is a little long. The same name below a data folder of over 120 characters with a space.
TEST_CASE("decompose: the random environment files below a long data path with a space",
          "[partition]") {
  namespace fs = std::filesystem;
  const fs::path data = diffeomap::test::output_dir() / "long data path" /
                        "a folder name long enough that the whole path is well over one hundred "
                        "and twenty characters";
  REQUIRE(data.string().size() > 120);
  fs::remove_all(data);
  fs::create_directories(data / "decomposition");
  for (const int k : {0, 19}) {
    const fs::path name = random_environment_file(data, k);
    fs::copy_file(random_environment_file(DIFFEOMAP_TEST_DATA, k), name);
    INFO(name);
    REQUIRE(name.string().size() > data.string().size());
    const auto env = load_environment(name.string());
    const auto original =
        load_environment(random_environment_file(DIFFEOMAP_TEST_DATA, k).string());
    CHECK(env.path == name.string());
    CHECK(env.region == original.region);
    CHECK(env.obstacles.size() == original.obstacles.size());
    CHECK(check_partition(env, decompose(env, DecompositionMethod::paper)) == "");
  }
}
