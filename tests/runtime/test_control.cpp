// Control law, speed saturation (eq. 34), turn limit (eq. 35-37) and the safety step.
#include <catch2/catch.hpp>
#include <cmath>
#include <iomanip>
#include <random>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/control.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;
using Catch::Detail::Approx;

namespace {
Vector2 polar(double r, double deg) { return r * Vector2(std::cos(deg * kPi / 180), std::sin(deg * kPi / 180)); }


// Independent incursion check: does segment a→b enter the interior of the polygon?
// (a) proper crossing of an edge, (b) a dense sample of the segment strictly inside by more than
// 1e-12 (so grazing a vertex or running along an edge, which touches no interior, passes).
bool enters(const Ring& poly, const Point2& a, const Point2& b) {
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& c = poly[i];
    const Point2& d = poly[(i + 1) % n];
    const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
    const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
    if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
      return true;
  }
  for (int k = 0; k <= 2000; ++k) {
    const Point2 x = a + (b - a) * (k / 2000.0);
    if (point_in_ring(x, poly)) {
      double dmin = 1e300;
      for (std::size_t i = 0; i < n; ++i) dmin = std::min(dmin, point_segment_distance(x, poly[i], poly[(i + 1) % n]));
      if (dmin > 1e-12) return true;
    }
  }
  return false;
}

const Ring kSquare{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
const Ring kU{{3, 3}, {7, 3}, {7, 7}, {6, 7}, {6, 4.5}, {4, 4.5}, {4, 7}, {3, 7}};
}  // namespace

TEST_CASE("control law: ṗ = −k·J⁻¹(φ(p) − C̄)", "[runtime][control]") {
  Matrix2 j;
  j << 2, 0, 0, 1;
  const Vector2 u = control_velocity(j, {1, 1}, {0, 0}, 1.0);
  CHECK(u.x() == Approx(-0.5));
  CHECK(u.y() == Approx(-1.0));
  Matrix2 s;
  s << 1, 1, 0, 1;  // shear: J⁻¹ = [[1, −1], [0, 1]]
  const Vector2 v = control_velocity(s, {3, 2}, {1, 1}, 0.5);
  CHECK(v.x() == Approx(-0.5 * (2 - 1)));
  CHECK(v.y() == Approx(-0.5 * 1));
}

TEST_CASE("eq. 34: speed saturation", "[runtime][control]") {
  const Vector2 a = saturate_speed({0.3, 0.4}, 0.1);
  CHECK(a.x() == Approx(0.06));
  CHECK(a.y() == Approx(0.08));
  CHECK(a.norm() == Approx(0.1));
  const Vector2 b = saturate_speed({0.03, 0.04}, 0.1);
  CHECK(b.x() == 0.03);
  CHECK(b.y() == 0.04);
  CHECK(saturate_speed({0, 0}, 0.1).norm() == 0.0);
}

TEST_CASE("eq. 35-37: turn limit rotates the previous input by ±θ_max", "[runtime][control]") {
  const double th = 60.0 * kPi / 180.0;
  const Vector2 prev = polar(0.1, 0);
  // within the limit: unchanged
  const Vector2 a = limit_turn(polar(0.07, 30), prev, 0.0, th);
  CHECK((a - polar(0.07, 30)).norm() < 1e-15);
  // exactly at the limit: unchanged
  CHECK((limit_turn(polar(0.05, 60), prev, 0.0, th) - polar(0.05, 60)).norm() < 1e-12);
  // beyond, to the left: R(+60°)·û_prev at the desired speed 0.05
  const Vector2 b = limit_turn(polar(0.05, 90), prev, 0.0, th);
  CHECK(b.x() == Approx(0.05 * 0.5));
  CHECK(b.y() == Approx(0.05 * std::sin(th)));
  // beyond, to the right: R(−60°)·u_prev
  const Vector2 c = limit_turn(polar(0.1, -120), polar(0.03, 0), 0.0, th);
  CHECK((c - polar(0.1, -60)).norm() < 1e-15);
  // a half turn counts as positive
  CHECK((limit_turn(polar(0.1, 180), prev, 0.0, th) - polar(0.1, 60)).norm() < 1e-15);
  // stopped UAV: the heading (here 90°) with the desired speed plays the previous input
  const Vector2 d = limit_turn(polar(0.08, 0), Vector2(0, 0), kPi / 2, th);
  CHECK((d - polar(0.08, 30)).norm() < 1e-15);
  // zero desired input stays zero
  CHECK(limit_turn(Vector2(0, 0), prev, 0.0, th).norm() == 0.0);
}

TEST_CASE("safety: free steps pass unchanged", "[runtime][safety]") {
  const FreeSpace fs(kSquare, {kU});
  ControlParams cp;
  const SafeMove m = safety_step(fs, {1, 1}, {0.1, 0.0}, {1, 0}, kPi / 3, cp);
  CHECK(m.action == SafetyAction::none);
  CHECK(m.next.x() == 1.1);
}

TEST_CASE("safety: adversarial steps at obstacle corners never enter", "[runtime][safety]") {
  const FreeSpace fs(kSquare, {kU});
  ControlParams cp;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> off(-0.15, 0.15), ang(-kPi, kPi), len(0.0, 0.1);
  int adjusted = 0, total = 0;
  for (const Point2& corner : kU) {
    for (int k = 0; k < 400; ++k) {
      Point2 p = corner + Vector2(off(rng), off(rng));
      if (k % 50 == 0) p = corner;                       // exactly on the vertex
      if (k % 50 == 1) p = corner + Vector2(1e-13, 0);   // numerically on the boundary
      const bool start_free = fs.contains(p) || fs.clearance(p) < 1e-9;
      if (!start_free) continue;
      const Vector2 step = polar(len(rng), ang(rng) * 180 / kPi);
      const Vector2 prev = polar(1.0, ang(rng) * 180 / kPi);
      const SafeMove m = safety_step(fs, p, step, prev, kPi / 3, cp);
      ++total;
      if (m.action != SafetyAction::none) ++adjusted;
      INFO(std::setprecision(17) << "p = " << p.transpose() << " step = " << step.transpose() << " next = " << m.next.transpose() << " action " << int(m.action));
      if (fs.contains(p) || fs.clearance(p) == 0.0) {
        REQUIRE(!enters(kU, p, m.next));  // from F (or exactly on ∂F): never into the obstacle
      } else {
        REQUIRE(fs.contains(m.next));     // a hair inside (placed there): it steps back out
      }
      REQUIRE(point_in_ring(m.next, kSquare));
      if (fs.clearance(p) >= cp.clearance / 2) REQUIRE(fs.clearance(m.next) >= cp.clearance / 2 * 0.999);
      REQUIRE((m.next - p).norm() <= std::max(step.norm(), cp.clearance) + 1e-15);
    }
  }
  CHECK(total > 2000);
  CHECK(adjusted > 100);  // the test really pushes steps into the obstacle
}

TEST_CASE("safety: diagonal cut across a convex corner is shortened or re-aimed",
          "[runtime][safety]") {
  const FreeSpace fs(kSquare, {kU});
  ControlParams cp;
  // Just outside the corner (3, 3), aiming through the obstacle's corner region.
  const Point2 p(2.97, 3.02);
  const Vector2 step(0.07, 0.0);
  const SafeMove m = safety_step(fs, p, step, {1, 0}, kPi / 3, cp);
  CHECK(m.action == SafetyAction::shortened);
  CHECK(!enters(kU, p, m.next));
  CHECK(fs.segment_clearance(p, m.next) >= cp.clearance / 2 * 0.999);
}

TEST_CASE("safety: flying through a 1 m gap and along walls, many steps", "[runtime][safety]") {
  // Two blocks with a 0.001 km gap centred on x = 5.
  const Ring a{{3, 4}, {4.9995, 4}, {4.9995, 6}, {3, 6}};
  const Ring b{{5.0005, 4}, {7, 4}, {7, 6}, {5.0005, 6}};
  const FreeSpace fs(kSquare, {a, b});
  ControlParams cp;
  const double th = kPi / 3;
  for (double x0 : {5.0, 5.0003, 4.9997, 4.7, 5.4}) {
    Point2 p(x0, 3.0);
    Vector2 prev(0, 1);
    const Point2 goal(5.0, 7.0);
    for (int k = 0; k < 300; ++k) {
      Vector2 u = saturate_speed(goal - p, 0.1);
      u = limit_turn(u, prev, std::atan2(prev.y(), prev.x()), th);
      const SafeMove m = safety_step(fs, p, u, prev, th, cp);
      INFO("x0 " << x0 << " step " << k << " p " << p.transpose());
      REQUIRE(!enters(a, p, m.next));
      REQUIRE(!enters(b, p, m.next));
      if ((m.next - p).norm() > 0) prev = m.next - p;
      p = m.next;
    }
    if (std::abs(x0 - 5.0) < 1e-3) CHECK((p - goal).norm() < 0.01);  // made it through the gap
  }
}

TEST_CASE("safety: starting on the boundary escapes outward", "[runtime][safety]") {
  const FreeSpace fs(kSquare, {kU});
  ControlParams cp;
  // On the edge y = 3 of the U, stepping straight into it.
  const SafeMove m = safety_step(fs, {5.0, 3.0}, {0.0, 0.1}, {0, 1}, kPi / 3, cp);
  CHECK(m.action == SafetyAction::escaped);
  CHECK(m.next.y() < 3.0);
  CHECK(fs.contains(m.next));
  // On the reflex corner inside the notch (4, 4.5): escape into the notch.
  const SafeMove r = safety_step(fs, {4.0, 4.5}, {-0.1, -0.1}, {1, 0}, kPi / 3, cp);
  CHECK(r.action == SafetyAction::escaped);
  CHECK(fs.contains(r.next));
  CHECK(r.next.x() > 4.0);
  CHECK(r.next.y() > 4.5);
}
