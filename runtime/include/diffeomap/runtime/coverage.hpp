#pragma once
/// @file coverage.hpp
/// Voronoi cells in the transformed domain Q̂ and their mass and centroid under the transformed
/// density γ(φ⁻¹(ω))·|det Jφ⁻¹(ω)| (paper eq. 29), by one gather over a table: the probability
/// cells pushed forward by φ (PushforwardTable, the default) or the density nodes pulled back by
/// φ⁻¹ (ResamplingTable).
/// No obstacle geometry at run time: the only geometry is the Voronoi polygon of the generators,
/// O(k²) for k known neighbours, and a scan-line walk over the density grid rows it covers.

#include <cstdint>
#include <vector>

#include "diffeomap/runtime/span.hpp"
#include "diffeomap/runtime/transform.hpp"

namespace diffeomap::runtime {

/// Mass and centroid of one Voronoi cell in Q̂.
struct CellMoments {
  double mass = 0.0;                ///< ∫_V γ(φ⁻¹(ω))|det Jφ⁻¹(ω)| dω (γ·unit²)
  Point2 centroid{0.0, 0.0};        ///< C̄ in Q̂ (unit); meaningful only when mass > 0
  long nodes = 0;                   ///< density nodes visited
  Point2 peak{0.0, 0.0};            ///< the sample with the largest γ (first on ties) in Q̂: a node's
                                    ///< centre (ResamplingTable) or an entry's image φ(o_c)
                                    ///< (PushforwardTable)
  double peak_density = 0.0;        ///< that largest γ (0 when no node has positive density)
  long peak_node = -1;              ///< that sample's index in the table (−1: none): the density
                                    ///< node (ResamplingTable) or the entry (PushforwardTable)
  std::int32_t peak_cell = -1;      ///< the probability-map cell of that sample (−1: none)
};

/// The probability-map cells pushed forward into Q̂: every free cell c is one sample at φ(o_c)
/// (o_c its centre) with weight ΔA_P, bucketed by the density node that contains φ(o_c). By the
/// change of variables ω = φ(p), ∫_V γ(φ⁻¹(ω))|det Jφ⁻¹(ω)| dω = ∫_{φ⁻¹(V)} γ(p) dp
/// ≈ Σ_{c: φ(o_c) ∈ V} γ_c·ΔA_P: each cell is counted exactly once, however φ squeezes it. The
/// pull-back table (ResamplingTable) instead samples Q̂ at node centres, and misses the cells
/// that fall between the preimages of the nodes where φ compresses F (next to collapsed
/// obstacles; docs/performance.md, "Map lookup accuracy", has how many on a sample).
struct PushforwardTable {
  CellGrid nodes;                    ///< buckets: a grid over the bounding box of Q̂
  std::vector<std::int32_t> first;   ///< nodes.cells() + 1 offsets: node n holds entries
                                     ///< [first[n], first[n + 1])
  std::vector<std::int32_t> cell;    ///< per entry, the probability-map cell c
  std::vector<Point2> image;         ///< per entry, φ(o_c) in Q̂ (unit)
  double cell_area = 0.0;            ///< ΔA_P, unit² (the weight of every entry)

  /// Σ weight = (free cells)·ΔA_P ≈ area(F).
  double total_weight() const { return static_cast<double>(cell.size()) * cell_area; }
};

/// Builds the push-forward table: φ of every unblocked cell centre, bucketed over `side` × `side`
/// nodes over map.image_box(). One φ lookup per cell, once per Swarm.
/// @param map     the transformation (φ must be defined at the centres of unblocked cells; a
///                centre where it is not is skipped)
/// @param cells   probability-map grid
/// @param blocked per cell, nonzero when not searchable; may be empty
/// @param side    buckets along each side of image_box() (≥ 1)
PushforwardTable pushforward_table(const Transform& map, const CellGrid& cells,
                                   const std::vector<std::uint8_t>& blocked, int side);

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

/// Mass and centroid of a convex polygon V ⊂ Q̂ from the push-forward table: Σ over the entries of
/// the nodes whose centre lies in V (the same scan-line rule) of γ_c·ΔA_P, and the weighted mean
/// of their images φ(o_c). The peak is the entry with the largest γ (first on ties).
/// @param table   push-forward table
/// @param cell    convex CCW polygon in Q̂
/// @param density γ per probability-map cell (eq. 8)
CellMoments gather_moments(const PushforwardTable& table, const Ring& cell, const float* density);

}  // namespace diffeomap::runtime
