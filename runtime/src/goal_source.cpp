// The goal-source interface's one helper (see goal_source.hpp).
#include "diffeomap/runtime/goal_source.hpp"

#include "diffeomap/runtime/transform.hpp"

namespace diffeomap::runtime {

std::optional<Goal> steer_to(const Transform& transform, const Point2& p) {
  const std::optional<Point2> q = transform.phi(p);
  if (!q) return std::nullopt;
  Goal g;
  g.q = *q;
  g.p = p;
  return g;
}

}  // namespace diffeomap::runtime
