#pragma once
/// @file partition.hpp
/// The global partition of conv(Q) into convex cells holding at most one convex piece each
/// (paper Sec. 4.1.1, second half; Situations of Prop. 7), built around the pieces of
/// decomposition.hpp. Public types are CGAL-free; the implementation (partition.cpp) uses CGAL's
/// exact predicates.

#include <optional>
#include <vector>

#include "diffeomap/formats/environment.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"

namespace diffeomap::mapcompiler {

/// Where a convex piece comes from: an obstacle of the environment or a bay conv(Q) \ Q.
struct PieceRef {
  bool bay = false;  ///< true: a bay of a nonconvex region (touches the hull)
  int polygon = 0;   ///< index into Environment::obstacles, or into Partition::bays
  int piece = 0;     ///< index into that polygon's pieces
};

/// How a piece sits in its partition cell (Proposition 7): by the piece's sides that lie on the
/// cell's boundary. The numbers are the paper's and the .dmap file's (MapCell::situation).
enum class Situation : int {
  none = 0,                ///< a free cell: no piece
  no_common_edge = 1,      ///< Situation 1: the piece touches no side of the cell
  one_common_edge = 2,     ///< Situation 2: one side in common
  two_parallel_edges = 3,  ///< Situation 3: two parallel sides in common
  two_adjacent_edges = 4,  ///< Situation 4: two sides in common that are not parallel
  three_common_edges = 5,  ///< Situation 5: three sides in common
  four_common_edges = 6,   ///< Situation 6: four or more sides in common
};

/// The paper's number of a Situation (0 for a free cell), as reports and the .dmap file hold it.
constexpr int situation_number(Situation s) { return static_cast<int>(s); }

/// One convex cell of the global partition.
struct Cell {
  Ring ring;                     ///< convex, counter-clockwise, open
  std::optional<PieceRef> piece; ///< the one convex piece inside, if any
  Situation situation = Situation::none;  ///< how the piece sits in the cell (Proposition 7)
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
