#pragma once
/// @file decomposition.hpp
/// Convex decomposition of one polygon (paper Sec. 4.1.1, eq. 21-22); the global partition
/// around the pieces is in partition.hpp. Public types are CGAL-free; the implementation
/// (decomposition.cpp) uses CGAL's exact predicates.

#include <string>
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

}  // namespace diffeomap::mapcompiler
