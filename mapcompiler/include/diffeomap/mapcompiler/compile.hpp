#pragma once
/// @file compile.hpp
/// The compilation pipeline: environment → decomposition and partition → φ → tables → DmapFile
/// (compile.cpp), as `mapcompiler compile` runs it.

#include <optional>
#include <string>
#include <vector>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/formats/environment.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"
#include "diffeomap/mapcompiler/partition.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/mapcompiler/transformation.hpp"

namespace diffeomap::mapcompiler {

/// What compile builds before tabulating: the convex pieces of every obstacle and bay, the
/// partition around them (the Situations report) and φ.
struct CompilePlan {
  HullAndBays hull_bays;                 ///< conv(Q) and its bays
  std::vector<CollapsePolygon> polygons; ///< every obstacle, then every bay, with the pieces collapsed
  std::optional<Partition> partition;    ///< around the collapsed pieces; empty when it failed (see notes)
  Transformation transformation;         ///< φ
  /// Per polygon (obstacles, then bays): the decomposition method that was collapsed …
  std::vector<DecompositionMethod> methods;
  /// … and its pieces as that method cut them (the partition is drawn around them).
  std::vector<PolygonDecomposition> decompositions;
  std::vector<std::string> notes;        ///< one line per notable decision
};

/// Decomposes, partitions and builds φ. With DecompositionMethod::automatic every polygon is
/// tried with the methods of kAutoOrder in turn until its pieces can be collapsed; any other
/// method is used alone, as asked.
/// @param env normalised environment @param method decomposition @param transform construction
/// @throws diffeomap::Error when some polygon cannot be collapsed (naming it and the reason)
CompilePlan compile_plan(const formats::Environment& env, DecompositionMethod method,
                         const TransformOptions& transform = {});

/// compile_plan again with some polygons built anew (compile's retry after its verification
/// blamed them, see rebuild_transformation): the other polygons keep their maps, and the
/// partition is drawn again only when a rebuilt polygon's decomposition changed.
/// @param env the environment `earlier` was planned from
/// @param earlier its plan, taken over
/// @param transform construction, with the attempts and settings of the rebuilt polygons
/// @param polygons indices into earlier.polygons
/// @throws diffeomap::Error when a polygon cannot be collapsed another way
CompilePlan rebuild_plan(const formats::Environment& env, CompilePlan earlier, const TransformOptions& transform,
                         const std::vector<int>& polygons);

/// The partition that `compile` with this method builds: decompose(env, method) for a named
/// method; for `automatic`, the choice per polygon of a construction with
/// BuildPurpose::decomposition_choice, which is that of compile's first build stage (at about the
/// cost of `paper`; compile's verification may still change a polygon's choice, look.hpp).
/// @throws diffeomap::Error when the environment cannot be decomposed or partitioned, with
///         compile's reason
Partition decompose_as_compiled(const formats::Environment& env, DecompositionMethod method);

/// Two boundary features closer than compile's clearance: a sliver of free space between two
/// obstacles (or an obstacle and the region's edge), or a neck, sliver or narrow bay of one ring.
struct CloseFeature {
  double distance = 0.0;    ///< how close, environment unit
  Point2 at{0.0, 0.0};      ///< the middle of the closest pair of points, environment frame
  std::string description;  ///< one line naming the features and the fix
};

/// Every pair of rings (a ring with itself for two parts far apart along it) that comes closer
/// than `limit`, at its closest, closest first. A sweep over x with boxes grown by `limit` keeps
/// it near O(n log n) for sane input.
/// @param limit unit, usually compile_clearance(env) @param fraction limit over diam, for the text
std::vector<CloseFeature> close_features(const formats::Environment& env, double limit, double fraction);

/// The clearance the construction of φ needs between features: min_clearance × the diagonal of
/// the region's bounding box, environment unit.
double compile_clearance(const formats::Environment& env, const TransformOptions& transform = {});

/// Whole-compilation parameters.
struct CompileOptions {
  DecompositionMethod method = DecompositionMethod::automatic; ///< obstacle decomposition
  TabulateOptions tabulate;                                ///< grids
  TransformOptions transform;                              ///< construction of φ
  /// Run the contract check (check_map with `verify_samples` per side) on the result and reject
  /// the environment when any metric fails, instead of returning a wrong map.
  bool verify = true;
  /// Samples per side for the verification. The default is `check`'s own, with its quadrature,
  /// so that every map compile accepts passes `mapcompiler check`; fewer are faster but may
  /// miss a fault that check's samples find.
  int verify_samples = CheckOptions{}.samples_per_side;
  /// How the tables are stored. float32 rounds them before the verification, which then
  /// checks what readers will load; a map whose float tables miss a table-accuracy item is
  /// refused with the reason (compile with float64 instead).
  formats::TablePrecision precision = formats::TablePrecision::float64;
};

/// Compiles a normalised environment into a map: partition (for the Situations report), convex
/// pieces of every obstacle and bay, the composition φ, the tables and the stats. A map that
/// cannot be built, or fails the verification, is built again in the next, more conservative
/// build stage (composed with lower concentrations, then linear profiles, capped, band, box, and
/// last the paper's construction: docs/cli.md), each with a note.
/// @param env normalised environment (load_environment)
/// @param options method and grids
/// @param notes receives one line per notable decision (splits, warnings), may be null
/// @throws diffeomap::Error when the environment cannot be compiled (with the reason)
formats::DmapFile compile_environment(const formats::Environment& env, const CompileOptions& options,
                                      std::vector<std::string>* notes = nullptr);

}  // namespace diffeomap::mapcompiler
