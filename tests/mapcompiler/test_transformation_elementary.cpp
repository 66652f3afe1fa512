// Elementary maps (eq. 23-25) and their composition: round trips, analytic Jacobian against
// central differences, det J > 0, identity outside the cell and on its fixed boundary.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <Eigen/SVD>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/elementary.hpp"

using namespace diffeomap;
using formats::MapStep;
using formats::StepKind;

namespace {

Ring rect(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

/// A uniform random point of the box.
Point2 uniform_in(const Box2& b, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  return b.min + Vector2(U(rng) * b.extent().x(), U(rng) * b.extent().y());
}

MapStep point_step() {
  MapStep s;
  s.kind = StepKind::point_collapse;
  s.centre = {5.2, 4.9};
  s.cell = {{1, 1}, {9, 0.5}, {9.5, 8}, {2, 9}, {0.5, 5}};
  s.piece = {{4, 4}, {6.5, 4.2}, {6, 6}, {4.5, 6.2}};
  return s;
}

MapStep point_root_step() {  // the same collapse with the root profile
  MapStep s = point_step();
  s.kind = StepKind::point_collapse_root;
  return s;
}

MapStep back_step() {  // a tooth [6,7]x[4.5,7] collapsing onto y = 4.5 from c below
  MapStep s;
  s.kind = StepKind::edge_back;
  s.centre = {6.5, 4.0};
  s.piece = rect(6, 4.5, 7, 7);
  // wedge from c through (6,4.5) and (7,4.5), beyond y = 4.5, truncated at y = 9.5
  // side lines: x = 6.5 ± (y − 4)
  s.cell = {{6, 4.5}, {7, 4.5}, {12.0, 9.5}, {1.0, 9.5}};
  return s;
}

MapStep concentrated_back_step(double beta) {  // the tooth with the concentrated profile
  MapStep s = back_step();
  s.concentration = beta;
  return s;
}

MapStep front_step() {  // a triangle collapsing onto its base from a point beyond the apex
  MapStep s;
  s.kind = StepKind::edge_front;
  s.piece = {{2, 2}, {4, 2}, {3, 3}};
  // the shared edge is (4,2)-(2,2) seen from c = (3, 5): cell = triangle (c, a, b)
  s.centre = {3.0, 5.0};
  s.cell = {{3.0, 5.0}, {2, 2}, {4, 2}};
  return s;
}

MapStep parallel_step() {  // a trapezoid collapsing along +y onto y = 1 through parallel lines
  MapStep s;
  s.kind = StepKind::edge_parallel;
  s.direction = {0.0, 1.0};
  s.piece = {{2, 1}, {5, 1}, {4.5, 2}, {2.5, 2}};
  s.cell = {{2, 1}, {5, 1}, {5, 6}, {2, 6}};
  return s;
}

struct Case {
  const char* name;
  MapStep step;
  /// How far from the piece (unit) the Jacobian is compared with central differences: the root
  /// profile grows like sqrt(d), whose differences with step 1e-6 are only 1e-6-accurate from
  /// about 1e-3 off the piece.
  double fd_clearance = 1e-4;
  /// |φ(p − 1e-9·n) − φ(p + 1e-9·n)| across a piece edge: the linear maps are Lipschitz there,
  /// the root profile only Hölder-1/2: the outer point maps sqrt(a · q · 1e-9) ≈ 5e-5 from c
  /// (a ≤ 1.6 its distance from c, q = s1/(s1 − h) ≤ 1.7 here), the inner one onto c.
  double extension_jump = 1e-6;
};

std::vector<Case> cases() {
  return {{"point (eq. 23)", point_step()},
          {"point, root profile (eq. 23)", point_root_step(), 1e-2, 2e-4},
          {"front (eq. 24)", front_step()},
          {"back (eq. 24 mirrored)", back_step()},
          {"back, concentrated profile beta = 16", concentrated_back_step(16.0)},
          // Lipschitz next to the piece with constant 1 + δ/(s1 − h) + β·δ/(s1 − s0): about 130
          // on the tooth's top, more on the rays through its sides, whose cell ends closer to
          // the piece: 2e-9 across an edge can map 1e-6 apart
          {"back, concentrated profile beta = 256", concentrated_back_step(256.0), 1e-4, 5e-6},
          {"parallel (eq. 25)", parallel_step()}};
}

// The chain's contract on [0, 10]² around `obstacle`, whose last step collapses onto `centre`:
// over 5000 random points, those outside the obstacle (and 1e-6 off it; more than 3000 of them)
// have det J > 0 and round-trip; over 3000 random points of Q away from K, the preimage lies
// outside the obstacle and maps back.
void check_chain_on_square(const runtime::MapChain& chain, const Ring& obstacle, const Point2& centre,
                           unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 10.0);
  int n = 0;
  for (int t = 0; t < 5000; ++t) {
    const Point2 p(U(rng), U(rng));
    if (point_in_ring(p, obstacle) || runtime::distance_to_ring(obstacle, p) < 1e-6) continue;
    Matrix2 J;
    const Point2 q = chain.phi(p, &J);
    CHECK(J.determinant() > 0.0);
    CHECK((chain.phi_inv(q) - p).norm() < 1e-11);
    ++n;
  }
  CHECK(n > 3000);
  for (int t = 0; t < 3000; ++t) {
    const Point2 q(U(rng), U(rng));
    if ((q - centre).norm() < 1e-6) continue;
    const Point2 p = chain.phi_inv(q);
    CHECK(!point_in_ring(p, obstacle));
    CHECK((chain.phi(p) - q).norm() < 1e-11);
  }
}
}  // namespace

TEST_CASE("elementary maps: round trip on the free part of the cell", "[elementary]") {
  for (const auto& c : cases()) {
    INFO(c.name);
    const runtime::ElementaryMap m(c.step);
    const runtime::ConvexPolygon cell(c.step.cell), piece(c.step.piece);
    std::mt19937 rng(42);
    int tested = 0;
    for (int t = 0; t < 4000; ++t) {
      const Point2 p = uniform_in(cell.box(), rng);
      if (piece.contains(p, 1e-9)) continue;
      const Point2 q = m.forward(p);
      const Point2 back = m.inverse(q);
      CHECK((back - p).norm() < 1e-12);
      if (cell.contains(p)) {
        CHECK(cell.contains(q, 1e-12));
        ++tested;
      } else {
        CHECK((q - p).norm() == 0.0);  // identity outside the cell
      }
    }
    CHECK(tested > 200);
  }
}

TEST_CASE("elementary maps: analytic Jacobian matches central differences, det > 0", "[elementary]") {
  for (const auto& c : cases()) {
    INFO(c.name);
    const runtime::ElementaryMap m(c.step);
    const runtime::ConvexPolygon cell(c.step.cell), piece(c.step.piece);
    std::mt19937 rng(7);
    const double h = 1e-6;
    int compared = 0;
    for (int t = 0; t < 3000; ++t) {
      const Point2 p = uniform_in(cell.box(), rng);
      if (!cell.contains(p, -1e-4) || piece.contains(p, c.fd_clearance)) continue;
      Matrix2 J;
      m.forward(p, &J);
      CHECK(J.determinant() > 0.0);
      const std::uint64_t sig = m.signature(p);
      bool smooth = true;
      Matrix2 fd;
      for (int k = 0; k < 2; ++k) {
        Vector2 e = Vector2::Zero();
        e[k] = h;
        smooth &= m.signature(p + e) == sig && m.signature(p - e) == sig;
        fd.col(k) = (m.forward(p + e) - m.forward(p - e)) / (2 * h);
      }
      if (!smooth) continue;
      ++compared;
      CHECK((fd - J).norm() <= 1e-6 * std::max(1.0, J.norm()));
    }
    CHECK(compared > 100);
  }
}

TEST_CASE("elementary maps: fixed cell boundary except the collapse edge", "[elementary]") {
  for (const auto& c : cases()) {
    INFO(c.name);
    const runtime::ElementaryMap m(c.step);
    const Ring& cell = c.step.cell;
    const runtime::ConvexPolygon piece(c.step.piece);
    for (std::size_t e = 0; e < cell.size(); ++e) {
      const Point2 a = cell[e], b = cell[(e + 1) % cell.size()];
      // the edge the piece collapses onto is shared with the piece: skip it
      if (piece.contains(0.5 * (a + b), 1e-9)) continue;
      for (int k = 1; k < 20; ++k) {
        const Point2 p = a + (k / 20.0) * (b - a);
        CHECK((m.forward(p) - p).norm() < 1e-12);
      }
    }
  }
}

TEST_CASE("elementary maps: continuous extension into the piece", "[elementary]") {
  for (const auto& c : cases()) {
    INFO(c.name);
    const runtime::ElementaryMap m(c.step);
    const Ring& P = c.step.piece;
    // points just outside and just inside each piece edge map close together
    for (std::size_t e = 0; e < P.size(); ++e) {
      const Point2 a = P[e], b = P[(e + 1) % P.size()];
      const Vector2 d = (b - a).normalized();
      const Vector2 nout(d.y(), -d.x());
      for (int k = 1; k < 10; ++k) {
        const Point2 p = a + (k / 10.0) * (b - a);
        const Point2 in = m.forward(p - 1e-9 * nout), out = m.forward(p + 1e-9 * nout);
        CHECK((in - out).norm() < c.extension_jump);
      }
    }
  }
}

TEST_CASE("concentrated profile: the same ends as eq. 24, a displacement that decays like 1/(1 + b t)",
          "[elementary]") {
  // Along each ray the free part moves by (h − s0)·f(t): f = 1 − t for the linear profile,
  // (1 − t)/(1 + b·t) with b = β(s1 − h)/(s1 − s0) for the concentrated one, so its displacement
  // is never larger. On the rays that cross the tooth's top (|x − 6.5| ≤ (y − 4)/6) s0, h and s1
  // lie at y = 4.5, 7 and 9.5, so b = β/2 and t = (y − 7)/2.5: there the concentrated
  // displacement is the linear one over 1 + (β/2)·t exactly (b = β would give 1 + β·t).
  const runtime::ElementaryMap linear(back_step());
  const runtime::ConvexPolygon cell(back_step().cell), piece(back_step().piece);
  for (double beta : {1.0, 16.0, 256.0}) {
    INFO("beta " << beta);
    const runtime::ElementaryMap concentrated(concentrated_back_step(beta));
    std::mt19937 rng(11);
    int top = 0;
    for (int t = 0; t < 4000; ++t) {
      const Point2 p = uniform_in(cell.box(), rng);
      if (!cell.contains(p) || piece.contains(p, 1e-9)) continue;
      const double moved_linear = (linear.forward(p) - p).norm();
      const double moved = (concentrated.forward(p) - p).norm();
      CHECK(moved <= moved_linear * (1.0 + 1e-12) + 1e-15);
      const bool top_ray = std::abs(p.x() - 6.5) <= (p.y() - 4.0) / 6.0 - 1e-9;
      if (top_ray && p.y() > 7.0) {
        ++top;
        const double along = (p.y() - 7.0) / 2.5;
        CHECK(moved == Approx(moved_linear / (1.0 + 0.5 * beta * along)).epsilon(1e-9).margin(1e-14));
      }
    }
    CHECK(top > 50);
  }
}

/// scenario1's U as three pieces: the teeth collapse onto the base, then the base collapses to a
/// point with `base_kind` (point_collapse or point_collapse_root); checked on [0, 10]².
void check_u_chain(StepKind base_kind, unsigned seed) {
  MapStep t1 = back_step();
  MapStep t2 = back_step();
  t2.centre = {3.5, 4.0};
  t2.piece = rect(3, 4.5, 4, 7);
  // keep the two wedges apart: clip both at x = 5
  t1.cell = {{6, 4.5}, {7, 4.5}, {9.5, 7.0}, {9.5, 9.5}, {5.0, 9.5}, {5.0, 5.5}};
  t2.cell = {{3, 4.5}, {4, 4.5}, {5.0, 5.5}, {5.0, 9.5}, {0.5, 9.5}, {0.5, 7.0}};
  MapStep base;
  base.kind = base_kind;
  base.centre = {5, 3.75};
  base.piece = rect(3, 3, 7, 4.5);
  base.cell = rect(0.5, 0.5, 9.5, 9.5);
  const runtime::MapChain chain({t1, t2, base});
  const Ring U_shape = {{3, 3}, {7, 3}, {7, 7}, {6, 7}, {6, 4.5}, {4, 4.5}, {4, 7}, {3, 7}};
  check_chain_on_square(chain, U_shape, base.centre, seed);
}

TEST_CASE("map chain: composition, inverse backwards, chain-rule Jacobian", "[elementary]") {
  check_u_chain(StepKind::point_collapse, 3);
}

TEST_CASE("map chain with a front collapse (eq. 24) then a point collapse", "[elementary]") {
  // a square body with a triangular spike; the spike collapses from p'' = (9.5, 5) onto x = 6
  MapStep spike;
  spike.kind = StepKind::edge_front;
  spike.centre = {9.5, 5.0};
  spike.piece = {{6, 4}, {8, 5}, {6, 6}};
  spike.cell = {{9.5, 5.0}, {6, 6}, {6, 4}};
  MapStep body;
  body.kind = StepKind::point_collapse;
  body.centre = {5, 5};
  body.piece = rect(4, 4, 6, 6);
  body.cell = rect(0.5, 0.5, 9.5, 9.5);
  const runtime::MapChain chain({spike, body});
  const Ring shape = {{4, 4}, {6, 4}, {8, 5}, {6, 6}, {4, 6}};
  check_chain_on_square(chain, shape, body.centre, 5);
}

TEST_CASE("map chain: the U with a root-profile point collapse of its base", "[elementary]") {
  check_u_chain(StepKind::point_collapse_root, 11);
}

TEST_CASE("root profile: about half of eq. 23's cond next to the piece (outside its core), round trip there",
          "[elementary]") {
  // The core radius ε is root_core_fraction of the cell's diagonal (12 here) and q lies about
  // sqrt(d) from c: with the version-2 core (1e-5) the core takes d ≲ 1e-8 and the halving shows
  // from d = 1e-3 on; with today's (1e-3) it takes d ≲ 1e-4, where the profile is eq. 23's again,
  // never steeper, and reaches to about d = 1e-2 (at d = 1e-3 the ratio measured 0.65-0.68).
  const runtime::ElementaryMap linear(point_step());
  const MapStep s = point_step();
  auto cond = [](const Matrix2& J) {
    const Eigen::JacobiSVD<Matrix2> svd(J);
    return svd.singularValues()(0) / svd.singularValues()(1);
  };
  for (const double core : {formats::kLegacyRootCoreFraction, formats::kRootCoreFraction}) {
    MapStep root_step = point_root_step();
    root_step.root_core_fraction = core;
    const runtime::ElementaryMap root(root_step);
    int halved_count = 0;
    for (std::size_t e = 0; e < s.piece.size(); ++e) {
      const Point2 a = s.piece[e], b = s.piece[(e + 1) % s.piece.size()];
      for (double f : {0.3, 0.5, 0.7}) {
        const Point2 edge_point = a + f * (b - a);
        const Vector2 ray = (edge_point - s.centre).normalized();
        for (double d : {1e-9, 1e-7, 1e-5, 1e-3, 3e-2}) {
          INFO("core " << core << ", edge " << e << " at " << f << ", " << d << " beyond it");
          const Point2 p = edge_point + d * ray;
          Matrix2 Jl, Jr;
          linear.forward(p, &Jl);
          const Point2 q = root.forward(p, &Jr);
          CHECK(Jr.determinant() > 0.0);
          const double halved = cond(Jr) / cond(Jl);
          CHECK(halved < 1.0 + 1e-6);  // never steeper than eq. 23, in the core or out of it
          if (d >= 30.0 * core) {  // outside the core's reach: ½ + (a − h)/(2a) of eq. 23's cond
            const double a_p = (p - s.centre).norm(), h_p = (edge_point - s.centre).norm();
            CHECK(halved == Approx(0.5 + (a_p - h_p) / (2.0 * a_p)).margin(0.05));
            ++halved_count;
          }
          // The direction of q − c carries a rounding of eps·|c|/|q − c|, which the inverse scales
          // by |p − c|: that is the round trip's floor (design notes §6 item 2). The root profile
          // keeps q about sqrt(d) from c, eq. 23 only d.
          const double floor = 64.0 * std::numeric_limits<double>::epsilon() * s.centre.norm() *
                               (p - s.centre).norm() / (q - s.centre).norm();
          CHECK((root.inverse(q) - p).norm() < 1e-13 + floor);
        }
      }
    }
    CHECK(halved_count > 0);
  }
}
