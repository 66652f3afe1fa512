#pragma once
/// @file decomposition.hpp
/// Convex decomposition of obstacles (paper Sec. 4.1.1, eq. 21-22) and the global partition of
/// conv(Q) into convex cells holding at most one convex piece each (Prop. 7 Situations).
/// Public types are CGAL-free; the implementation uses CGAL's exact predicates.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "diffeomap/formats/environment.hpp"

namespace diffeomap::mapcompiler {

/// Which convex decomposition to run on each concave obstacle.
enum class DecompositionMethod {
  paper,          ///< visibility-based, minimal |cos α − cos β| cut from each reflex vertex
  optimal,        ///< CGAL optimal_convex_partition_2 (Greene): fewest pieces
  approx,         ///< CGAL approx_convex_partition_2 (Hertel-Mehlhorn): at most 4x optimal
  triangulation,  ///< ear clipping, fattest ear first: pieces always form a tree of whole edges
  automatic,      ///< per polygon, the first method of kAutoOrder whose pieces the construction
                  ///< of φ can collapse (compile_plan decides; decompose_polygon alone: paper)
};

/// The methods `automatic` tries, in order: the paper's first, so that an environment the paper's
/// method handles compiles exactly as with `paper`.
inline constexpr DecompositionMethod kAutoOrder[] = {DecompositionMethod::paper, DecompositionMethod::optimal,
                                                     DecompositionMethod::approx,
                                                     DecompositionMethod::triangulation};

/// Parses "auto" | "paper" | "optimal" | "approx" | "triangulation".
/// @throws diffeomap::Error on anything else.
DecompositionMethod parse_method(const std::string& name);
/// The name of a method, as parse_method accepts it.
const char* to_string(DecompositionMethod method);

/// The convex pieces of one polygon.
///
/// Pieces use only the polygon's vertices and, rarely, Steiner points that lie exactly (verified
/// with exact predicates) on a polygon edge. Two pieces on either side of a cut share the cut's
/// two end points exactly. A piece may contain a vertex with a straight angle (180°) where a cut
/// ends on the continuation of an edge; it is kept so that adjacent pieces share whole edges.
struct PolygonDecomposition {
  std::vector<Ring> pieces;                ///< convex, counter-clockwise, open; they tile the polygon
  std::vector<Segment2> decomposing_lines; ///< the cuts (green lines of Fig. 5)
  int steiner_points = 0;                  ///< cuts that ended on an edge instead of a vertex
  bool fallback = false;                   ///< optimal/approx: CGAL 5.5 returned an invalid piece
                                           ///< (it happens with many collinear vertex triples), so
                                           ///< approx (for optimal) or the paper method was used
  DecompositionMethod method = DecompositionMethod::paper;  ///< the method asked for (never automatic)
};

/// Decomposes a simple counter-clockwise polygon into convex pieces.
/// @param polygon normalised ring (CCW, no repeated or collinear vertices)
/// @param method decomposition method
/// @return pieces that tile the polygon exactly; a convex polygon yields itself
PolygonDecomposition decompose_polygon(const Ring& polygon, DecompositionMethod method);

/// Shape measures of one convex piece (for comparing methods; floating point, reporting only).
struct PieceQuality {
  double min_angle_deg = 0.0;  ///< smallest interior angle, degrees
  double aspect_ratio = 0.0;   ///< diameter / minimum width (1.15 for an equilateral triangle)
};

/// Measures a convex piece. @param piece convex counter-clockwise ring @return its quality
PieceQuality piece_quality(const Ring& piece);

/// Where a convex piece comes from: an obstacle of the environment or a bay conv(Q) \ Q.
struct PieceRef {
  bool bay = false;  ///< true: a bay of a nonconvex region (touches the hull)
  int polygon = 0;   ///< index into Environment::obstacles, or into Partition::bays
  int piece = 0;     ///< index into that polygon's pieces
};

/// One convex cell of the global partition.
struct Cell {
  Ring ring;                     ///< convex, counter-clockwise, open
  std::optional<PieceRef> piece; ///< the one convex piece inside, if any
  int situation = 0;             ///< 0 = no piece, else Situation 1-6 of Proposition 7
  int common_edges = 0;          ///< edges the piece shares with the cell boundary
};

/// The decomposition and partition of a whole environment.
struct Partition {
  Ring hull;                                   ///< conv(Q), counter-clockwise
  std::vector<Ring> bays;                      ///< polygons of conv(Q) \ Q
  std::vector<PolygonDecomposition> obstacles; ///< one per Environment::obstacles entry
  std::vector<PolygonDecomposition> bay_pieces;///< one per bay
  std::vector<Cell> cells;                     ///< convex cells tiling conv(Q); vertices that are
                                               ///< constructed intersections are rounded to the
                                               ///< nearest double, so convexity and tiling hold
                                               ///< to ~1e-12·diam (free slivers below 1e-14 of
                                               ///< the area are left out)
  std::vector<Segment2> dividing_lines;        ///< extensions and radial lines (black in Fig. 5)
};

/// conv(Q) and the bays conv(Q) \ Q of a region.
struct HullAndBays {
  Ring hull;                         ///< conv(Q), counter-clockwise
  std::vector<Ring> bays;            ///< components of conv(Q) \ Q, counter-clockwise
  std::vector<std::size_t> on_hull;  ///< indices of Q's vertices on ∂conv(Q), in Q's order
};

/// Computes conv(Q) and its bays (exact predicates). @param region Q, normalised, ≥ 3 vertices
HullAndBays hull_and_bays(const Ring& region);

/// Decomposes every obstacle and bay with `method` and partitions conv(Q) into convex cells.
/// `automatic` here means the first of kAutoOrder for every polygon; compile_plan chooses per
/// polygon what the construction of φ can collapse.
/// @throws diffeomap::Error when the environment cannot be partitioned (with the reason)
Partition decompose(const formats::Environment& env, DecompositionMethod method);

/// Partitions conv(Q) into convex cells around given convex pieces.
/// @param env normalised environment @param hull_bays hull_and_bays(env.region)
/// @param obstacles one decomposition per obstacle @param bays one decomposition per bay
/// @throws diffeomap::Error when the environment cannot be partitioned (with the reason)
Partition decompose(const formats::Environment& env, const HullAndBays& hull_bays,
                    std::vector<PolygonDecomposition> obstacles, std::vector<PolygonDecomposition> bays);

}  // namespace diffeomap::mapcompiler
