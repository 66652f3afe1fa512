#pragma once
/// @file geometry.hpp
/// The simulator's referee geometry: the free space F = Q \ obstacles as plain polygons, the
/// segment check behind the incursion counter, free-point sampling and an obstacle-free path
/// planner (visibility graph over inflated obstacle vertices) for the baselines. Floating point
/// with explicit tolerances: this judges trajectories, it does not build maps (no CGAL).

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "diffeomap/runtime/box_grid.hpp"
#include "diffeomap/scenario/scenario_search.hpp"
#include "diffeomap/types.hpp"
#include "envgen/shapes.hpp"

namespace searchsim {

using diffeomap::Box2;
using diffeomap::Point2;
using diffeomap::Ring;
using diffeomap::Vector2;

/// Signed area of a ring (> 0 when counter-clockwise), unit².
double ring_area(const Ring& ring);

/// Even-odd point-in-polygon test (boundary points may go either way; callers use tolerances).
/// The referee's own, not geometry.hpp's winding test: it must not share code with what it judges.
bool point_in_ring(const Point2& p, const Ring& ring);

// Distance from a point to a segment and between two segments: one implementation, shared with
// the environment generator (envgen/shapes.hpp).
using envgen::point_segment_distance;
using envgen::segment_segment_distance;

/// Distance from p to the boundary of a ring.
double distance_to_ring(const Point2& p, const Ring& ring);

/// The free space: a region polygon minus obstacle polygons, all stored counter-clockwise.
class FreeSpace {
 public:
  FreeSpace() = default;
  /// Builds the free space; rings of either orientation are accepted and made CCW.
  /// @param region outer ring of Q (open ring, ≥ 3 vertices)
  /// @param obstacles obstacle rings (open), inside the region
  FreeSpace(Ring region, std::vector<Ring> obstacles);

  /// Q's outer ring, CCW.
  const Ring& region() const { return region_; }
  /// Obstacle rings, CCW.
  const std::vector<Ring>& obstacles() const { return obstacles_; }
  /// Bounding box of Q.
  const Box2& bbox() const { return bbox_; }
  /// Bounding-box diagonal of Q (unit).
  double diameter() const { return diameter_; }
  /// Length tolerance used by the checks: 1e-9·diameter.
  double eps() const { return eps_; }

  /// True when p is in the closed free space with at least `clearance` to every obstacle and to
  /// the region boundary (clearance 0: boundary points count as free).
  bool contains(const Point2& p, double clearance = 0.0) const;

  /// Distance from p to the nearest obstacle or region boundary (0 when p is not free).
  double clearance(const Point2& p) const;

  /// True when the closed segment [a, b] stays in the closed free space: it may touch an obstacle
  /// boundary or run along it, but no part of it lies strictly inside an obstacle (deeper than
  /// eps()) or strictly outside Q. This is the incursion test.
  bool segment_free(const Point2& a, const Point2& b) const;

  /// segment_free(a, b) and every point of the segment at least `clearance` from every obstacle.
  bool segment_clear(const Point2& a, const Point2& b, double clearance) const;

  /// Area of F (unit²).
  double free_area() const;

 private:
  /// Calls test(obstacle) once for each obstacle whose box comes within `reach` (unit) of the segment
  /// a→b, from a towards b, until a call returns true; returns whether one did.
  template <class Test>
  bool any_obstacle_along(const Point2& a, const Point2& b, double reach, Test&& test) const;

  /// Distance from p to the region's edge `edge` (from vertex edge to the next), unit.
  double distance_to_region_edge(const Point2& p, std::int32_t edge) const;
  /// Distance from p to the region's boundary (distance_to_ring over the edge index), unit.
  double distance_to_region(const Point2& p) const;
  /// distance_to_region(p) when it is at most `limit`, else a value above `limit` (only the
  /// edges whose box comes within `limit` of p are measured), unit.
  double distance_to_region_within(const Point2& p, double limit) const;
  /// Distance from p to the nearest ring, the region's or an obstacle's, unit.
  double distance_to_rings(const Point2& p) const;
  /// Fills clearance_bound_ (kBoundCellsPerSide cells on the box's longer side).
  void build_clearance_raster();
  /// An upper bound of distance_to_rings over p's raster cell (+∞ off the raster), unit: no
  /// point with less room can be free with that clearance, so contains() rejects it at once
  /// (random free points with a clearance are drawn by rejection, mostly rejected in a city).
  double clearance_bound(const Point2& p) const;
  static constexpr int kBoundCellsPerSide = 128;

  Ring region_;
  std::vector<Ring> obstacles_;
  // Candidates only: every answer is decided by the referee's own tests above, and an obstacle
  // the index leaves out lies farther from the query than any test looks.
  diffeomap::runtime::BoxGrid obstacle_index_;
  diffeomap::runtime::BoxGrid region_edge_index_;  // the region's edges, edge i from vertex i
  std::vector<double> clearance_bound_;            // per raster cell, row-major from bbox_.min
  double bound_cell_ = 0.0;                        // the raster's cell side, unit
  int bound_nx_ = 0, bound_ny_ = 0;
  Box2 bbox_;
  double diameter_ = 1.0;
  double eps_ = 1e-9;
};

/// Uniform random point of the free space with the given clearance, by rejection in the bbox.
/// @param rng the run's generator
/// @return a point, or nullopt after 100000 rejections
std::optional<Point2> random_free_point(const FreeSpace& free, std::mt19937_64& rng, double clearance);

// A uniform double in [0, 1) from 53 random bits (identical on every platform): envgen's.
using envgen::uniform01;
// A standard normal draw by Box-Muller on uniform01: the library's (scenario_search.hpp).
using diffeomap::scenario::standard_normal;

class Departure;

/// Shortest obstacle-free polylines on a visibility graph over the obstacles' vertices pushed out
/// by `margin` (and the region's vertices pushed in), as the baselines fly them.
class PathPlanner {
 public:
  /// @param free the free space (kept by reference: it must outlive the planner)
  /// @param margin clearance of the graph's vertices from the obstacles (unit)
  PathPlanner(const FreeSpace& free, double margin);

  /// Waypoints from `from` to `to` (excluding `from`, ending with `to`), every leg obstacle-free.
  /// @return the path, or nullopt when `to` is not reachable (e.g. not free)
  std::optional<std::vector<Point2>> path(const Point2& from, const Point2& to) const;

  /// Graph vertices (for pictures and tests).
  const std::vector<Point2>& nodes() const { return nodes_; }

 private:
  friend class Departure;
  /// Labels the connected components of the graph (component_).
  void label_components();
  bool leg_ok(const Point2& a, const Point2& b, double clear) const;
  const FreeSpace& free_;
  double margin_;
  std::vector<Point2> nodes_;
  std::vector<std::vector<std::pair<int, double>>> adj_;
  std::vector<int> component_;  // per node: its connected component of the graph
  int components_ = 0;          // how many components there are
};

/// Paths from one start to several goals (a baseline trying goals in turn): the legs from the
/// start into the graph are tested once, on the first goal out of plain sight, and the legs into
/// a goal only for the nodes of the components they reach. Each path is PathPlanner::path's.
class Departure {
 public:
  /// @param planner the graph (must outlive this); @param from the start, unit
  Departure(const PathPlanner& planner, const Point2& from);
  /// PathPlanner::path(from, to).
  std::optional<std::vector<Point2>> path_to(const Point2& to);
  /// The start, unit.
  const Point2& from() const { return from_; }

 private:
  /// Tests the legs from the start into the graph (once).
  void depart();
  const PathPlanner& planner_;
  Point2 from_;
  double clearance_;  // the legs' clearance at the start, unit
  bool departed_ = false;
  std::vector<std::pair<int, double>> legs_;  // (node, length) of the admissible legs from the start
  std::vector<std::uint8_t> reached_;         // per component: a leg from the start reaches it
};

}  // namespace searchsim
