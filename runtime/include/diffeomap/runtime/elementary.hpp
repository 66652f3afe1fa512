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
/// edge_front), and the free part is stretched linearly over all of [s0, s1]. Outside C the map
/// is the identity, and it fixes ∂C except the edge the piece collapses onto, so maps glue
/// continuously. Inside H the map is extended continuously (H ↦ c, or the projection along the
/// ray onto the shared edge), which is what the tables store at obstacle nodes.

#include <Eigen/LU>  // Matrix2::determinant / inverse for users of the Jacobians
#include <cstdint>
#include <vector>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/runtime/box_grid.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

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
  const Vector2& normal(int i) const { return normals_[static_cast<std::size_t>(i)]; }
  /// Offset of edge i: the polygon is {x : normal(i)·x ≤ offset(i) for all i}.
  double offset(int i) const { return offsets_[static_cast<std::size_t>(i)]; }
  /// Number of edges.
  int edges() const { return static_cast<int>(normals_.size()); }

 private:
  Ring ring_;
  std::vector<Vector2> normals_;
  std::vector<double> offsets_;
  Box2 box_;
};

/// One elementary map φ_i, prepared for evaluation from its file record.
class ElementaryMap {
 public:
  ElementaryMap() = default;
  /// @param step the geometry (cell, piece, centre, kind) as stored in the .dmap file
  explicit ElementaryMap(const formats::MapStep& step);

  /// The record this map was built from.
  const formats::MapStep& step() const { return step_; }
  /// Bounding box of the cell: outside it the map is the identity.
  const Box2& cell_box() const { return cell_.box(); }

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
  bool ray(const Point2& x, Ray& out) const;
  formats::MapStep step_;
  ConvexPolygon cell_, piece_;
  double scale_ = 1.0;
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
  /// The first map after `after` (or the first, with after = npos) whose support can contain p;
  /// size() when there is none.
  std::size_t next_map(const Point2& p, std::size_t after) const;
  /// The last map before `before` whose support can contain p; npos when there is none.
  std::size_t previous_map(const Point2& p, std::size_t before) const;

  std::vector<ElementaryMap> maps_;
  BoxGrid index_;                      // over the supports: evaluation cost independent of size()
  std::vector<std::uint64_t> fnv_pow_; // signature(): the FNV prime to the power of a skip
};

/// Even-odd point-in-polygon test of a simple ring (double precision; boundary points may go
/// either way). For the runtime's domain and safety checks, never for compiler decisions.
bool point_in_ring(const Ring& ring, const Point2& p);

/// Euclidean distance from p to the boundary of a ring (unit).
double distance_to_ring(const Ring& ring, const Point2& p);

}  // namespace diffeomap::runtime
