#include "diffeomap/runtime/control.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "diffeomap/geometry.hpp"

namespace diffeomap::runtime {

Vector2 rotate(const Vector2& v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

namespace {
double signed_angle(const Vector2& from, const Vector2& to) {
  return std::atan2(cross(from, to), from.dot(to));
}
}  // namespace

Vector2 control_velocity(const Matrix2& jacobian, const Point2& q, const Point2& goal, double gain) {
  // Closed-form 2×2 solve J·x = (q − C̄); a singular J gives non-finite values (caller checks).
  const double a = jacobian(0, 0), b = jacobian(0, 1), c = jacobian(1, 0), d = jacobian(1, 1);
  const Vector2 e = q - goal;
  const double det = a * d - b * c;
  return (-gain / det) * Vector2(d * e.x() - b * e.y(), -c * e.x() + a * e.y());
}

Vector2 saturate_speed(const Vector2& u, double v_max) {
  const double n = u.norm();
  if (n <= v_max) return u;
  return u * (v_max / n);
}

Vector2 limit_turn(const Vector2& u, const Vector2& u_prev, double heading_rad, double max_turn_rad) {
  const double un = u.norm();
  if (un == 0.0) return u;
  Vector2 ref = u_prev;
  if (ref.norm() == 0.0) ref = un * Vector2(std::cos(heading_rad), std::sin(heading_rad));
  const double psi = signed_angle(ref, u);
  if (std::abs(psi) <= max_turn_rad) return u;
  return rotate(ref.normalized() * un, psi < 0 && psi > -kPi ? -max_turn_rad : max_turn_rad);
}

SafeMove safety_step(const FreeSpace& free, const Point2& p, const Vector2& step,
                     const Vector2& prev_dir, double max_turn_rad, const ControlParams& params) {
  const double delta = params.clearance;
  const double half = 0.5 * delta;
  const double len = step.norm();
  SafeMove r{p, SafetyAction::none};
  if (len == 0.0) return r;
  const double d0 = free.clearance(p);
  const bool inside = free.contains(p);
  if (!inside && d0 >= half) {  // deep inside an obstacle or outside Q: nothing sensible to do
    r.action = SafetyAction::blocked;
    return r;
  }
  if (d0 < half) {
    // Placed too close to (or on) the boundary: step out along the inward normal of F.
    const Vector2 n = free.escape_direction(p);
    const double l = delta;
    const Point2 e = p + l * n;
    const Point2 mid = p + 0.5 * l * n;
    if (n.norm() > 0.0 && free.contains(e) && (!inside || (free.contains(mid) && free.clearance(e) > d0))) {
      r.next = e;
      r.action = SafetyAction::escaped;
    } else {
      r.action = SafetyAction::blocked;
    }
    return r;
  }
  auto admissible = [&](const Point2& e) {
    return free.segment_clearance_at_least(p, e, half) >= half;
  };
  if (admissible(p + step)) {
    r.next = p + step;
    return r;
  }
  // Longest admissible length along unit direction d (bisection; admissibility is monotone in
  // the length because a shorter segment is a subset of a longer one).
  auto longest = [&](const Vector2& d) {
    if (admissible(p + len * d)) return len;
    double lo = 0.0, hi = len;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (admissible(p + mid * d)) lo = mid; else hi = mid;
    }
    return lo;
  };
  const Point2 target = p + step;
  const Vector2 want = step / len;
  std::vector<Vector2> dirs{want};
  const Vector2 ref = prev_dir.norm() > 0.0 ? Vector2(prev_dir.normalized()) : want;
  const int m = std::max(1, params.reaim_directions / 2);
  const double span = prev_dir.norm() > 0.0 ? max_turn_rad : kPi;
  for (int k = -m; k <= m; ++k) dirs.push_back(rotate(ref, span * k / m));
  double best = len;  // staying put leaves us `len` from the target
  bool moved = false;
  for (const Vector2& d : dirs) {
    const double l = longest(d);
    if (l <= 0.0) continue;
    const Point2 e = p + l * d;
    const double miss = (target - e).norm();
    if (miss < best) {
      best = miss;
      r.next = e;
      moved = true;
    }
  }
  r.action = !moved ? SafetyAction::blocked : SafetyAction::shortened;
  return r;
}

}  // namespace diffeomap::runtime
