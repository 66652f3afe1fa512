#pragma once
/// @file transformation.hpp
/// Construction of the transformation φ : F → conv(Q) \ K as a composition of elementary maps
/// along each obstacle's piece adjacency tree (docs/transformation.md, design notes §4):
/// leaves collapse onto the edge they share with their parent (eq. 24 from the front, or its
/// mirror from behind through the shared edge), the root collapses to a point (eq. 23). Every
/// cell avoids all material that is still an obstacle at its turn, so the maps glue into one
/// continuous bijection. The evaluation itself is runtime::MapChain (no CGAL).

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/formats/environment.hpp"

namespace diffeomap::mapcompiler {

/// The radial profile of the point collapses (eq. 23) on the free part of each ray from the centre.
enum class PointProfile {
  linear,  ///< eq. 23 as in the paper (StepKind::point_collapse): cond(J) ≈ h/d at distance d
           ///< from a piece whose boundary lies at distance h from the centre
  root,    ///< g = sqrt(r · g_lin) (StepKind::point_collapse_root): cond(J) ≈ h/(2d), det J bounded
};

/// "linear" or "root".
const char* to_string(PointProfile profile);
/// The profile named by `name` ("linear" or "root").
/// @throws diffeomap::Error for any other name, listing the accepted ones
PointProfile parse_point_profile(const std::string& name);

/// Where an edge collapse's candidate cells (the back wedges and front triangles) are scored.
enum class EdgeScore {
  cell_box,   ///< a 28 × 28 grid of the cell's bounding box (the free points among them)
  side_band,  ///< that grid plus a band just outside the piece's other sides, where a wedge's rays
              ///< run nearly parallel to a side and cond(J) peaks; the grid barely sees that band
  composed,   ///< the p99 of cond(Jφ) over free probes of the whole map, through every map built so
              ///< far and the candidate (side_band breaks ties); each polygon's attempts (roots,
              ///< and this score or side_band) are then built in full and the one whose composed
              ///< p99 is lowest is kept among those that pass the local round trip
};

/// One way of collapsing a polygon: which of its decompositions (0 = CollapsePolygon::pieces,
/// k ≥ 1 = fallbacks[k − 1]), which root plan of its piece tree (0 = the largest piece) and how
/// its edge collapses were chosen.
struct Attempt {
  int decomposition = 0;  ///< decomposition index
  int plan = 0;           ///< root plan index within it
  EdgeScore edge_score = EdgeScore::cell_box;  ///< the score its edge collapses were chosen by
  bool operator==(const Attempt& o) const {
    return decomposition == o.decomposition && plan == o.plan && edge_score == o.edge_score;
  }
};

/// "box", "band" or "composed".
const char* to_string(EdgeScore score);
/// The edge score named by `name` ("box", "band" or "composed").
/// @throws diffeomap::Error for any other name, listing the accepted ones
EdgeScore parse_edge_score(const std::string& name);

/// The concentrations of a back collapse's profile (MapStep::concentration) that EdgeScore::composed
/// tries besides the linear profile (0), in increasing order: the larger, the thinner the layer
/// next to the piece that takes the shear of its sides, and the steeper that layer. 256 took the
/// two maps of bays and one small obstacle of envgen's seed 4 that 64 left above issue 20's
/// ratio 4 below it (5.02 → 3.36, 4.35 → 2.06; docs/transformation.md). compile's later build
/// stages allow the ones below the first stage's, in decreasing order.
inline constexpr double kConcentrations[] = {4.0, 16.0, 64.0, 256.0};

/// How one polygon's maps are chosen: what compile's build stages vary from one to the next
/// (TransformOptions has the meaning of each field).
struct CollapseSettings {
  EdgeScore edge_score = EdgeScore::composed;  ///< TransformOptions::edge_score
  double max_concentration = 256.0;            ///< TransformOptions::max_concentration
  double composed_score_cap = std::numeric_limits<double>::infinity();  ///< TransformOptions::composed_score_cap
  PointProfile point_profile = PointProfile::root;  ///< TransformOptions::point_profile
  bool operator==(const CollapseSettings& o) const {
    return edge_score == o.edge_score && max_concentration == o.max_concentration &&
           composed_score_cap == o.composed_score_cap && point_profile == o.point_profile;
  }
};

/// What a construction of φ is for.
enum class BuildPurpose {
  map,                   ///< φ itself: every choice scored, every polygon's round trip checked
  decomposition_choice,  ///< only which decomposition of each polygon can be collapsed (decompose's
                         ///< quick look): every collapse takes its first valid cell with a finite
                         ///< score and no round trip is checked, so the maps are not fit to use
};

/// Tuning of the construction. The defaults are compile's first build stage: a map built with
/// them alone (build_transformation, no verification) can miss a contract item that compile's
/// later, more conservative stages then meet (compile.hpp).
struct TransformOptions {
  /// Smallest accepted clearance between a collapsed piece and its cell boundary, as a fraction
  /// of diam(Q). Below it the map would be too steep to tabulate and the environment is rejected.
  double min_clearance = 1e-5;
  /// Angle (degrees) below π that a leaf's corners at the shared edge must keep; flatter corners
  /// are split off first.
  double min_corner_gap_deg = 8.0;
  /// The radial profile of every point collapse. root by default: about half of eq. 23's cond(J)
  /// next to each obstacle (docs/transformation.md, "Conditioning"); linear is the paper's.
  PointProfile point_profile = PointProfile::root;
  /// How the candidates of every edge collapse are scored. composed by default: with root, a
  /// median map's cond(Jφ) p99 is below the puncture estimate, against 4-5 × it with cell_box
  /// (the paper's choice, kept for comparison), at up to 2-3 × its compile time.
  EdgeScore edge_score = EdgeScore::composed;
  /// EdgeScore::composed only: a candidate is considered when its own score (side band) is at most
  /// this multiple of the lowest; compile's last composed try sets it (the steepest cells make
  /// φ⁻¹ lose its round trip next to the piece), the ones before consider every candidate.
  double composed_score_cap = std::numeric_limits<double>::infinity();
  /// EdgeScore::composed only: a back collapse's candidates are also tried with the concentrated
  /// profiles (formats::MapStep::concentration) β = 4, 16, 64 and 256 that are at most this; 0 keeps
  /// eq. 24's linear profile. compile's later composed tries lower it (stacked steep layers next
  /// to the pieces can cost φ⁻¹ its round trip near a root-profile collapse point).
  double max_concentration = 256.0;
  /// Per input polygon: attempts not to take again (compile's retry after its verification
  /// blamed the polygon); missing entries avoid nothing.
  std::vector<std::vector<Attempt>> avoid;
  /// Worker threads that score an edge collapse's candidate maps (the result does not depend on
  /// it); compile uses its tables' thread count.
  int threads = 1;
  /// Per input polygon: settings other than the ones above (compile's retry after a failed
  /// verification builds the blamed polygon with a later build stage's); missing or empty
  /// entries take the ones above.
  std::vector<std::optional<CollapseSettings>> polygon_settings;
  /// BuildPurpose::decomposition_choice decides Transformation::chosen only, 10-100 × faster.
  /// Whether a decomposition can be collapsed depends on the cells' geometry alone (a piece
  /// thick enough, a valid cell clear of the other material), not on how candidates are
  /// scored, so it decides as the first of compile's build stages does, except where a
  /// polygon's only collapsible attempts miss the local round trip.
  BuildPurpose purpose = BuildPurpose::map;

  /// The settings above, as one value.
  CollapseSettings settings() const { return {edge_score, max_concentration, composed_score_cap, point_profile}; }
  /// Makes `s` the settings above.
  void set(const CollapseSettings& s) {
    edge_score = s.edge_score;
    max_concentration = s.max_concentration;
    composed_score_cap = s.composed_score_cap;
    point_profile = s.point_profile;
  }
  /// The settings polygon `polygon` is collapsed with.
  CollapseSettings settings_of(int polygon) const {
    const auto p = static_cast<std::size_t>(polygon);
    return p < polygon_settings.size() && polygon_settings[p] ? *polygon_settings[p] : settings();
  }
};

/// The composed transformation.
struct Transformation {
  std::vector<formats::MapStep> steps;  ///< application order: φ = steps[k-1] ∘ … ∘ steps[0]
  std::vector<Point2> collapse_points;  ///< K: final images of the point-collapse centres
  std::vector<std::string> notes;       ///< one line each: splits, re-rootings, choices
  /// Per note: the input polygon it is about (index into the polygons built).
  std::vector<int> note_polygons;
  double worst_cond = 0.0;              ///< largest cond(Jφ_i) sampled while choosing cells
  /// Per input polygon: the attempt that was collapsed.
  std::vector<Attempt> chosen;
  /// Per input polygon: the largest cond(Jφ_i) sampled while choosing its cells.
  std::vector<double> polygon_worst_cond;
};

/// Another decomposition of a polygon, tried when the ones before it cannot be collapsed.
struct PieceSet {
  std::string method;  ///< its name in notes and reports, e.g. "optimal"
  /// Makes the convex CCW pieces tiling the polygon (shared boundaries exact); called only when
  /// the decomposition is tried, so that a fallback costs nothing where the first one works.
  std::function<std::vector<Ring>()> make;
};

/// Convex pieces of one polygon that is collapsed by the construction.
struct CollapsePolygon {
  std::vector<Ring> pieces;  ///< convex CCW pieces tiling the polygon (shared boundaries exact)
  int obstacle = -1;         ///< index into Environment::obstacles, or -1
  int bay = -1;              ///< index of the bay (conv(Q) \ Q component), or -1
  std::vector<int> situations;  ///< per piece: Situation of its partition cell (0 = unknown)
  std::string label;  ///< name in messages, e.g. "obstacle (feature 2)"; "" = "obstacle N" / "bay N"
  std::string method = "paper";     ///< name of the decomposition in `pieces`
  Ring ring;  ///< the polygon itself (CCW), where its maps are round-tripped; empty: its pieces' edges
  std::vector<PieceSet> fallbacks;  ///< tried in order when `pieces` cannot be collapsed
};

/// Builds φ for a convex region.
/// @param region Q, convex counter-clockwise ring (conv(Q) for a nonconvex region)
/// @param polygons the obstacles (and bays) with their convex decompositions
/// @param options tuning
/// @return the elementary maps, in application order, and K
/// A polygon whose pieces cannot be collapsed (a piece too thin, a cycle, no valid cell) is tried
/// again with other roots of its piece tree, then with each of its fallbacks; only that polygon's
/// work is redone, so the retries cost nothing where the first try works.
/// @throws diffeomap::Error (naming the obstacle and piece of its first decomposition) when no
///         decomposition can be collapsed: the environment is rejected rather than compiled into
///         a wrong map
Transformation build_transformation(const Ring& region, const std::vector<CollapsePolygon>& polygons,
                                    const TransformOptions& options = {});

/// Builds φ again with only some polygons collapsed anew (compile's retry after its verification
/// blamed one): every other polygon keeps the maps, notes and choice `earlier` built for it, so
/// the cost is that of the rebuilt polygons. The maps of the other polygons stay valid: a cell
/// holds its own piece only and stays clear of every other polygon's material, whatever maps the
/// rebuilt polygons get.
/// @param region, polygons, options as for build_transformation, the polygons those `earlier` was
///        built from
/// @param earlier a transformation built from the same region and polygons
/// @param rebuild indices into `polygons` to collapse anew (with options.avoid)
/// @throws diffeomap::Error as build_transformation, for a rebuilt polygon
Transformation rebuild_transformation(const Ring& region, const std::vector<CollapsePolygon>& polygons,
                                      const TransformOptions& options, const Transformation& earlier,
                                      const std::vector<int>& rebuild);

}  // namespace diffeomap::mapcompiler
