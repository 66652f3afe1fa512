#pragma once
/// @file dmap.hpp
/// The compiled transformation map (.dmap): the in-memory model and its versioned, checksummed
/// binary file. docs/dmap-format.md specifies the file byte by byte. No CGAL here: the runtime
/// loads these files.
///
/// A .dmap holds everything the runtime needs to evaluate φ : F → Q \ K, its inverse and their
/// Jacobians without any geometry library: the environment (region Q, conv(Q), obstacle
/// polygons for the safety check), the exact elementary maps (so that grid cells that straddle a
/// boundary can be evaluated exactly), the tables (φ grid over F's bounding box, φ⁻¹ grid over
/// conv(Q)'s bounding box) and the resampling table of the Lloyd step.
///
/// Grid convention (every table): node (i, j) sits at origin + (i·spacing.x, j·spacing.y),
/// 0 ≤ i < size.x, 0 ≤ j < size.y, stored row-major at index j·size.x + i. A grid *cell* (i, j)
/// is the square between nodes (i, j) and (i+1, j+1); its flags are stored on node (i, j).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "diffeomap/formats/environment.hpp"
#include "diffeomap/formats/geo.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::formats {

/// The format version this library writes: 3 since section PROFILE (concentrated edge profiles
/// and per-step root cores), which a version-2 reader would evaluate as linear steps with the old
/// core (2 added GEO, which a version-1 reader would misread as planar). Readers accept kDmapOldestReadVersion up to this
/// one and fail with a message naming the versions otherwise.
inline constexpr std::uint32_t kDmapFormatVersion = 3;

/// The oldest format version this library reads (version-1 files have no GEO section: planar).
inline constexpr std::uint32_t kDmapOldestReadVersion = 1;

/// The eight magic bytes at offset 0 of every .dmap file: "DMAP" CR LF SUB LF (PNG-style, so that
/// text-mode transfers and truncated downloads are detected).
inline constexpr std::array<char, 8> kDmapMagic = {'D', 'M', 'A', 'P', '\r', '\n', '\x1a', '\n'};

/// Bits of a grid node's flag byte.
namespace node_flags {
inline constexpr std::uint8_t kFree = 1;      ///< the node lies in the function's domain (F or Q \ K)
inline constexpr std::uint8_t kObstacle = 2;  ///< φ grid: node inside an obstacle (value = continuous extension)
inline constexpr std::uint8_t kOutside = 4;   ///< node outside the domain's outer ring (Q resp. conv(Q))
inline constexpr std::uint8_t kCollapse = 8;  ///< φ⁻¹ grid: node within a grid step of a collapse point of K
inline constexpr std::uint8_t kStraddle = 16; ///< the grid cell (i, j) must be evaluated exactly
                                              ///< (boundary, collapse point or strong kink inside)
inline constexpr std::uint8_t kPinned = 32;   ///< with kStraddle: the cell stays exact, never re-qualified
                                              ///< at load (compile's verification found the table
                                              ///< missing inside it); readers that predate it see
                                              ///< kStraddle alone
}  // namespace node_flags

/// A regular grid of nodes over a box.
struct GridSpec {
  Point2 origin{0.0, 0.0};   ///< position of node (0, 0), in the map's unit
  Vector2 spacing{1.0, 1.0}; ///< node spacing along x and y (> 0), in the map's unit
  Size2 size{0, 0};          ///< number of nodes along x and y (≥ 2 each for a usable table)

  /// Number of nodes, size.x·size.y.
  std::size_t nodes() const { return static_cast<std::size_t>(size.x()) * static_cast<std::size_t>(size.y()); }
  /// Position of node (i, j).
  Point2 node(int i, int j) const { return origin + Vector2(i * spacing.x(), j * spacing.y()); }
  /// Storage index of node (i, j).
  std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * size.x() + i; }
};

/// The forward table: φ and Jφ at the nodes of a grid over the bounding box of F.
struct PhiTable {
  GridSpec grid;                   ///< nodes over bbox(F)
  std::vector<double> u, v;        ///< φ(node) = (u, v); continuous extension at obstacle nodes
  std::vector<float> jacobian;     ///< 4 per node, row-major [du/dx, du/dy, dv/dx, dv/dy]
  std::vector<std::uint8_t> flags; ///< node_flags bits, one per node
};

/// The inverse table: φ⁻¹ and |det Jφ⁻¹| at the nodes of a grid over the bounding box of conv(Q).
struct PhiInvTable {
  GridSpec grid;                   ///< nodes over bbox(conv(Q))
  std::vector<double> x, y;        ///< φ⁻¹(node) = (x, y); at collapse/outside nodes a nearby value
  std::vector<float> det;          ///< |det Jφ⁻¹(node)| (0 where undefined)
  std::vector<std::uint8_t> flags; ///< node_flags bits, one per node
};

/// The Lloyd-step resampling table (paper eq. 29): a cell-centred density grid over
/// bbox(conv(Q)). For every cell centre ω it stores the preimage φ⁻¹(ω) and the weight
/// |det Jφ⁻¹(ω)|·ΔA, so that ∫_V γ(φ⁻¹(ω))|det Jφ⁻¹(ω)| dω over a Voronoi cell V is a gather.
/// Centres outside conv(Q) or on a collapse point have weight 0.
struct ResampleTable {
  GridSpec grid;            ///< centres: node (i, j) of this spec is the centre of density cell (i, j)
  std::vector<double> x, y; ///< preimage φ⁻¹(ω), in the original (untransformed) frame
  std::vector<double> weight; ///< |det Jφ⁻¹(ω)|·ΔA, unit²; sums to ≈ area(F)
};

/// Kinds of elementary map (paper Prop. 7, eq. 23-25). Every map is the identity outside its
/// convex cell and radial (or, for `edge_parallel`, along parallel lines) inside it.
enum class StepKind : std::uint8_t {
  point_collapse = 0, ///< eq. 23: centre inside the piece; the piece collapses to the centre
  edge_front = 1,     ///< eq. 24: centre p'' in free space in front; the piece collapses onto the
                      ///< cell's far edge (the edge shared with the parent piece); cell = triangle
  edge_back = 2,      ///< eq. 24 mirrored: centre behind the shared edge; the cell is a truncated
                      ///< wedge through that edge and the free part beyond the piece stretches back
  edge_parallel = 3,  ///< eq. 25: lines parallel to `direction`; the piece collapses onto the
                      ///< edge where the lines enter the cell
  point_collapse_root = 4, ///< eq. 23 with the root profile: the piece collapses to the centre,
                           ///< the ray's free part maps by g = sqrt(r · g_lin(r)) (the geometric
                           ///< mean of r and eq. 23's linear g_lin), which halves the tangential
                           ///< compression's cond next to the piece (docs/transformation.md §1)
};

/// "point", "front", "back", "parallel" or "point-root".
const char* to_string(StepKind kind);

/// True for the kinds that collapse their piece to the centre (a point of K).
inline bool is_point_collapse(StepKind kind) {
  return kind == StepKind::point_collapse || kind == StepKind::point_collapse_root;
}

/// MapStep::root_core_fraction of the maps compiled since version 3: with 1e-5 the core's
/// stretch next to the piece (about the piece's size over twice the core radius) made φ⁻¹ miss
/// contract item 2.backward after a steep edge collapse; within the core the profile is eq. 23's,
/// on a layer about core²/size thick around the piece (docs/transformation.md §1).
inline constexpr double kRootCoreFraction = 1e-3;
/// MapStep::root_core_fraction of files of versions 1 and 2, which do not store it.
inline constexpr double kLegacyRootCoreFraction = 1e-5;
/// The largest MapStep::root_core_fraction a file may hold (a tenth of the cell).
inline constexpr double kMaxRootCoreFraction = 0.1;

/// One elementary map φ_i with its geometry. φ = φ_k ∘ … ∘ φ_1 in file order.
struct MapStep {
  StepKind kind = StepKind::point_collapse; ///< which elementary map
  Point2 centre{0.0, 0.0};    ///< c (point), p'' (front) or the point behind the edge (back)
  Vector2 direction{0.0, 1.0};///< edge_parallel only: unit direction of the lines, pointing
                              ///< from the shared edge into the cell
  Ring cell;                  ///< convex CCW cell C; the map is the identity outside it
  Ring piece;                 ///< convex CCW piece H ⊂ C that is collapsed
  int obstacle = -1;          ///< obstacle index, or -1 for a bay
  int bay = -1;               ///< bay index (conv(Q) \ Q component), or -1
  int piece_index = -1;       ///< index of the piece in its polygon's decomposition
  int situation = 0;          ///< Situation (1-6, Prop. 7) of the piece's partition cell, 0 = n/a
  /// edge_back only: β ≥ 0 of the concentrated profile, under which a ray's free part moves by
  /// (h − s0)·(1 − t)/(1 + b·t), b = β(s1 − h)/(s1 − s0), towards the shared edge (t ∈ [0, 1]
  /// from the piece to the cell boundary); 0 is eq. 24's linear profile. Section PROFILE
  /// (version 3), dimensionless.
  double concentration = 0.0;
  /// point_collapse_root only: the root profile's core radius as a fraction of the diagonal of
  /// the cell's bounding box. Within it of the centre (in the image) the profile turns linear
  /// again, which bounds its stretch next to the piece (and so the backward round trip's
  /// rounding, contract item 2). Section PROFILE (version 3); older files have kLegacyRootCoreFraction.
  double root_core_fraction = kRootCoreFraction;
};

/// The largest MapStep::concentration a file may hold: beyond it the displacement's layer next
/// to the piece would be thinner than a table cell of any sensible grid.
inline constexpr double kMaxConcentration = 1024.0;

/// One convex cell of the global partition (Sec. 4.1.1), as `inspect` reports it.
struct CellRecord {
  Ring ring;             ///< convex, counter-clockwise
  int situation = 0;     ///< 0 = no piece, else Situation 1-6
  int common_edges = 0;  ///< edges the piece shares with the cell boundary
  bool bay = false;      ///< the piece is part of a bay of conv(Q) \ Q
  int polygon = -1;      ///< obstacle (or bay) index of the piece, -1 when the cell is empty
  int piece = -1;        ///< piece index in that polygon's decomposition, -1 when empty
};

/// Summary numbers computed by the compiler (reported by `inspect`, used as references by `check`).
struct DmapStats {
  double diameter = 0.0;      ///< diam(Q) (bounding-box diagonal), unit
  double area_region = 0.0;   ///< area(Q), unit²
  double area_free = 0.0;     ///< area(F) = area(Q) − Σ area(obstacles), unit²
  double area_hull = 0.0;     ///< area(conv(Q)), unit²
  double compile_seconds = 0.0; ///< wall time of the compilation
  std::int32_t grid_n = 0;    ///< --grid N used (nodes on the longer side)
};

/// Which decomposition method was collapsed for one obstacle or bay (section METHODS, optional:
/// files written before it have none).
struct DecompositionRecord {
  bool bay = false;    ///< true: a bay of conv(Q) \ Q; false: an obstacle
  int polygon = 0;     ///< obstacle or bay index
  std::string method;  ///< "paper", "optimal", "approx" or "triangulation"
};

/// A whole compiled map, in memory.
/// How the coordinate channels of the φ, φ⁻¹ and resampling tables are stored in the file
/// (in memory they are always double).
enum class TablePrecision : std::uint8_t {
  float64,  ///< doubles (sections PHI, PHIINV, RESAMPLE)
  float32,  ///< floats holding the displacement from the grid node (PHI32, PHIINV32, RESAMP32):
            ///< a rounding of at most ~6e-8 of the displacement, itself at most diam(Q)
};

/// "double" or "float", as `compile --precision` names them.
const char* to_string(TablePrecision precision);


struct DmapFile {
  std::uint32_t version = kDmapFormatVersion; ///< format version read or to be written
  TablePrecision precision = TablePrecision::float64; ///< how the tables are (to be) stored
  Units units = Units::km;                    ///< unit of every length
  std::optional<GeoFrame> geo;                ///< geographic map: its local frame (section GEO,
                                              ///< version ≥ 2; units are then m); empty: planar
  std::string source;                         ///< environment file it was compiled from
  /// content_hash() of that file's bytes (section SOURCE, optional: empty when the map was
  /// compiled from memory or by an older compiler); with `generator` the key of a map cache.
  std::string source_hash;
  std::string generator;                      ///< kCompilerGenerator of the compiler that wrote it
  Ring region;                                ///< Q, counter-clockwise
  Ring hull;                                  ///< conv(Q), counter-clockwise
  std::vector<Ring> obstacles;                ///< obstacle polygons (CCW), for the safety check
  std::vector<Ring> bays;                     ///< components of conv(Q) \ Q (CCW), may be empty
  std::vector<Point2> collapse_points;        ///< K: φ(F) = conv(Q) \ K up to measure zero
  std::vector<CellRecord> cells;              ///< partition cells with their Situations
  std::vector<MapStep> steps;                 ///< φ = steps[k-1] ∘ … ∘ steps[0]
  PhiTable phi;                               ///< φ, Jφ grid over bbox(F)
  PhiInvTable phi_inv;                        ///< φ⁻¹, |det Jφ⁻¹| grid over bbox(conv(Q))
  ResampleTable resample;                     ///< Lloyd-step gather table
  DmapStats stats;                            ///< summary numbers
  std::vector<DecompositionRecord> decompositions; ///< per obstacle and bay; empty when unknown
};

/// Rounds the coordinate channels of the tables to what a file of `map.precision` stores, so that
/// the verification of a map to be written sees the values every reader will load. A no-op for
/// float64.
void round_tables_to_precision(DmapFile& map);

/// One entry of a .dmap section table, as stored in the file (for `inspect`).
struct DmapSection {
  std::string tag;           ///< up to 8 ASCII characters, e.g. "GEOM", "STEPS", "PHI"
  std::uint64_t offset = 0;  ///< byte offset of the payload from the start of the file
  std::uint64_t size = 0;    ///< payload size in bytes
  std::uint32_t crc32 = 0;   ///< CRC-32 (IEEE 802.3, as zlib) of the payload
};

/// Serialises a map to the bytes of a .dmap file (format kDmapFormatVersion).
/// @param map the map; its `version` field is ignored
/// @return the complete file contents
std::string serialize_dmap(const DmapFile& map);

/// Parses and validates the bytes of a .dmap file: magic, version, endianness marker, section
/// table bounds, every CRC, every payload length (no allocation larger than the file).
/// @param bytes whole file contents
/// @param path  used in messages only
/// @throws diffeomap::Error "PATH: byte OFFSET: problem" on any defect (one line)
DmapFile parse_dmap(const std::string& bytes, const std::string& path);

/// Reads and validates a .dmap file (parse_dmap on its contents).
/// @throws diffeomap::Error when the file cannot be read or is invalid
DmapFile read_dmap(const std::string& path);

/// Writes a .dmap file atomically (temporary file beside it, then rename).
/// @throws diffeomap::Error when the file cannot be written
void write_dmap(const std::string& path, const DmapFile& map);

/// What a map records of where it came from (sections META and SOURCE), for a cache that
/// decides by content whether a map is still the compile of its environment.
struct DmapProvenance {
  std::string source;       ///< DmapFile::source
  std::string source_hash;  ///< DmapFile::source_hash ("" when the map has none)
  std::string generator;    ///< DmapFile::generator
};

/// Reads a .dmap file's provenance: the header and section table are validated (CRCs included),
/// only META and SOURCE are decoded.
/// @throws diffeomap::Error as read_dmap does, on any defect of what it reads
DmapProvenance read_dmap_provenance(const std::string& path);

/// Reads the header and section table of a .dmap file and verifies the CRCs, without decoding the
/// payloads (what `inspect` prints).
/// @throws diffeomap::Error as parse_dmap
std::vector<DmapSection> dmap_sections(const std::string& bytes, const std::string& path);

/// CRC-32 (IEEE, reflected, as zlib's crc32) of a byte range.
std::uint32_t crc32(const void* data, std::size_t size);

}  // namespace diffeomap::formats
