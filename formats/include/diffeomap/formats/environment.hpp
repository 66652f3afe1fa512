#pragma once
/// @file environment.hpp
/// Environment files (GeoJSON, WKT) and the environment model shared by the compiler, the
/// runtime and the samples. Parsing and structural checks live here (no CGAL); the geometric
/// validation and normalisation with exact predicates (winding, collinear vertices,
/// self-intersection, union of overlapping obstacles, bays) is done by
/// diffeomap::mapcompiler::normalize_environment, because it needs CGAL.

#include <optional>
#include <string>
#include <vector>

#include "diffeomap/formats/geo.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::formats {

/// Length unit of an environment's coordinates. Planar files keep their unit ("km", "m")
/// everywhere; geographic files ("deg" or no "units") are projected to metres (Units::m) of their
/// GeoFrame when read.
enum class Units { km, m };

/// "km" or "m".
const char* to_string(Units units);

/// Largest accepted absolute coordinate, in the file's unit. Beyond it double precision no longer
/// resolves the 1e-9·diameter tolerances of the transformation contract.
inline constexpr double kMaxAbsCoordinate = 1.0e7;

/// What `prepare --above H` recorded on the region besides H, so that a scenario flown at
/// another height can say how many obstacles that changes.
struct PreparedHeights {
  double vertical_margin_m = 0.0;           ///< properties.prepared_vertical_margin_m
  std::vector<double> dropped_heights_m;    ///< properties.prepared_dropped_heights_m: the parts
                                            ///< left out as lower than H - margin, metres
};

/// One ring exactly as read from the file, with where it came from.
struct SourceRing {
  std::vector<Point2> points;  ///< vertices as read; the closing point is removed by the reader
  int feature = 0;             ///< feature index in the FeatureCollection (0 for WKT/bare geometry)
  int polygon = 0;             ///< polygon index inside a MultiPolygon (0 otherwise)
  int ring = 0;                ///< ring index inside its polygon (0 = outer ring)
  std::string name;            ///< properties.name, if any
  std::optional<double> height_m;  ///< properties.height_m (what `prepare` writes), metres

  /// "feature F ring R" (with "polygon P" for MultiPolygons): the location used in messages.
  std::string where() const;
};

/// An environment as read, before geometric validation.
struct RawEnvironment {
  std::string path;                  ///< file name used in every message
  Units units = Units::km;           ///< "km" or "m" as given; m for a geographic file
  std::optional<GeoFrame> geo;       ///< geographic file: the local frame every ring below is
                                     ///< projected to (metres); empty for planar files
  SourceRing region;                 ///< the search region's outer ring
  std::vector<SourceRing> obstacles; ///< obstacle outer rings and region holes
  std::vector<std::string> warnings; ///< reader's warnings (wide geographic region, long edges)
  std::string source_hash;           ///< content_hash of the file's bytes as read; empty when
                                     ///< parsed from memory
  std::optional<double> prepared_for_height_m;  ///< region's properties.prepared_for_height_m:
                                                ///< `prepare --above H` kept what reaches H, metres
  PreparedHeights prepared;                     ///< the rest of what `prepare --above` recorded
};

/// A normalised obstacle: a simple polygon strictly inside the region's closure.
struct Obstacle {
  Ring ring;                  ///< counter-clockwise, open, no repeated or collinear vertices
  std::vector<int> features;  ///< source features that were united into this obstacle
  std::string name;           ///< name of the first source feature, if any
  std::optional<double> height_m;  ///< the tallest source part's height, metres; empty when
                                   ///< any source's height is unknown (unknown is unsafe)
};

/// A validated, normalised environment: region Q minus obstacles is the free space F.
struct Environment {
  std::string path;                ///< source file, for messages
  Units units = Units::km;         ///< unit of every coordinate below
  std::optional<GeoFrame> geo;     ///< geographic environment: its local frame (coordinates are
                                   ///< metres in it); empty for planar ones
  Ring region;                     ///< Q: counter-clockwise simple polygon; obstacles that touched
                                   ///< its boundary have been cut out of it as bays
  std::vector<Obstacle> obstacles; ///< obstacles strictly inside Q (pairwise disjoint)
  std::vector<std::string> warnings;  ///< one line each: united obstacles, bays, dropped vertices
  std::string source_hash;  ///< content_hash of the bytes this was read from (a map's SOURCE, the
                            ///< choice cache's key); empty when parsed from memory
  std::optional<double> prepared_for_height_m;  ///< `prepare --above H`: obstacles lower than H
                                                ///< (less the margin) were left out, metres
  PreparedHeights prepared;                     ///< the rest of what `prepare --above` recorded
};

/// Reads an environment file. The format is detected from the content: a JSON document
/// (GeoJSON FeatureCollection, Feature or bare Polygon/MultiPolygon geometry) or WKT
/// (POLYGON / MULTIPOLYGON, first ring the region, the others obstacles).
/// A GeoJSON document without "units" or with "units": "deg" is WGS84 lon/lat (RFC 7946): its
/// positions are checked against [-180, 180] × [-90, 90], the pole margin and the antimeridian,
/// and projected to the local frame of `geo` (metres); "units": "km" / "m" and WKT are planar.
/// @param path file to read
/// @return the rings as read (geographic: projected), closing points removed, every coordinate
///         finite and within kMaxAbsCoordinate, every ring with at least three distinct vertices
/// @throws diffeomap::Error with a one-line message naming the file, feature, ring and vertex
RawEnvironment read_environment(const std::string& path);

/// Parses environment text; `path` is used only in messages. Same contract as read_environment.
RawEnvironment parse_environment(const std::string& text, const std::string& path);

/// Writes a normalised environment as a GeoJSON FeatureCollection (region feature first, then
/// one feature per obstacle), closed rings, full double precision; read_environment reads it back
/// to the same environment. A geographic environment is written in lon/lat ("units": "deg") with
/// its frame's origin as "projection_origin", so that the reread rings project into the same
/// frame (to ~1e-9 m).
std::string to_geojson(const Environment& env);


}  // namespace diffeomap::formats
