#pragma once
/// @file geometry.hpp
/// Floating-point geometry basics shared by every module: π, the 2-D cross product, the shoelace
/// area, a ring's bounding box, the distance between boxes, the winding-number point-in-ring test and bilinear weights. Each
/// is defined here once (as Clipper2's clipper.core.h does), so that every module rounds the same
/// way. Exact geometric decisions stay with CGAL inside mapcompiler; searchsim's referee keeps its
/// own copy on purpose (it must not share code with what it judges).

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "diffeomap/types.hpp"

namespace diffeomap {

/// π, to double precision.
inline constexpr double kPi = 3.14159265358979323846;

/// z-component of the cross product a × b (twice the signed area of the triangle 0, a, b);
/// positive when b lies counter-clockwise of a. Units: length².
inline double cross(const Vector2& a, const Vector2& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Signed area of a ring by the shoelace formula, positive when counter-clockwise. Units:
/// length² of the ring's frame. Zero for rings with fewer than three vertices.
inline double signed_area(const Ring& ring) {
  double twice_area = 0.0;
  const std::size_t n = ring.size();
  for (std::size_t i = 0; i < n; ++i) twice_area += cross(ring[i], ring[(i + 1) % n]);
  return 0.5 * twice_area;
}

/// Smallest axis-aligned box holding every vertex of the ring, in the ring's frame.
/// @pre !ring.empty()
inline Box2 bounding_box(const Ring& ring) {
  Box2 box{ring.front(), ring.front()};
  for (const Point2& p : ring) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

/// Smallest axis-aligned box holding the two points.
inline Box2 bounding_box(const Point2& a, const Point2& b) { return {a.cwiseMin(b), a.cwiseMax(b)}; }

/// The box grown by `margin` on every side (margin in the box's length unit).
inline Box2 inflated(const Box2& box, double margin) {
  const Vector2 m = Vector2::Constant(margin);
  return {box.min - m, box.max + m};
}

/// Euclidean distance between two axis-aligned boxes of one frame; 0 when they overlap or touch.
/// Units: length of the frame.
inline double box_distance(const Box2& p, const Box2& q) {
  const double dx = std::max({0.0, p.min.x() - q.max.x(), q.min.x() - p.max.x()});
  const double dy = std::max({0.0, p.min.y() - q.max.y(), q.min.y() - p.max.y()});
  return std::hypot(dx, dy);
}

/// Edge a→b's contribution to the winding number of a ring around p: +1 for an upward edge with
/// p on its left, −1 for a downward edge with p on its right, else 0 (half-open in y, so a vertex
/// is counted once).
inline int winding_step(const Point2& p, const Point2& a, const Point2& b) {
  if (a.y() <= p.y()) return b.y() > p.y() && cross(b - a, p - a) > 0 ? 1 : 0;
  return b.y() <= p.y() && cross(b - a, p - a) < 0 ? -1 : 0;
}

/// True when p lies inside the ring by the nonzero winding rule (either orientation). Points on
/// the boundary may fall either way; callers that care decide with CGAL or a tolerance.
inline bool point_in_ring(const Point2& p, const Ring& ring) {
  int winding = 0;
  const std::size_t n = ring.size();
  for (std::size_t i = 0; i < n; ++i) winding += winding_step(p, ring[i], ring[(i + 1) % n]);
  return winding != 0;
}

/// A point inside a simple ring (for messages and bookkeeping, not for geometric decisions):
/// the middle of the first inside stretch of the horizontal line through the middle of its
/// bounding box; the first vertex when that line finds no stretch (a degenerate ring).
inline Point2 point_inside(const Ring& ring) {
  const Box2 box = bounding_box(ring);
  const double y = 0.5 * (box.min.y() + box.max.y());
  double x0 = 0.0, x1 = 0.0;
  int found = 0;
  std::vector<double> xs;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Point2 &a = ring[i], &b = ring[(i + 1) % ring.size()];
    if ((a.y() <= y) != (b.y() <= y)) xs.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
  }
  std::sort(xs.begin(), xs.end());
  if (xs.size() >= 2) {
    x0 = xs[0];
    x1 = xs[1];
    found = 2;
  }
  return found == 2 ? Point2(0.5 * (x0 + x1), y) : ring.front();
}

/// Bilinear interpolation on a unit square: v00 at (0,0), v10 at (1,0), v01 at (0,1), v11 at
/// (1,1), evaluated at fractions (a along x, b along y) in [0, 1]. Works for scalars and Eigen
/// vectors alike; the expression order is fixed so that every table lookup rounds the same way.
template <typename Value>
inline Value bilinear(const Value& v00, const Value& v10, const Value& v01, const Value& v11,
                      double a, double b) {
  return (1 - b) * ((1 - a) * v00 + a * v10) + b * ((1 - a) * v01 + a * v11);
}

}  // namespace diffeomap
