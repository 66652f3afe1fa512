#pragma once
/// @file map.hpp
/// runtime::Map: a compiled .dmap loaded for fast lookups of φ, φ⁻¹, Jφ and |det Jφ⁻¹|.
///
/// Lookups use the tables by default (bilinear interpolation between the four grid nodes of the
/// point's grid cell) and fall back to the exact elementary maps (MapChain) where the table
/// cannot be trusted: grid cells the compiler flagged kStraddle (an obstacle boundary, a collapse
/// point or a strong kink inside) and cells with a node outside the function's domain (obstacle,
/// outside Q, near a collapse point). A per-cell "fast" byte, computed once at load, makes the
/// common case one byte read plus the bilinear read. The *_exact variants always use the chain.
/// Points outside the domain give std::nullopt (scalar) or NaN (batch). Grid edges are guarded:
/// points on the last row/column use the last cell; points beyond the grid are outside.
/// Every member is const and the object is immutable: concurrent reads from many threads are safe.
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "diffeomap/geometry.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/runtime/elementary.hpp"
#include "diffeomap/runtime/span.hpp"
#include "diffeomap/runtime/transform.hpp"
#include "diffeomap/contract.hpp"  // the table accuracy MapOptions keeps

namespace diffeomap::runtime {

/// Lookup options of a Map.
struct MapOptions {
  /// Grid cells the compiler flagged kStraddle although all four nodes are free (kinks of φ along
  /// the rays through piece and cell corners, strong stretch) are re-qualified at load: if the
  /// bilinear value misses the exact one by at most requalify_tol·diam(Q) at the cell centre, the
  /// edge midpoints and the quarter points, the table is used there. 0 keeps every flag (exact in
  /// all flagged cells). Cells touching an obstacle, the outside or a collapse point stay exact.
  /// Re-qualified cells must lie wholly in the domain (a disc through their corners clear of ∂F).
  /// Cells that still fail but lie wholly in F get a refined 4×4 patch of exact values if
  /// bilinear interpolation on the patch meets the same tolerance (kinks of φ cross them).
  /// The default, half the contract's p99 bound, keeps the transformation contract (table vs
  /// exact: p99 ≤ 1e-4·diam, max ≤ 1e-3·diam) at every grid size; `check` measures item 3 on this
  /// lookup. docs/performance.md ("Map lookup accuracy") has what it measures on the samples.
  double requalify_tol = 0.5 * contract::kTableP99Error;
};
// Re-qualified cells meet the tolerance at their probes: the default must leave room inside the
// contract's p99 table error (item 3) for the error between probes and in the cells never flagged.
static_assert(MapOptions{}.requalify_tol <= 0.5 * contract::kTableP99Error,
              "MapOptions::requalify_tol must keep the contract's table accuracy (contract.hpp)");

/// A compiled transformation map, ready for lookups. Lengths in the map's unit (km for samples).
class Map final : public Transform {
 public:
  /// Loads and validates a .dmap file (magic, version, section CRCs and bounded lengths via
  /// formats::parse_dmap, then table-size consistency).
  /// @param path .dmap file
  /// @throws diffeomap::Error "PATH: ..." (one line) on any defect or when unreadable
  static std::shared_ptr<const Map> load(const std::string& path, const MapOptions& options = {});

  /// Builds a map from an in-memory DmapFile (e.g. just compiled).
  /// @param file the map; validated as by load()
  /// @param name used in error messages
  /// @throws diffeomap::Error when the tables are inconsistent
  explicit Map(formats::DmapFile file, const std::string& name = "<memory>",
               const MapOptions& options = {});

  // Transform interface (table lookups with exact fallback).
  const FreeSpace& free_space() const override { return free_; }
  Box2 image_box() const override { return hull_box_; }
  std::optional<Point2> phi(const Point2& p) const override {
    // Inline fast path (the common case): one bit test plus the bilinear read of u and v.
    const double fx = (p.x() - f_origin_.x()) * f_inv_dx_;
    const double fy = (p.y() - f_origin_.y()) * f_inv_dy_;
    if (fx >= 0.0 && fy >= 0.0 && fx < f_nx_ - 1 && fy < f_ny_ - 1) {
      const int i = static_cast<int>(fx), j = static_cast<int>(fy);
      const std::size_t c = static_cast<std::size_t>(j) * (f_nx_ - 1) + i;
      if ((f_fast_[c >> 6] >> (c & 63)) & 1u) {
        const double a = fx - i, b = fy - j;
        const std::size_t k = static_cast<std::size_t>(j) * f_nx_ + i;
        // u and v interleaved: the two nodes of a row share one cache line.
        const double* r0 = f_uv_.data() + 2 * k;
        const double* r1 = r0 + 2 * static_cast<std::size_t>(f_nx_);
        return Point2(bilinear(r0[0], r0[2], r1[0], r1[2], a, b), bilinear(r0[1], r0[3], r1[1], r1[3], a, b));
      }
    }
    return phi_slow(p);
  }
  std::optional<Point2> phi_inv(const Point2& q) const override;
  std::optional<Matrix2> jacobian(const Point2& p) const override;
  std::optional<double> det_jacobian_inv(const Point2& q) const override;
  std::string fingerprint() const override { return fingerprint_; }
  /// Uses the compiled resampling table when `side` matches its grid (and the probability grid
  /// matches bbox(Q)), else the default construction from φ⁻¹ lookups.
  ResamplingTable resampling_table(const CellGrid& cells, const std::vector<std::uint8_t>& blocked,
                                   int side) const override;

  /// φ(p) by the exact chain; std::nullopt when p ∉ F.
  std::optional<Point2> phi_exact(const Point2& p) const;
  /// φ⁻¹(q) by the exact chain; std::nullopt when q ∉ conv(Q) (or on a collapse point).
  std::optional<Point2> phi_inv_exact(const Point2& q) const;
  /// Jφ(p) by the chain rule over the elementary maps; std::nullopt when p ∉ F.
  std::optional<Matrix2> jacobian_exact(const Point2& p) const;
  /// |det Jφ⁻¹(q)| by the chain rule over the inverse elementary maps; std::nullopt when
  /// q ∉ conv(Q), on a collapse point or where the determinant is not finite (as
  /// det_jacobian_inv does in the cells it evaluates exactly).
  std::optional<double> det_jacobian_inv_exact(const Point2& q) const;

  /// φ of many points: out[k] = φ(in[k]), or (NaN, NaN) when in[k] ∉ F.
  /// @pre out.size() == in.size()
  void phi(Span<const Point2> in, Span<Point2> out) const;
  /// φ⁻¹ of many points: out[k] = φ⁻¹(in[k]), or (NaN, NaN) when outside conv(Q) \ K.
  /// @pre out.size() == in.size()
  void phi_inv(Span<const Point2> in, Span<Point2> out) const;
  /// Jφ of many points: out[k] = Jφ(in[k]), or all-NaN when in[k] ∉ F.
  /// @pre out.size() == in.size()
  void jacobian(Span<const Point2> in, Span<Matrix2> out) const;

  /// The loaded file (geometry, steps, tables, stats).
  const formats::DmapFile& file() const { return file_; }
  /// The local frame of a geographic map (section GEO): every length and position of this map is
  /// in its metres, and GeoFrame::to_local / to_lonlat convert WGS84 lon/lat positions. Empty for
  /// planar maps (and every version-1 file).
  const std::optional<formats::GeoFrame>& geo() const { return file_.geo; }
  /// The exact chain φ = φ_k ∘ … ∘ φ_1.
  const MapChain& chain() const { return chain_; }
  /// Share of φ-table cells that need exact evaluation (straddle or domain edge, not covered by a
  /// refined patch), 0..1.
  double exact_cell_fraction() const;
  /// Share of φ⁻¹-table cells that need exact evaluation, 0..1.
  double exact_inverse_cell_fraction() const;

 private:
  /// load(): the fingerprint of the bytes just read, instead of the in-memory one (which would
  /// serialise the whole file again).
  Map(formats::DmapFile file, const std::string& name, const MapOptions& options, std::string fingerprint);

  std::optional<Point2> phi_slow(const Point2& p) const;
  bool in_hull(const Point2& q) const;
  bool near_collapse(const Point2& q) const;

  /// Constructor phase: φ grid geometry, interleaved table, fast bits, patches (tol: map's unit).
  void build_phi_lookup(double tol);
  /// Constructor phase: the refined patches of the φ cells not fast but wholly free (tol in the map's unit).
  void build_phi_patches(double tol);
  /// Constructor phase: the φ⁻¹ grid's geometry and fast-cell bits (tol in the map's unit).
  void build_phi_inv_lookup(double tol);
  /// True when φ cell (i, j) lies wholly in F: its centre in F, farther from ∂F than half its diagonal.
  bool phi_cell_clear(int i, int j) const;
  /// True when φ⁻¹ cell (i, j) lies in conv(Q) \ K: centre deep in the hull, no collapse point within a diagonal.
  bool inverse_cell_clear(int i, int j) const;

  formats::DmapFile file_;
  MapChain chain_;
  FreeSpace free_;
  BoxGrid collapse_index_;  // over K: near_collapse() whatever |K|
  Box2 hull_box_;
  std::string fingerprint_;
  double collapse_tol_ = 0.0;
  // φ grid
  Point2 f_origin_;
  double f_inv_dx_ = 1, f_inv_dy_ = 1;
  int f_nx_ = 0, f_ny_ = 0;
  std::vector<double> f_uv_;  // φ table (u, v) interleaved per node, for the inline fast path
  static constexpr int kPatch = 4;          // refined patches: kPatch × kPatch sub-cells
  std::vector<std::int32_t> f_patch_;       // per φ cell: patch index or −1
  std::vector<double> f_patch_uv_;          // (kPatch+1)² interleaved (u, v) per patch
  std::vector<std::uint64_t> f_fast_;  // bitset per grid cell (nx−1)·(ny−1): 1 = bilinear is trusted
  // φ⁻¹ grid
  Point2 i_origin_;
  double i_inv_dx_ = 1, i_inv_dy_ = 1;
  int i_nx_ = 0, i_ny_ = 0;
  std::vector<std::uint64_t> i_fast_;
};

}  // namespace diffeomap::runtime
