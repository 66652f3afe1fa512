// The domain tests of a compiled map (F, conv(Q), K), shared by the tabulation, the evaluator and
// `check`: indexes over the obstacles and K, so that each test costs the same whatever their number.
#pragma once

#include <cstdint>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/box_grid.hpp"
#include "diffeomap/runtime/elementary.hpp"

namespace diffeomap::mapcompiler {

/// Domain tests of one map, in the map's frame and unit. Points within `tol` (1e-12·diam of the
/// hull's box) of a ring count as on it.
struct MapDomain {
  const formats::DmapFile* map = nullptr;
  double tol = 0.0;
  Box2 region_box, hull_box;
  runtime::BoxGrid obstacles;        // over the obstacles' boxes
  runtime::BoxGrid collapse_points;  // over K

  explicit MapDomain(const formats::DmapFile& m) : map(&m) {
    region_box = bounding_box(m.region);
    hull_box = bounding_box(m.hull);
    tol = 1e-12 * hull_box.extent().norm();
    obstacles = runtime::ring_index(m.obstacles);
    collapse_points = runtime::point_index(m.collapse_points);
  }
  static bool in_box(const Box2& b, const Point2& p, double t) {
    return p.x() >= b.min.x() - t && p.x() <= b.max.x() + t && p.y() >= b.min.y() - t &&
           p.y() <= b.max.y() + t;
  }
  bool in_ring(const Ring& r, const Box2& b, const Point2& p) const {
    if (!in_box(b, p, tol)) return false;
    return point_in_ring(p, r) || runtime::distance_to_ring(r, p) <= tol;
  }
  bool in_region(const Point2& p) const { return in_ring(map->region, region_box, p); }
  bool in_hull(const Point2& p) const { return in_ring(map->hull, hull_box, p); }
  /// True when p lies inside an obstacle farther than `depth` (unit) from its boundary.
  bool deep_in_obstacle(const Point2& p, double depth) const {
    for (std::int32_t i : obstacles.at(p)) {
      const Ring& o = map->obstacles[static_cast<std::size_t>(i)];
      if (point_in_ring(p, o) && runtime::distance_to_ring(o, p) > depth) return true;
    }
    return false;
  }
  /// Strictly inside an obstacle (its boundary belongs to the closure of F).
  bool in_obstacle(const Point2& p) const { return deep_in_obstacle(p, tol); }
  /// True when p lies within `r` (unit) of an obstacle's boundary.
  bool on_obstacle_boundary(const Point2& p, double r) const {
    bool hit = false;
    obstacles.for_each_in({p - Vector2::Constant(r), p + Vector2::Constant(r)}, [&](std::int32_t k) {
      hit = hit || runtime::distance_to_ring(map->obstacles[static_cast<std::size_t>(k)], p) <= r;
    });
    return hit;
  }
  bool free(const Point2& p) const { return in_region(p) && !in_obstacle(p); }
  /// Within r (unit) of a collapse point.
  bool near_k(const Point2& p, double r) const {
    bool near = false;
    collapse_points.for_each_in({p - Vector2::Constant(r), p + Vector2::Constant(r)}, [&](std::int32_t k) {
      near = near || (p - map->collapse_points[static_cast<std::size_t>(k)]).norm() <= r;
    });
    return near;
  }
};

}  // namespace diffeomap::mapcompiler
