#include "diffeomap/runtime/free_space.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"

namespace diffeomap::runtime {

double point_segment_distance(const Point2& p, const Point2& a, const Point2& b) {
  const Vector2 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0.0 ? (p - a).dot(ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

double segment_segment_distance(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return 0.0;  // proper crossing
  return std::min({point_segment_distance(a, c, d), point_segment_distance(b, c, d),
                   point_segment_distance(c, a, b), point_segment_distance(d, a, b)});
}

FreeSpace::FreeSpace(Ring region, std::vector<Ring> obstacles)
    : region_(std::move(region)), obstacles_(std::move(obstacles)) {
  DIFFEOMAP_ASSERT(region_.size() >= 3, "region needs at least three vertices");
  box_ = bounding_box(region_);
  const double region_area = signed_area(region_);
  area_ = std::abs(region_area);
  auto add_ring = [&](const Ring& ring, bool inward_left) {
    const std::size_t n = ring.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Point2& a = ring[i];
      const Point2& b = ring[(i + 1) % n];
      Vector2 t = b - a;
      const double len = t.norm();
      if (!(len > 0.0)) continue;
      t /= len;
      const Vector2 left(-t.y(), t.x());
      edges_.push_back({a, b, bounding_box(a, b), inward_left ? left : Vector2(-left)});
    }
  };
  // Region: F lies inside, i.e. on the left of a CCW ring. Obstacles: F lies outside, i.e. on the
  // right of a CCW ring.
  add_ring(region_, region_area > 0);
  for (const Ring& o : obstacles_) {
    DIFFEOMAP_ASSERT(o.size() >= 3, "obstacle needs at least three vertices");
    const double a = signed_area(o);
    area_ -= std::abs(a);
    add_ring(o, a < 0);
  }
  std::vector<Box2> edge_boxes;
  for (const Edge& e : edges_) edge_boxes.push_back(e.bbox);
  edge_index_ = BoxGrid(edge_boxes, 2.0);
  obstacle_index_ = ring_index(obstacles_);
  obstacle_boxes_.reserve(obstacles_.size());
  for (const Ring& o : obstacles_) obstacle_boxes_.push_back(bounding_box(o));
  // Zero-width boxes at the region's left side: the grid is one column of bands in y (nx = 1),
  // so an edge is stored once per band its y-range meets, not once per bucket of a whole row.
  std::vector<Box2> bands;
  bands.reserve(region_.size());
  for (std::size_t i = 0; i < region_.size(); ++i) {
    const Box2 e = bounding_box(region_[i], region_[(i + 1) % region_.size()]);
    bands.push_back({{box_.min.x(), e.min.y()}, {box_.min.x(), e.max.y()}});
  }
  region_rows_ = BoxGrid(bands);
}

// The winding number is a sum over edges, and only edges whose y-range holds p.y add to it: the
// bucket's edges give the same sum as the whole ring, exactly.
bool FreeSpace::in_region(const Point2& p) const {
  int winding = 0;
  const std::size_t n = region_.size();
  // contains() has checked that p lies in the region's box; the bands are queried at their x.
  for (std::int32_t k : region_rows_.at(Point2(box_.min.x(), p.y()))) {
    const std::size_t i = static_cast<std::size_t>(k);
    winding += winding_step(p, region_[i], region_[(i + 1) % n]);
  }
  return winding != 0;
}

bool FreeSpace::contains(const Point2& p) const {
  if (region_.empty() || !box_.contains(p)) return false;
  if (!in_region(p)) return false;
  for (std::int32_t k : obstacle_index_.at(p)) {
    const std::size_t i = static_cast<std::size_t>(k);
    if (obstacle_boxes_[i].contains(p) && point_in_ring(p, obstacles_[i])) return false;
  }
  return true;
}

double FreeSpace::edge_distance(std::int32_t k, const Point2& a, const Point2& b) const {
  const Edge& e = edges_[static_cast<std::size_t>(k)];
  return segment_segment_distance(a, b, e.a, e.b);
}

double FreeSpace::clearance(const Point2& p) const {
  return edge_index_.nearest(Box2{p, p}, [&](std::int32_t k) {
    const Edge& e = edges_[static_cast<std::size_t>(k)];
    return point_segment_distance(p, e.a, e.b);
  });
}

double FreeSpace::segment_clearance(const Point2& a, const Point2& b) const {
  return edge_index_.nearest(bounding_box(a, b), [&](std::int32_t k) { return edge_distance(k, a, b); });
}

double FreeSpace::segment_clearance_at_least(const Point2& a, const Point2& b,
                                             double threshold) const {
  // Walk from a to b in pieces about one bucket long, so that a long segment that is blocked
  // near a costs a few buckets, not the buckets of its whole bounding box.
  double best = std::numeric_limits<double>::infinity();
  const Vector2 d = b - a;
  const double length = d.norm();
  const double step = std::max(edge_index_.bucket_size(), 1e-300);
  const int pieces = std::max(1, static_cast<int>(std::min(1e6, std::ceil(length / step))));
  const Vector2 reach = Vector2::Constant(std::max(threshold, 0.0));
  for (int k = 0; k < pieces && !(best < threshold); ++k) {
    const Point2 p = a + (static_cast<double>(k) / pieces) * d;
    const Point2 q = k + 1 == pieces ? b : Point2(a + (static_cast<double>(k + 1) / pieces) * d);
    const Box2 near{p.cwiseMin(q) - reach, p.cwiseMax(q) + reach};
    edge_index_.for_each_in(near, [&](std::int32_t e) {
      // The box test has a hair of slack: hypot can round one ulp above the edge's distance.
      if (best < threshold ||
          box_distance(bounding_box(a, b), edges_[static_cast<std::size_t>(e)].bbox) > threshold * (1 + 1e-12)) return;
      best = std::min(best, edge_distance(e, a, b));
    });
  }
  return best;
}

Point2 FreeSpace::nearest_boundary_point(const Point2& p) const {
  // The nearest edge, ties to the lowest index (as a scan in order would find it).
  double best = std::numeric_limits<double>::infinity();
  std::int32_t best_edge = -1;
  Point2 q = p;
  edge_index_.nearest(Box2{p, p}, [&](std::int32_t k) {
    const Edge& e = edges_[static_cast<std::size_t>(k)];
    const Vector2 ab = e.b - e.a;
    const double t = std::clamp((p - e.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    const Point2 c = e.a + t * ab;
    const double dist = (p - c).norm();
    if (dist < best || (dist == best && k < best_edge)) {
      best = dist;
      best_edge = k;
      q = c;
    }
    return dist;
  });
  return q;
}

Vector2 FreeSpace::escape_direction(const Point2& p) const {
  const double d = clearance(p);
  const double tiny = 1e-12 * std::max(1.0, box_.extent().norm());
  if (d > tiny) {
    const Vector2 away = (p - nearest_boundary_point(p)).normalized();
    return contains(p) ? away : Vector2(-away);
  }
  // The edges through p, summed in index order (a bucket may list an edge twice).
  std::vector<std::int32_t> through;
  edge_index_.for_each_in({p - Vector2::Constant(tiny), p + Vector2::Constant(tiny)}, [&](std::int32_t k) {
    const Edge& e = edges_[static_cast<std::size_t>(k)];
    if (point_segment_distance(p, e.a, e.b) <= tiny) through.push_back(k);
  });
  std::sort(through.begin(), through.end());
  through.erase(std::unique(through.begin(), through.end()), through.end());
  Vector2 sum(0.0, 0.0);
  for (std::int32_t k : through) sum += edges_[static_cast<std::size_t>(k)].inward;
  if (sum.norm() < 1e-12) return Vector2(0.0, 0.0);
  return sum.normalized();
}

}  // namespace diffeomap::runtime
