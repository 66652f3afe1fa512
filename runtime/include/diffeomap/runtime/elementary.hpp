#pragma once
/// @file elementary.hpp
/// Exact evaluation of the transformation φ : F → Q \ K: the elementary maps of the paper's
/// Proposition 7 (eq. 23-25) with closed-form inverses and analytic Jacobians, and their
/// composition φ = φ_k ∘ … ∘ φ_1. Pure double-precision code (no CGAL): the compiler tabulates
/// with it and the runtime falls back to it in grid cells that straddle a boundary.
///
/// Every elementary map works along rays from a centre c (or along parallel lines): on a ray that
/// meets its convex cell C in the interval [s0, s1], the convex piece H occupies [s0, h1]
/// ("near" kinds: point_collapse with s0 = 0, edge_back, edge_parallel) or [h0, s1] ("far" kind:
/// edge_front), and the free part is stretched linearly over all of [s0, s1] (point_collapse_root:
/// by the root profile g = sqrt(r · g_lin), see formats::StepKind). Outside C the map
/// is the identity, and it fixes ∂C except the edge the piece collapses onto, so maps glue
/// continuously. Inside H the map is extended continuously (H ↦ c, or the projection along the
/// ray onto the shared edge), which is what the tables store at obstacle nodes.
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include <Eigen/LU>  // Matrix2::determinant / inverse for users of the Jacobians
#include <array>
#include <cstdint>
#include <vector>

#include "diffeomap/geometry.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/runtime/box_grid.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// One edge of a convex polygon as a half-plane: inside is {x : normal·x ≤ offset}.
struct HalfPlane {
  Vector2 normal;  ///< outward unit normal
  double offset;   ///< unit
};

/// A convex polygon prepared for ray and containment queries.
class ConvexPolygon {
 public:
  ConvexPolygon() = default;
  /// @param ring convex counter-clockwise ring, ≥ 3 vertices
  explicit ConvexPolygon(const Ring& ring);

  /// Signed distance-like test: max over edges of (n·p − h), negative strictly inside (unit).
  double max_violation(const Point2& p) const;
  /// True when p is inside or within `tol` (unit) of the polygon.
  bool contains(const Point2& p, double tol = 0.0) const { return max_violation(p) <= tol; }
  /// Bounding box of the vertices.
  const Box2& box() const { return box_; }
  /// The ring it was built from.
  const Ring& ring() const { return ring_; }
  /// Outward unit normal of edge i (from vertex i to vertex i+1).
  const Vector2& normal(int i) const { return half_planes_[static_cast<std::size_t>(i)].normal; }
  /// Offset of edge i: the polygon is {x : normal(i)·x ≤ offset(i) for all i}.
  double offset(int i) const { return half_planes_[static_cast<std::size_t>(i)].offset; }
  /// Number of edges.
  int edges() const { return static_cast<int>(half_planes_.size()); }
  /// The edges as half-planes, edge i from vertex i to vertex i+1.
  const std::vector<HalfPlane>& half_planes() const { return half_planes_; }

 private:
  // Evaluation reads the half-planes and the box; normal and offset side by side, and before the
  // ring, keep a map's hot data in few cache lines.
  std::vector<HalfPlane> half_planes_;
  Box2 box_;
  Ring ring_;
};

/// One elementary map φ_i, prepared for evaluation from its file record.
class alignas(64) ElementaryMap {
 public:
  ElementaryMap() = default;
  /// @param step the geometry (cell, piece, centre, kind) as stored in the .dmap file
  explicit ElementaryMap(const formats::MapStep& step);

  /// The record this map was built from.
  const formats::MapStep& step() const { return step_; }
  /// Bounding box of the cell: outside it the map is the identity.
  const Box2& cell_box() const { return cell_.box(); }
  /// The cell (unit).
  const ConvexPolygon& cell() const { return cell_; }

  /// φ_i(x). Identity outside the cell; inside the piece the continuous extension.
  /// @param x point in the plane (unit)
  /// @param jacobian if not null, receives Dφ_i(x) (row-major convention of Matrix2)
  Point2 forward(const Point2& x, Matrix2* jacobian = nullptr) const;

  /// φ_i⁻¹(y) for y in the image φ_i(C \ H) (and the identity outside the cell). On the set the
  /// piece collapsed to (the centre, or the shared edge) it returns the boundary point of the
  /// piece on the same ray.
  Point2 inverse(const Point2& y) const;

  /// True when x lies in the closed cell (with a tolerance of ~1e-12 of the cell size).
  bool in_cell(const Point2& x) const;

  /// An integer that changes wherever φ_i is not smooth at x: inside/outside the cell and piece,
  /// and which edges of the cell and the piece the ray through x hits. Equal signatures at all
  /// points of a finite-difference stencil mean φ_i is smooth on it.
  std::uint64_t signature(const Point2& x) const;

 private:
  struct Ray;  // defined in elementary.cpp
  /// The ray (radial) or line (parallel) through x and its cell and piece intervals; false, with
  /// `out` partly filled, when x lies outside the cell along it, where the map is the identity.
  bool ray(const Point2& x, Ray& out) const;
  /// ray(), first phase: the along direction u, transverse w, base and x's along coordinate a (unit).
  void aim(const Point2& x, Ray& out) const;
  /// ray(), second phase: the cell's interval [s0, s1] along the ray (unit); false when the ray misses the cell.
  bool clip_cell(double snap, Ray& out) const;
  /// ray(), last phase: the piece's end h along the ray (unit; s0 or s1 where the ray misses the piece).
  void clip_piece(double snap, Ray& out) const;

  /// A back collapse with the concentrated profile (formats::MapStep::concentration > 0).
  bool concentrated() const { return kind_ == formats::StepKind::edge_back && step_.concentration > 0.0; }

  /// The half-planes of the cell (the first cell_edges_) and then of the piece.
  const HalfPlane* planes() const {
    return plane_count_ <= kInlinePlanes ? inline_planes_.data() : more_planes_.data();
  }

  // What evaluation reads comes first, from the object's first cache line on (the class is
  // aligned to one): kind, centre or direction, and the half-planes of cell and piece right
  // after them, in the object when they fit. At city scale a point meets maps scattered over
  // memory, and each cache line a map touches costs more than its arithmetic (a city map's cell
  // and piece have 9 half-planes together on average).
  static constexpr int kInlinePlanes = 12;
  formats::StepKind kind_ = formats::StepKind::point_collapse;
  int cell_edges_ = 0;            // planes()[0, cell_edges_) bound the cell, the rest the piece
  int plane_count_ = 0;           // cell and piece half-planes together
  double scale_ = 1.0;            // the cell box's diagonal (unit)
  Point2 axis_{0.0, 0.0};         // radial kinds: the centre; edge_parallel: the unit direction
  std::array<HalfPlane, kInlinePlanes> inline_planes_{};  // plane_count_ <= kInlinePlanes
  std::vector<HalfPlane> more_planes_;                     // plane_count_ > kInlinePlanes
  ConvexPolygon cell_, piece_;
  formats::MapStep step_;
};

/// The composition φ = φ_k ∘ … ∘ φ_1 of elementary maps.
class MapChain {
 public:
  MapChain() = default;
  /// @param steps the elementary maps in application order (steps[0] is applied first)
  explicit MapChain(const std::vector<formats::MapStep>& steps);

  /// Number of elementary maps.
  std::size_t size() const { return maps_.size(); }
  /// Elementary map i (application order).
  const ElementaryMap& operator[](std::size_t i) const { return maps_[i]; }

  /// φ(x), exact. For x inside an obstacle: the continuous extension.
  /// @param jacobian if not null, receives Jφ(x) (chain rule)
  Point2 phi(const Point2& x, Matrix2* jacobian = nullptr) const;

  /// φ⁻¹(y), exact (inverses applied backwards). Meaningful for y in conv(Q) \ K.
  /// @param jacobian if not null, receives Jφ⁻¹(y) = Jφ(φ⁻¹(y))⁻¹
  Point2 phi_inv(const Point2& y, Matrix2* jacobian = nullptr) const;

  /// Combined signature of every map at the point each is applied to (see
  /// ElementaryMap::signature): equal values at the points of a stencil mean φ is smooth there.
  std::uint64_t signature(const Point2& x) const;

 private:
  /// The box outside which map i is the identity: its cell's, widened by the tolerance of the
  /// evaluation's box test.
  static Box2 support(const ElementaryMap& m);
  /// Where a map can move a point, read before the map itself: the cell box and which of its
  /// kOccupancySide² sub-rectangles meet the set where the map is not the identity (bit
  /// kOccupancySide·row + column). At city scale a third of the maps whose box holds a point
  /// do not hold it in their cell; the bit skips them without touching their half-planes.
  /// One cache line each.
  struct alignas(64) Reach {
    Box2 box;                 // the cell box (unit)
    Vector2 inverse_width;    // kOccupancySide / the box's extent, per axis (1/unit)
    std::uint64_t occupied = ~std::uint64_t{0};
  };
  static constexpr int kOccupancySide = 8;
  /// The reach of one map: a sub-rectangle's bit is clear only when one half-plane of the cell
  /// leaves the whole sub-rectangle, widened well beyond the evaluation's tolerances, outside.
  static Reach reach(const ElementaryMap& m);
  /// True when map i can move p: p passes its box test and lies in an occupied sub-rectangle.
  bool may_move(std::size_t i, const Point2& p) const;
  /// Where to resume a walk over `candidates` (the maps whose support can contain the point:
  /// index_.at(p), in application order) after `map` moved the point: the first candidate
  /// after it (forward walk), or one past the last before it (backward walk).
  static const std::int32_t* after(const BoxGrid::Items& candidates, std::size_t map);
  static const std::int32_t* before(const BoxGrid::Items& candidates, std::size_t map);

  std::vector<ElementaryMap> maps_;
  std::vector<Reach> reach_;           // reach(maps_[i]), side by side for the box test
  BoxGrid index_;                      // over the supports: evaluation cost independent of size()
  std::vector<std::uint64_t> fnv_pow_; // signature(): the FNV prime to the power of a skip
};


/// Euclidean distance from p to the boundary of a ring (unit).
double distance_to_ring(const Ring& ring, const Point2& p);

}  // namespace diffeomap::runtime
