#pragma once
/// @file roadmap.hpp
/// A visibility roadmap of the free space: shortest admissible polylines between free points,
/// for a UAV whose goal is hidden behind an obstacle (SwarmParams::route). Lengths in the map's
/// unit.
///
/// Why the search needs it: Q̂ = conv(Q) \ K is convex only up to the collapse set K (points and
/// segments the obstacles were collapsed onto). A straight line in Q̂ from φ(p) to a goal on the
/// far side of an obstacle meets K, and its preimage runs into the obstacle wall, where the
/// safety step holds the UAV (measured: most failed searchsim runs end with a UAV pressed against
/// a wall). Steering onto the first visible vertex of the shortest path instead keeps it moving.

#include <cstdint>
#include <vector>

#include "diffeomap/runtime/free_space.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// Nodes near the boundary vertices of F and the admissible legs between them. Immutable after
/// construction (concurrent queries are safe); holds a pointer to the FreeSpace, which must
/// outlive it.
class Roadmap {
 public:
  /// An empty roadmap (no free space; every query finds no path).
  Roadmap() = default;
  /// Builds the nodes (every vertex of the region and of the obstacles pushed `margin` into F
  /// along its bisector, kept when it lies in F at least `margin`/2 from ∂F) and the legs between
  /// mutually visible nodes. O(V²) segment tests once; a raster of cells wholly outside F
  /// rejects most hidden pairs after a few samples, and the exact test (an index over ∂F's edges)
  /// decides the others.
  /// @param free      the free space (must outlive the roadmap)
  /// @param margin    how far the nodes sit off the boundary, unit; > clearance
  /// @param clearance a leg is admissible when it keeps clearance/2 from ∂F (as in safety_step)
  Roadmap(const FreeSpace& free, double margin, double clearance);

  /// True when the segment a→b keeps at least clearance/2 from ∂F.
  bool visible(const Point2& a, const Point2& b) const;

  /// The shortest admissible polyline from a to b, a first and b last ({a, b} when b is
  /// visible from a); empty when there is none (or a, b are not in F). An A* search whose legs
  /// from a and into b are tested only when it reaches them: about 2·V_e segment tests, V_e the
  /// nodes inside the ellipse |a n| + |n b| ≤ the path's length, plus O(V log V + E) steps.
  std::vector<Point2> path(const Point2& a, const Point2& b) const;

  /// The lengths of path(from[i], to[j]) for every pair, from one search per point of `from`
  /// (to all of its hidden targets at once) instead of one per pair: entry [i][j], unit; +∞
  /// where path() finds none (no route, or a point not in F). Each search stops at its farthest
  /// target and tests the legs from and to its ends lazily, as path() does; the lengths equal
  /// path()'s up to rounding.
  std::vector<std::vector<double>> path_lengths(const std::vector<Point2>& from,
                                                const std::vector<Point2>& to) const;

  /// Where to steer from a towards b: b itself when it is visible, else the last vertex of
  /// path(a, b) that is visible from a (the path pulled taut); b when there is no path.
  Point2 waypoint(const Point2& a, const Point2& b) const;

  /// The nodes, unit.
  const std::vector<Point2>& nodes() const { return nodes_; }

 private:
  /// Fills the raster of cells wholly outside F (cells of about margin / 4).
  void build_raster(const FreeSpace& free, double margin);
  /// True when a sample of a→b falls in a raster cell wholly outside F (then a→b leaves F and is
  /// not admissible); false says nothing.
  bool surely_blocked(const Point2& a, const Point2& b) const;
  /// surely_blocked() tries every kCoarseStride-th sample (two per kCoarseStride / 2 raster
  /// cells) before the others.
  static constexpr int kCoarseStride = 8;

  /// What search() finds: per target, the length and the last node before it (-1 where none
  /// is reached); per node, the node it is reached from (-1 from the start or not reached).
  struct Search {
    std::vector<double> length;  // unit; +∞ where unreachable
    std::vector<int> last_node;
    std::vector<int> parent;
  };
  /// The shortest routes from a through the nodes to every target (the straight legs a →
  /// target are not considered: the callers test them first), testing the legs from a and into
  /// the targets lazily. a must be in F.
  Search search(const Point2& a, const std::vector<Point2>& targets) const;

  const FreeSpace* free_ = nullptr;
  double half_ = 0.0;
  // Raster over F's box: 1 where the closed cell lies wholly outside F (its centre is outside F
  // and farther from ∂F than the cell's half diagonal). Empty for small roadmaps.
  std::vector<std::uint8_t> outside_;
  Point2 raster_origin_{0.0, 0.0};
  double raster_cell_ = 0.0;
  int raster_nx_ = 0, raster_ny_ = 0;
  std::vector<Point2> nodes_;
  std::vector<std::vector<std::pair<int, double>>> legs_;  // per node: (other node, length)
};

}  // namespace diffeomap::runtime
