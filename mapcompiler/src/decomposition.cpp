// Convex decomposition of one simple polygon: the paper's visibility-based method (Sec. 4.1.1,
// eq. 21-22) and CGAL's optimal / approximate convex partitions for comparison.
//
// Every geometric decision uses the exact predicates of Epick. Pieces only ever use input
// vertices, plus Steiner points that are verified to lie exactly on their polygon edge, so the
// pieces tile the input polygon exactly and neighbouring pieces share exact vertex coordinates.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Partition_traits_2.h>
#include <CGAL/partition_2.h>

#include <algorithm>
#include <limits>
#include <optional>
#include <tuple>
#include <cmath>
#include <list>
#include <map>
#include <numeric>
#include <set>
#include <utility>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"

namespace diffeomap::mapcompiler {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P = K::Point_2;
using S = K::Segment_2;
using Poly = std::vector<P>;

P to_cgal(const Point2& p) { return P(p.x(), p.y()); }
Point2 to_eigen(const P& p) { return Point2(p.x(), p.y()); }

std::size_t nxt(std::size_t i, std::size_t n) { return i + 1 == n ? 0 : i + 1; }
std::size_t prv(std::size_t i, std::size_t n) { return i == 0 ? n - 1 : i - 1; }

bool is_reflex(const Poly& q, std::size_t i) {
  const std::size_t n = q.size();
  return CGAL::orientation(q[prv(i, n)], q[i], q[nxt(i, n)]) == CGAL::RIGHT_TURN;
}

/// Eq. 22: |cos α − cos β|, α and β the angles between the cut v→w and the edges v→prev, v→next.
/// Only a preference among candidates that are all checked exactly, so doubles are fine here.
double cut_weight(const P& prev, const P& v, const P& next, const P& w) {
  const double dx = w.x() - v.x(), dy = w.y() - v.y();
  const double ax = prev.x() - v.x(), ay = prev.y() - v.y();
  const double bx = next.x() - v.x(), by = next.y() - v.y();
  const double d = std::hypot(dx, dy), a = std::hypot(ax, ay), b = std::hypot(bx, by);
  const double ca = (dx * ax + dy * ay) / (d * a);
  const double cb = (dx * bx + dy * by) / (d * b);
  return std::abs(ca - cb);
}

/// True when a cut from vertex i towards w leaves an angle <= π on both sides of it at i.
bool resolves(const Poly& q, std::size_t i, const P& w) {
  const std::size_t n = q.size();
  const P& v = q[i];
  return CGAL::orientation(v, q[nxt(i, n)], w) != CGAL::RIGHT_TURN &&
         CGAL::orientation(v, q[prv(i, n)], w) != CGAL::LEFT_TURN;
}

/// True when the direction v→w points strictly into the polygon's interior at vertex i.
bool points_inside(const Poly& q, std::size_t i, const P& w) {
  const std::size_t n = q.size();
  const P& v = q[i];
  const P& a = q[prv(i, n)];
  const P& b = q[nxt(i, n)];
  const auto oa = CGAL::orientation(v, a, w);
  const auto ob = CGAL::orientation(v, b, w);
  if (CGAL::orientation(a, v, b) == CGAL::RIGHT_TURN) {
    // reflex: inside unless w lies in the closed exterior wedge from v→a ccw to v→b
    return !(oa != CGAL::RIGHT_TURN && ob != CGAL::LEFT_TURN);
  }
  // convex or straight: strictly between v→b and v→a counter-clockwise
  return ob == CGAL::LEFT_TURN && oa == CGAL::RIGHT_TURN;
}

/// True when the segment q[i]→w lies inside the polygon and touches its boundary only at its
/// ends. `skip` is the index of an edge that w lies on (Steiner point), or n for none; j is the
/// vertex index of w, or n when w is not a vertex.
bool visible(const Poly& q, std::size_t i, const P& w, std::size_t j, std::size_t skip) {
  const std::size_t n = q.size();
  const P& v = q[i];
  if (!points_inside(q, i, w)) return false;
  const S cut(v, w);
  for (std::size_t k = 0; k < n; ++k) {
    if (k == skip) continue;
    const std::size_t k1 = nxt(k, n);
    const bool at_v = (k == i || k1 == i);
    const bool at_w = (j < n) && (k == j || k1 == j);
    if (at_v || at_w) {
      // shares an end point with the cut: only a collinear overlap is a problem, i.e. the
      // other end of the edge lying on the cut
      if (at_v && !at_w) {
        const P& o = (k == i) ? q[k1] : q[k];
        if (CGAL::collinear(v, w, o) && CGAL::collinear_are_ordered_along_line(v, o, w)) return false;
      } else if (at_w && !at_v) {
        const P& o = (k == j) ? q[k1] : q[k];
        if (CGAL::collinear(v, w, o) && CGAL::collinear_are_ordered_along_line(v, o, w)) return false;
      }
      continue;
    }
    if (CGAL::do_intersect(cut, S(q[k], q[k1]))) return false;
  }
  return true;
}

/// Splits q along the diagonal i–j into q[i..j] and q[j..i] (both counter-clockwise).
std::pair<Poly, Poly> split_diagonal(const Poly& q, std::size_t i, std::size_t j) {
  const std::size_t n = q.size();
  Poly a, b;
  for (std::size_t k = i;; k = nxt(k, n)) {
    a.push_back(q[k]);
    if (k == j) break;
  }
  for (std::size_t k = j;; k = nxt(k, n)) {
    b.push_back(q[k]);
    if (k == i) break;
  }
  return {std::move(a), std::move(b)};
}

/// Tries a cut from reflex vertex i to a point s on edge (q[e], q[e+1]) that resolves i.
/// Candidate points: where the bisector of the interior angle meets the nearest edge (rounded),
/// then dyadic points of that edge; each must lie exactly on the edge.
/// Only edges of the input polygon (orig[e]) may take a Steiner point: a point on an earlier cut
/// would leave a T-junction in the piece on the other side of that cut.
std::optional<std::pair<std::size_t, P>> steiner_cut(const Poly& q, const std::vector<char>& orig, std::size_t i) {
  const std::size_t n = q.size();
  const P& v = q[i];
  const P& a = q[prv(i, n)];
  const P& b = q[nxt(i, n)];
  auto unit = [](double x, double y) {
    const double l = std::hypot(x, y);
    return std::make_pair(x / l, y / l);
  };
  const auto ua = unit(a.x() - v.x(), a.y() - v.y());
  const auto ub = unit(b.x() - v.x(), b.y() - v.y());
  double dx = -(ua.first + ub.first), dy = -(ua.second + ub.second);  // interior bisector
  if (std::hypot(dx, dy) < 1e-300) return std::nullopt;
  // nearest edge hit by the bisector ray (approximate: only chooses which edge to try first)
  std::vector<std::pair<double, std::size_t>> hits;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t k1 = nxt(k, n);
    if (k == i || k1 == i) continue;
    const double ex = q[k1].x() - q[k].x(), ey = q[k1].y() - q[k].y();
    const double den = dx * ey - dy * ex;
    if (std::abs(den) < 1e-300) continue;
    const double wx = q[k].x() - v.x(), wy = q[k].y() - v.y();
    const double t = (wx * ey - wy * ex) / den;   // along the ray
    const double u = (wx * dy - wy * dx) / den;   // along the edge
    if (t > 0 && u >= 0 && u <= 1) hits.emplace_back(t, k);
  }
  std::sort(hits.begin(), hits.end());
  for (const auto& [t, k] : hits) {
    if (!orig[k]) break;
    const std::size_t k1 = nxt(k, n);
    const P& e0 = q[k];
    const P& e1 = q[k1];
    std::vector<P> candidates;
    candidates.emplace_back(v.x() + t * dx, v.y() + t * dy);
    for (int level = 1; level <= 6; ++level) {
      const int denom = 1 << level;
      for (int m = 1; m < denom; m += 2) {
        const double f = double(m) / denom;
        candidates.emplace_back(e0.x() + f * (e1.x() - e0.x()), e0.y() + f * (e1.y() - e0.y()));
      }
    }
    // prefer candidates near the bisector hit
    const P hit = candidates.front();
    std::stable_sort(candidates.begin() + 1, candidates.end(), [&](const P& p1, const P& p2) {
      return CGAL::squared_distance(p1, hit) < CGAL::squared_distance(p2, hit);
    });
    for (const P& s : candidates) {
      if (!CGAL::collinear(e0, e1, s) || !CGAL::collinear_are_strictly_ordered_along_line(e0, s, e1))
        continue;
      if (CGAL::collinear(e0, e1, v)) continue;
      if (!resolves(q, i, s)) continue;
      if (!visible(q, i, s, n, k)) continue;
      return std::make_pair(k, s);
    }
    break;  // only the nearest edge hit can be reached by a nearby cut
  }
  return std::nullopt;
}

/// The paper's method: cut from the first reflex vertex along the visible cut of minimal weight.
PolygonDecomposition decompose_paper(const Poly& input) {
  PolygonDecomposition out;
  // work items: a sub-polygon and, per edge k→k+1, whether it is an edge of the input
  std::vector<std::pair<Poly, std::vector<char>>> stack;
  stack.emplace_back(input, std::vector<char>(input.size(), 1));
  while (!stack.empty()) {
    Poly q = std::move(stack.back().first);
    std::vector<char> orig = std::move(stack.back().second);
    stack.pop_back();
    const std::size_t n = q.size();
    std::size_t i = n;
    for (std::size_t k = 0; k < n; ++k)
      if (is_reflex(q, k)) {
        i = k;
        break;
      }
    if (i == n) {
      Ring piece;
      piece.reserve(n);
      for (const P& p : q) piece.push_back(to_eigen(p));
      out.pieces.push_back(std::move(piece));
      continue;
    }
    const P& v = q[i];
    const P& a = q[prv(i, n)];
    const P& b = q[nxt(i, n)];
    // candidate vertices, resolving ones first, each group by increasing weight
    std::vector<std::tuple<int, double, std::size_t>> cand;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i || j == prv(i, n) || j == nxt(i, n)) continue;
      cand.emplace_back(resolves(q, i, q[j]) ? 0 : 2, cut_weight(a, v, b, q[j]), j);
    }
    std::sort(cand.begin(), cand.end());
    std::optional<std::size_t> chosen;
    bool tried_steiner = false;
    for (const auto& candidate : cand) {
      const int group = std::get<0>(candidate);     // the weight (get<1>) only ordered them
      const std::size_t j = std::get<2>(candidate);
      if (group == 2 && !tried_steiner) {
        tried_steiner = true;
        if (auto st = steiner_cut(q, orig, i)) {
          const auto [e, s] = *st;
          Poly pa, pb;  // pa = v .. q[e], s ; pb = s, q[e+1] .. v
          std::vector<char> oa, ob;
          for (std::size_t k = i;; k = nxt(k, n)) {
            pa.push_back(q[k]);
            oa.push_back(orig[k]);  // for k == e: the part q[e]→s of edge e
            if (k == e) break;
          }
          pa.push_back(s);
          oa.push_back(0);  // s→v is the cut
          pb.push_back(s);
          ob.push_back(orig[e]);  // s→q[e+1]
          for (std::size_t k = nxt(e, n);; k = nxt(k, n)) {
            pb.push_back(q[k]);
            ob.push_back(k == i ? 0 : orig[k]);  // v→s is the cut
            if (k == i) break;
          }
          out.decomposing_lines.push_back({to_eigen(v), to_eigen(s)});
          ++out.steiner_points;
          stack.emplace_back(std::move(pb), std::move(ob));
          stack.emplace_back(std::move(pa), std::move(oa));
          chosen = n;  // handled
          break;
        }
      }
      if (visible(q, i, q[j], j, n)) {
        chosen = j;
        break;
      }
    }
    if (!chosen) {
      // cannot happen for a simple polygon (every reflex vertex has a diagonal)
      throw Error("convex decomposition: no visible vertex from reflex vertex (" +
                  std::to_string(v.x()) + ", " + std::to_string(v.y()) +
                  "): the polygon is not simple");
    }
    if (*chosen == n) continue;
    out.decomposing_lines.push_back({to_eigen(v), to_eigen(q[*chosen])});
    const std::size_t j = *chosen;
    auto [pa, pb] = split_diagonal(q, i, j);
    std::vector<char> oa, ob;  // pa = q[i..j] closed by the cut j→i; pb = q[j..i] closed by i→j
    for (std::size_t k = i; k != j; k = nxt(k, n)) oa.push_back(orig[k]);
    oa.push_back(0);
    for (std::size_t k = j; k != i; k = nxt(k, n)) ob.push_back(orig[k]);
    ob.push_back(0);
    stack.emplace_back(std::move(pb), std::move(ob));
    stack.emplace_back(std::move(pa), std::move(oa));
  }
  return out;
}

/// Smallest angle (radians) of triangle abc; for ranking ears only.
double min_angle(const P& a, const P& b, const P& c) {
  auto angle = [](const P& o, const P& u, const P& v) {
    const double ux = u.x() - o.x(), uy = u.y() - o.y(), vx = v.x() - o.x(), vy = v.y() - o.y();
    return std::atan2(std::abs(ux * vy - uy * vx), ux * vx + uy * vy);
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

/// True when vertex i of q is an ear: a left turn whose triangle holds no other vertex of q
/// (closed triangle, exact predicates), so that the diagonal prev→next lies inside q.
bool is_ear(const Poly& q, std::size_t i) {
  const std::size_t n = q.size();
  const P& a = q[prv(i, n)];
  const P& v = q[i];
  const P& b = q[nxt(i, n)];
  if (CGAL::orientation(a, v, b) != CGAL::LEFT_TURN) return false;
  for (std::size_t k = 0; k < n; ++k) {
    if (k == i || k == prv(i, n) || k == nxt(i, n)) continue;
    if (q[k] == a || q[k] == v || q[k] == b) continue;
    if (CGAL::orientation(a, v, q[k]) != CGAL::RIGHT_TURN && CGAL::orientation(v, b, q[k]) != CGAL::RIGHT_TURN &&
        CGAL::orientation(b, a, q[k]) != CGAL::RIGHT_TURN)
      return false;
  }
  return true;
}

/// A triangulation of the polygon by ear clipping, taking at every step the ear whose smallest
/// angle is largest. Its pieces meet along whole diagonals and their adjacency is always a tree
/// (the dual graph of a triangulation of a simple polygon), which is what the construction of φ
/// needs when other decompositions leave T-junctions or cycles.
PolygonDecomposition decompose_triangulation(const Poly& input) {
  PolygonDecomposition out;
  Poly q = input;
  while (q.size() > 3) {
    std::size_t best = q.size();
    double best_angle = -1.0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      if (!is_ear(q, i)) continue;
      const double a = min_angle(q[prv(i, q.size())], q[i], q[nxt(i, q.size())]);
      if (a > best_angle) {
        best_angle = a;
        best = i;
      }
    }
    if (best == q.size())  // cannot happen for a simple polygon (two ears theorem)
      throw Error("convex decomposition: no ear to clip: the polygon is not simple");
    const P& a = q[prv(best, q.size())];
    const P& b = q[nxt(best, q.size())];
    out.pieces.push_back({to_eigen(a), to_eigen(q[best]), to_eigen(b)});
    out.decomposing_lines.push_back({to_eigen(a), to_eigen(b)});
    q.erase(q.begin() + static_cast<std::ptrdiff_t>(best));
  }
  out.pieces.push_back({to_eigen(q[0]), to_eigen(q[1]), to_eigen(q[2])});
  return out;
}

/// CGAL's optimal (Greene) or approximate (Hertel-Mehlhorn) convex partition, or nothing when
/// CGAL returned an invalid piece.
std::optional<PolygonDecomposition> decompose_cgal(const Poly& input, DecompositionMethod method) {
  // Epeck traits: with Epick, optimal_convex_partition_2 returns non-convex pieces on
  // polygons with many collinear vertex triples (orthogonal polygons).
  using EK = CGAL::Exact_predicates_exact_constructions_kernel;
  using Traits = CGAL::Partition_traits_2<EK>;
  using CPoly = Traits::Polygon_2;
  std::vector<EK::Point_2> ein;
  ein.reserve(input.size());
  for (const P& p : input) ein.emplace_back(p.x(), p.y());
  std::list<CPoly> parts;
  Traits traits;
  if (method == DecompositionMethod::optimal)
    CGAL::optimal_convex_partition_2(ein.begin(), ein.end(), std::back_inserter(parts), traits);
  else
    CGAL::approx_convex_partition_2(ein.begin(), ein.end(), std::back_inserter(parts), traits);
  PolygonDecomposition out;
  // boundary edges of the input, to tell cuts from polygon edges
  std::set<std::pair<std::pair<double, double>, std::pair<double, double>>> boundary;
  auto key = [](const P& p) { return std::make_pair(p.x(), p.y()); };
  for (std::size_t k = 0; k < input.size(); ++k)
    boundary.insert({key(input[k]), key(input[nxt(k, input.size())])});
  for (const CPoly& part : parts) {
    Poly q;
    for (auto it = part.vertices_begin(); it != part.vertices_end(); ++it)
      q.emplace_back(CGAL::to_double(it->x()), CGAL::to_double(it->y()));  // input points: exact
    if (CGAL::orientation_2(q.begin(), q.end(), K()) == CGAL::CLOCKWISE) std::reverse(q.begin(), q.end());
    // CGAL 5.5's partitions occasionally return a non-convex or degenerate piece on polygons
    // with many collinear vertex triples (orthogonal polygons); the caller then falls back.
    bool valid = q.size() >= 3;
    for (std::size_t k = 0; k < q.size() && valid; ++k)
      valid = CGAL::orientation(q[prv(k, q.size())], q[k], q[nxt(k, q.size())]) == CGAL::LEFT_TURN;
    if (!valid) return std::nullopt;
    Ring piece;
    for (const P& p : q) piece.push_back(to_eigen(p));
    for (std::size_t k = 0; k < q.size(); ++k) {
      const P& p0 = q[k];
      const P& p1 = q[nxt(k, q.size())];
      if (boundary.count({key(p0), key(p1)})) continue;
      if (CGAL::compare_xy(p0, p1) == CGAL::SMALLER)  // each cut appears in two pieces
        out.decomposing_lines.push_back({to_eigen(p0), to_eigen(p1)});
    }
    out.pieces.push_back(std::move(piece));
  }
  return out;
}

}  // namespace

namespace {
PolygonDecomposition decompose_concave(const Poly& q, DecompositionMethod method) {
  switch (method) {
    case DecompositionMethod::automatic:  // compile_plan chooses per polygon; alone it is the first of kAutoOrder
    case DecompositionMethod::paper: return decompose_paper(q);
    case DecompositionMethod::triangulation: return decompose_triangulation(q);
    case DecompositionMethod::optimal:
    case DecompositionMethod::approx: break;
  }
  if (auto d = decompose_cgal(q, method)) return *d;
  if (method == DecompositionMethod::optimal)
    if (auto d = decompose_cgal(q, DecompositionMethod::approx)) {
      d->fallback = true;
      return *d;
    }
  PolygonDecomposition d = decompose_paper(q);
  d.fallback = true;
  return d;
}
}  // namespace

DecompositionMethod parse_method(const std::string& name) {
  if (name == "paper") return DecompositionMethod::paper;
  if (name == "optimal") return DecompositionMethod::optimal;
  if (name == "approx") return DecompositionMethod::approx;
  if (name == "triangulation") return DecompositionMethod::triangulation;
  if (name == "auto") return DecompositionMethod::automatic;
  throw Error("unknown decomposition method '" + name +
              "' (expected auto, paper, optimal, approx or triangulation)");
}

const char* to_string(DecompositionMethod method) {
  switch (method) {
    case DecompositionMethod::paper: return "paper";
    case DecompositionMethod::optimal: return "optimal";
    case DecompositionMethod::approx: return "approx";
    case DecompositionMethod::triangulation: return "triangulation";
    case DecompositionMethod::automatic: return "auto";
  }
  return "paper";
}

PolygonDecomposition decompose_polygon(const Ring& polygon, DecompositionMethod method) {
  DIFFEOMAP_ASSERT(polygon.size() >= 3, "decompose_polygon needs at least three vertices");
  Poly q;
  q.reserve(polygon.size());
  for (const Point2& p : polygon) q.push_back(to_cgal(p));
  DIFFEOMAP_ASSERT(CGAL::orientation_2(q.begin(), q.end(), K()) == CGAL::COUNTERCLOCKWISE,
                   "decompose_polygon needs a counter-clockwise ring");
  bool convex = true;
  for (std::size_t i = 0; i < q.size() && convex; ++i) convex = !is_reflex(q, i);
  if (convex && method != DecompositionMethod::triangulation) {
    PolygonDecomposition out;
    out.pieces.push_back(polygon);
    out.method = method == DecompositionMethod::automatic ? DecompositionMethod::paper : method;
    return out;
  }
  PolygonDecomposition d = decompose_concave(q, method);
  d.method = method == DecompositionMethod::automatic ? DecompositionMethod::paper : method;
  return d;
}

PieceQuality piece_quality(const Ring& piece) {
  PieceQuality out;
  const std::size_t n = piece.size();
  out.min_angle_deg = 180.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 a = piece[prv(i, n)] - piece[i];
    const Point2 b = piece[nxt(i, n)] - piece[i];
    const double ang = std::atan2(std::abs(cross(a, b)), a.dot(b)) * 180.0 / kPi;
    out.min_angle_deg = std::min(out.min_angle_deg, ang);
  }
  double diam = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) diam = std::max(diam, (piece[i] - piece[j]).norm());
  double width = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 e = piece[nxt(i, n)] - piece[i];
    const double len = e.norm();
    if (len <= 0) continue;
    double far = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const Point2 d = piece[j] - piece[i];
      far = std::max(far, std::abs(e.x() * d.y() - e.y() * d.x()) / len);
    }
    width = std::min(width, far);
  }
  out.aspect_ratio = width > 0 ? diam / width : std::numeric_limits<double>::infinity();
  return out;
}

}  // namespace diffeomap::mapcompiler
