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

/// True when the segment p → e keeps at least `half` (unit) from ∂F.
bool admissible(const FreeSpace& free, const Point2& p, const Point2& e, double half) {
  return free.segment_clearance_at_least(p, e, half) >= half;
}

/// safety_step() at p, d0 < delta/2 from ∂F (unit): a step of length delta along F's inward normal, or blocked.
SafeMove escape(const FreeSpace& free, const Point2& p, double delta, double d0, bool inside) {
  SafeMove r{p, SafetyAction::none};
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

// Longest admissible length along unit direction d (bisection; admissibility is monotone in
// the length because a shorter segment is a subset of a longer one).
double longest_admissible(const FreeSpace& free, const Point2& p, const Vector2& d, double len, double half) {
  if (admissible(free, p, p + len * d, half)) return len;
  double lo = 0.0, hi = len;
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (admissible(free, p, p + mid * d, half)) lo = mid; else hi = mid;
  }
  return lo;
}

/// The unit directions safety_step() tries: `want`, then 2m + 1 over ±max_turn_rad about prev_dir (±π about want).
std::vector<Vector2> reaim_directions(const Vector2& want, const Vector2& prev_dir, double max_turn_rad,
                                      const ControlParams& params) {
  std::vector<Vector2> dirs{want};
  const Vector2 ref = prev_dir.norm() > 0.0 ? Vector2(prev_dir.normalized()) : want;
  const int m = std::max(1, params.reaim_directions / 2);
  const double span = prev_dir.norm() > 0.0 ? max_turn_rad : kPi;
  for (int k = -m; k <= m; ++k) dirs.push_back(rotate(ref, span * k / m));
  return dirs;
}

/// The move along one of `dirs`, cut to its longest admissible length (≤ len, unit), that ends nearest `target`.
SafeMove nearest_shortened(const FreeSpace& free, const Point2& p, const Point2& target,
                           const std::vector<Vector2>& dirs, double len, double half) {
  SafeMove r{p, SafetyAction::none};
  double best = len;  // staying put leaves us `len` from the target
  bool moved = false;
  for (const Vector2& d : dirs) {
    const double l = longest_admissible(free, p, d, len, half);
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
    return escape(free, p, delta, d0, inside);
  }
  if (admissible(free, p, p + step, half)) {
    r.next = p + step;
    return r;
  }
  const Point2 target = p + step;
  const Vector2 want = step / len;
  const std::vector<Vector2> dirs = reaim_directions(want, prev_dir, max_turn_rad, params);
  return nearest_shortened(free, p, target, dirs, len, half);
}

}  // namespace diffeomap::runtime
