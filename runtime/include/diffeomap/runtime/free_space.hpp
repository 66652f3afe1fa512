#pragma once
/// @file free_space.hpp
/// The free space F = Q \ (obstacles) as polygons, with the distance queries of the safety step.
/// Floating-point, but every decision the runtime takes from it compares a distance with a
/// clearance margin that is many orders of magnitude above the rounding error of the distance
/// (≈ 1e-15·diam), so the decisions are exact in effect ("exact enough").

#include <optional>
#include <vector>

#include "diffeomap/runtime/box_grid.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// The region Q and the obstacle polygons, with point-in-free-space and distance queries.
/// Immutable after construction, so concurrent queries are safe. Lengths in the map's unit.
class FreeSpace {
 public:
  /// An empty free space (contains nothing).
  FreeSpace() = default;
  /// Builds the free space Q \ ∪ obstacles.
  /// @param region    Q, a simple polygon (any orientation), at least 3 vertices
  /// @param obstacles simple polygons inside Q (any orientation)
  FreeSpace(Ring region, std::vector<Ring> obstacles);

  /// The region ring as given.
  const Ring& region() const { return region_; }
  /// The obstacle rings as given.
  const std::vector<Ring>& obstacles() const { return obstacles_; }
  /// Bounding box of Q.
  const Box2& box() const { return box_; }
  /// Area of F (area(Q) − Σ area(obstacles)), unit².
  double area() const { return area_; }

  /// True when p is inside Q and outside every obstacle (boundary points: either answer).
  bool contains(const Point2& p) const;
  /// Distance from p to the boundary of F (region edges and obstacle edges), unit.
  double clearance(const Point2& p) const;
  /// Smallest distance between the segment a→b and the boundary of F, unit (0 if they meet).
  double segment_clearance(const Point2& a, const Point2& b) const;
  /// Smallest distance between segment a→b and the boundary when it is below `threshold`
  /// (found walking from a to b, stopping at the first edge closer than it: faster for yes/no
  /// questions); otherwise some value ≥ threshold (+∞ when no edge is within it).
  double segment_clearance_at_least(const Point2& a, const Point2& b, double threshold) const;
  /// The boundary point nearest to p.
  Point2 nearest_boundary_point(const Point2& p) const;
  /// A unit direction from p into the free side of the nearest boundary: away from the nearest
  /// boundary point (towards it when p is not in F), or (when p lies on the boundary) the mean of the inward normals of F of the
  /// edges through p.
  Vector2 escape_direction(const Point2& p) const;

 private:
  struct Edge {
    Point2 a, b;
    Box2 bbox;
    Vector2 inward;  // unit normal pointing into F
  };
  /// Distance from segment a→b to edge k.
  double edge_distance(std::int32_t k, const Point2& a, const Point2& b) const;
  /// point_in_ring(p, region_), visiting only the region's edges whose y-range can hold p.y.
  bool in_region(const Point2& p) const;

  Ring region_;
  std::vector<Ring> obstacles_;
  std::vector<Edge> edges_;
  BoxGrid edge_index_;      // over the edges' boxes: queries near a point or a segment
  BoxGrid obstacle_index_;  // over the obstacles' boxes: contains()
  // The obstacles' boxes side by side: contains() reads an obstacle's ring only when its box
  // holds the point (a bucket lists every obstacle whose box meets it).
  std::vector<Box2> obstacle_boxes_;
  // Over the region's edges (item i: region_[i] → region_[i + 1]) by their y-range only: a band
  // holds every edge a horizontal line through it can cross.
  BoxGrid region_rows_;
  Box2 box_;
  double area_ = 0.0;
};

/// Distance from point p to segment a→b.
double point_segment_distance(const Point2& p, const Point2& a, const Point2& b);
/// Distance between segments a→b and c→d (0 when they intersect or touch).
double segment_segment_distance(const Point2& a, const Point2& b, const Point2& c, const Point2& d);

}  // namespace diffeomap::runtime
