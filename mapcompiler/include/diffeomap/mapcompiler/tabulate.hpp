#pragma once
/// @file tabulate.hpp
/// The tabulation of a map (design notes §5) and a table evaluator with exact fallback, as
/// `query` and `check` use it. The whole pipeline (environment → tables) is in compile.hpp.

#include <algorithm>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/formats/environment.hpp"
#include "diffeomap/runtime/elementary.hpp"
#include "diffeomap/runtime/map.hpp"

namespace diffeomap::mapcompiler {

/// Progress callback: a stage name and the fraction of it done (0..1).
using Progress = std::function<void(const std::string& stage, double fraction)>;

/// The compiler's worker threads when the caller names none: the hardware's, at most 8 (the
/// tables' rows and the candidate maps scale no further on the machines measured).
inline int default_threads() {
  return static_cast<int>(std::max(1u, std::min(8u, std::thread::hardware_concurrency())));
}

/// Tabulation parameters.
struct TabulateOptions {
  int grid_n = 512;     ///< nodes on the longer side of the φ and φ⁻¹ grids (≥ 3)
  int density_n = 0;    ///< cells on the longer side of the resampling grid (0: grid_n / 2)
  int threads = 2;      ///< worker threads (rows are split among them)
  /// A grid cell is flagged kStraddle (exact evaluation at run time) when bilinear interpolation
  /// at its centre or edge midpoints misses the exact value by more than this fraction of diam(Q).
  double straddle_tol = 1e-5;
  Progress progress;    ///< optional progress report
};

/// Fills map.phi, map.phi_inv and map.resample from map.steps, map.region, map.hull,
/// map.obstacles and map.collapse_points.
/// @param map a map whose geometry and steps are set
/// @param options grid sizes and threads
void tabulate(formats::DmapFile& map, const TabulateOptions& options);

/// Where a verification found the tables missing the exact maps: the grid cells of map.phi that
/// hold one of `points_of_F`, and of map.phi_inv that hold φ of one, are pinned (kStraddle |
/// kPinned: evaluated exactly at run time, never re-qualified at load), and so, spreading from
/// them, is every neighbouring cell whose bilinear interpolation misses by more than the
/// runtime's re-qualification tolerance (runtime::MapOptions::requalify_tol · diam) at one of its
/// probes at the quarters of the cell. A thin steep layer can slip between the tabulation's five
/// probes per cell and the runtime's nine; its neighbours along the layer usually miss too.
/// @param map a tabulated map
/// @param points_of_F points of F (unit of the map) where a table misses, e.g. the failing
///        samples of contract item 3 (φ) or the preimages of its failing φ⁻¹ samples
/// @param inverse true: pin map.phi_inv's cells at φ(points); false: map.phi's at the points
/// @return the number of cells newly pinned
int flag_missing_cells(formats::DmapFile& map, const std::vector<Point2>& points_of_F, bool inverse);

struct MapDomain;

/// Evaluates a compiled map exactly (the elementary maps, with the domain checks of `query`) or
/// from its tables. The tables are read through runtime::Map, the one table lookup there is:
/// `query`, `check` (contract item 3) and the embedders' runtime give the same answer at every
/// point, re-qualified cells and refined patches included.
class MapEvaluator {
 public:
  /// @param map a loaded map (kept by reference: it must outlive the evaluator); when it has
  ///        tables, a runtime::Map of a copy of it serves the table lookups
  explicit MapEvaluator(const formats::DmapFile& map);

  /// True when x is in the free space F (inside Q, outside every obstacle).
  bool in_free_space(const Point2& x) const;
  /// True when y is in conv(Q) and not within 1e-12·diam of a collapse point.
  bool in_target(const Point2& y) const;

  /// φ(x); nullopt when x ∉ F.
  /// @param exact evaluate the elementary maps; else runtime::Map::phi (the tables; a map without
  ///        tables is evaluated exactly; a map whose tables the runtime refuses gives nullopt)
  std::optional<Point2> phi(const Point2& x, bool exact) const;
  /// Jφ(x); nullopt when x ∉ F. @param exact as for phi (else runtime::Map::jacobian)
  std::optional<Matrix2> jacobian(const Point2& x, bool exact) const;
  /// φ⁻¹(y); nullopt when y ∉ conv(Q) \ K. @param exact as for phi (else runtime::Map::phi_inv)
  std::optional<Point2> phi_inv(const Point2& y, bool exact) const;
  /// |det Jφ⁻¹(y)|; nullopt when y ∉ conv(Q) \ K.
  /// @param exact as for phi (else runtime::Map::det_jacobian_inv)
  std::optional<double> det_inv(const Point2& y, bool exact) const;

  /// The runtime's lookup of the map's tables; null when the map has no tables or the runtime
  /// refuses them (then table_error() says why).
  const runtime::Map* lookup() const { return lookup_.get(); }
  /// Why the runtime refused the map's tables (one line); empty when it did not.
  const std::string& table_error() const { return table_error_; }

  /// The exact chain.
  const runtime::MapChain& chain() const { return chain_; }
  /// The map.
  const formats::DmapFile& map() const { return map_; }

 private:
  const formats::DmapFile& map_;
  runtime::MapChain chain_;
  std::shared_ptr<const MapDomain> domain_;
  std::shared_ptr<const runtime::Map> lookup_;
  std::string table_error_;
  double diam_ = 1.0;

  /// Whether table lookups go to the runtime (false: the map has no tables, evaluate exactly).
  bool tabulated() const { return lookup_ || !table_error_.empty(); }
};

/// Grid lines over bbox(F) and their images under φ, for drawing (paper Fig. 6): polylines are
/// broken where a line enters an obstacle; `image[k]` is φ of `original[k]` point by point.
struct WarpedGrid {
  std::vector<std::vector<Point2>> original;  ///< pieces of the grid lines inside F
  std::vector<std::vector<Point2>> image;     ///< their images in conv(Q)
};

/// Samples `lines` horizontal and `lines` vertical lines across bbox(F), `samples` points each,
/// and maps them exactly.
/// @param ev a map evaluator @param lines lines per direction (≥ 2) @param samples points per line (≥ 2)
WarpedGrid warped_grid(const MapEvaluator& ev, int lines, int samples);

/// cond(Jφ) (σmax/σmin, exact maps) at the nodes of `grid`, row-major; NaN outside F.
/// For a heat map of the map's distortion.
std::vector<double> cond_field(const MapEvaluator& ev, const formats::GridSpec& grid);

}  // namespace diffeomap::mapcompiler
