#pragma once
// The stages of `prepare` (prepare.hpp), shared by prepare.cpp, prepare_read.cpp and
// prepare_clean.cpp. Not installed.

#include <optional>
#include <string>
#include <vector>

#include "diffeomap/mapcompiler/prepare.hpp"

namespace diffeomap::mapcompiler::detail {

/// A polygon as read: its outer ring first, then its holes, in the input's coordinates (lon/lat
/// degrees for geographic input, the planar unit otherwise).
struct SourcePolygon {
  std::vector<Ring> rings;
  int feature = 0;                  ///< feature index over the whole input, in reading order
  std::string name;                 ///< the feature's name, if any
  std::optional<double> height_m;   ///< from the height tags or building:levels
  bool height_bad = false;          ///< a height tag was present but did not parse
};

/// Everything read from one input.
struct SourceData {
  std::vector<SourcePolygon> obstacles;         ///< every polygon part, role obstacle or none
  std::optional<SourcePolygon> region;          ///< a feature with role = region
  bool geographic = true;                       ///< coordinates are WGS84 lon/lat
  formats::Units units = formats::Units::m;     ///< planar input: the unit
  std::string kind;                             ///< "vector (GDAL driver GeoJSON)", ...
  std::optional<double> pixel_m;                ///< occupancy grids: the cell size, metres
  std::optional<formats::LonLat> projection_origin;  ///< a GeoJSON's "projection_origin" (what
                                                     ///< prepare and validate -o write): the frame
};

/// Reads a GDAL vector file: every polygonal feature (after --layer and --where), reprojected to
/// WGS84 lon/lat unless the options say planar units. Counts skipped lines, points and bad
/// heights into the report. @throws diffeomap::Error naming the file
SourceData read_vector(const std::string& path, const PrepareOptions& options, PrepareReport& report);

/// Reads a ROS map_server YAML + image: obstacles are the occupied cells (and the unknown ones,
/// unless options.unknown_cells is free); the region is the outline of the known cells. Planar m.
SourceData read_occupancy_grid(const std::string& yaml_path, const PrepareOptions& options, PrepareReport& report);

/// The height of a part from its fields (by the filter's rules), or why not.
ParsedHeight height_from_fields(const std::vector<std::pair<std::string, std::string>>& fields,
                                const HeightFilter& filter);

/// The cleaned free space: one polygon (outer ring = region with its bays, holes = obstacles),
/// in the local frame, with the changes made, and the obstacles' source features.
struct CleanResult {
  Ring region;                               ///< counter-clockwise
  std::vector<Ring> obstacles;               ///< counter-clockwise
  std::vector<std::vector<int>> features;    ///< source features of each obstacle
  std::vector<PrepareChange> changes;
  double free_area_before = 0.0, free_area_after = 0.0, uncovered_area = 0.0;  ///< unit²
  double coverage_tolerance = 0.0;  ///< unit²: the snapping to a 1 µm grid may uncover this much
};

/// Parameters of the cleaning, in the local unit.
struct CleanParams {
  double gap = 0.5;       ///< gaps narrower than this are closed
  double simplify = 0.1;  ///< outward simplification tolerance (0: none)
  double min_area = 0.0;  ///< obstacles smaller than this are dropped
  double clearance = 0.0; ///< compile's clearance (min_clearance · diam Q): thinner is refused
  std::optional<Point2> keep;  ///< the free component to keep holds this point
};

/// One obstacle polygon in the local frame (outer ring, holes) with its source feature.
struct LocalPolygon {
  std::vector<Ring> rings;
  int feature = 0;
};

/// A polygon that covers `ring` and is simpler: grown by `tolerance` (mitred) and simplified
/// by half of it (GEOS topology-preserving), united with the ring; its convex hull when
/// `tolerance` is infinite. For obstacles the construction of φ refuses. Local frame.
std::vector<Ring> simpler_cover(const Ring& ring, double tolerance, const std::string& path);

/// The bay of `region` (a component of its convex hull minus it) nearest to `near`; empty when
/// the region is convex. Local frame.
std::optional<Ring> bay_polygon(const Ring& region, const Point2& near, const std::string& path);

/// GEOS cleaning (prepare_clean.cpp). @param region the search region, local frame
/// @throws diffeomap::Error when no free space is left
/// @param covers polygons added to the obstacles (simpler covers of those compile refused); the
///        free area before and the covering check count the obstacles only
CleanResult clean(const Ring& region, const std::vector<LocalPolygon>& obstacles, const CleanParams& params,
                  const std::string& path, const std::vector<LocalPolygon>& covers = {});

}  // namespace diffeomap::mapcompiler::detail
