#pragma once
/// @file coverage.hpp
/// Voronoi cells in the transformed domain Q̂ and their mass and centroid under the transformed
/// density γ(φ⁻¹(ω))·|det Jφ⁻¹(ω)| (paper eq. 29), by one gather over the resampling table.
/// No obstacle geometry at run time: the only geometry is the Voronoi polygon of the generators,
/// O(k²) for k known neighbours, and a scan-line walk over the density grid rows it covers.

#include <vector>

#include "diffeomap/runtime/span.hpp"
#include "diffeomap/runtime/transform.hpp"

namespace diffeomap::runtime {

/// Mass and centroid of one Voronoi cell in Q̂.
struct CellMoments {
  double mass = 0.0;                ///< ∫_V γ(φ⁻¹(ω))|det Jφ⁻¹(ω)| dω (γ·unit²)
  Point2 centroid{0.0, 0.0};        ///< C̄ in Q̂ (unit); meaningful only when mass > 0
  long nodes = 0;                   ///< density nodes visited
  Point2 peak{0.0, 0.0};            ///< centre of the visited node with the largest γ (first on ties)
  double peak_density = 0.0;        ///< that largest γ (0 when no node has positive density)
  long peak_node = -1;              ///< that node's index in the resampling table (−1: none)
};

/// The Voronoi cell of `self` among `others`, clipped to `box`: a convex CCW polygon (empty when
/// degenerate). A generator coinciding with `self` (within 1e-12·diam) is ignored.
/// @param box    bounding box of Q̂
/// @param self   generator q_i = φ(p_i)
/// @param others generators of the neighbours i knows of
Ring voronoi_cell(const Box2& box, const Point2& self, Span<const Point2> others);

/// Clips a convex CCW polygon by the half-plane {x : n·x ≤ c} (Sutherland–Hodgman).
Ring clip_halfplane(const Ring& poly, const Vector2& n, double c);

/// Area-weighted geometric centroid of a simple polygon (unit); requires non-zero area.
Point2 polygon_centroid(const Ring& poly);

/// Mass and centroid of a convex polygon V ⊂ Q̂: Σ over density nodes ω_n ∈ V (centre inside,
/// scan-line rule: x and y half-open) of γ[source[n]]·weight[n] and the weighted mean of ω_n.
/// @param table   resampling table
/// @param cell    convex CCW polygon in Q̂ (e.g. from voronoi_cell)
/// @param density γ per probability-map cell (eq. 8)
CellMoments gather_moments(const ResamplingTable& table, const Ring& cell, const float* density);

}  // namespace diffeomap::runtime
