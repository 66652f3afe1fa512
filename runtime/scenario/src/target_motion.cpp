// The true targets' motion (see target_motion.hpp).
#include "diffeomap/scenario/target_motion.hpp"

#include <cmath>

#include "diffeomap/scenario/scenario_search.hpp"

namespace diffeomap::scenario {

namespace {
/// Halvings of the step to find where it meets the wall (2⁻³⁰ of the step).
constexpr int kReflectionBisections = 30;

bool stays_free(const runtime::FreeSpace& free, const Point2& p, const Point2& q) {
  return free.contains(q) && free.segment_clearance(p, q) > 0.0;
}
}  // namespace

Point2 reflected_step(const runtime::FreeSpace& free, const Point2& p, const Vector2& d) {
  if (d.squaredNorm() == 0.0 || stays_free(free, p, p + d)) return p + d;
  // Where the step meets the wall (bisection on the free part of the segment), the wall's normal
  // there, and the rest of the step mirrored about the wall.
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < kReflectionBisections; ++i) {
    const double mid = 0.5 * (lo + hi);
    (stays_free(free, p, p + mid * d) ? lo : hi) = mid;
  }
  const Point2 hit = p + lo * d;
  const Vector2 n = free.escape_direction(hit);
  const Vector2 rest = (1.0 - lo) * (d - 2.0 * d.dot(n) * n);
  // Both legs and the chord (what a referee checks the step by) stay in F.
  if (rest.allFinite() && stays_free(free, hit, hit + rest) && stays_free(free, p, hit + rest)) return hit + rest;
  for (const Vector2& r : {Vector2(-d.x(), d.y()), Vector2(d.x(), -d.y()), Vector2(-d)})
    if (stays_free(free, p, p + r)) return p + r;
  return p;
}

void move_targets(const formats::TargetMotion& motion, const runtime::FreeSpace& free, double dt_s,
                  std::vector<Point2>& targets, std::mt19937_64& rng) {
  const double spread = std::sqrt(2.0 * motion.diffusion * dt_s);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    Vector2 d = motion.drift_of(k) * dt_s;
    if (spread > 0.0) {
      const double x = standard_normal(rng), y = standard_normal(rng);
      d += spread * Vector2(x, y);
    }
    targets[k] = reflected_step(free, targets[k], d);
  }
}

std::vector<std::vector<Point2>> target_paths(const formats::TargetMotion& motion, const runtime::FreeSpace& free,
                                              double dt_s, int steps, std::vector<Point2> start,
                                              std::mt19937_64 rng) {
  std::vector<std::vector<Point2>> paths;
  paths.reserve(static_cast<std::size_t>(std::max(0, steps)) + 1);
  paths.push_back(start);
  for (int k = 0; k < steps; ++k) {
    move_targets(motion, free, dt_s, start, rng);
    paths.push_back(start);
  }
  return paths;
}

}  // namespace diffeomap::scenario
