#pragma once
/// @file environment_readers.hpp
/// Internal to diffeomap::formats: the registry entry of an environment file format and the checks
/// every reader shares. A new format is one file that defines an EnvironmentReader and one line in
/// the registry (readers() in environment.cpp).

#include <cstddef>
#include <optional>
#include <string>

#include "diffeomap/formats/environment.hpp"

namespace diffeomap::formats::detail {

/// One environment file format.
struct EnvironmentReader {
  /// True when the text is in this format; `first` is the offset of its first byte after a
  /// byte-order mark and white space (< text.size()).
  bool (*recognises)(const std::string& text, std::size_t first);
  /// Reads the text; errors are one line naming `path`, the problem and where (byte, feature,
  /// ring, vertex). Geographic files come back projected to their local frame.
  RawEnvironment (*read)(const std::string& text, std::size_t first, const std::string& path);
};

extern const EnvironmentReader kGeoJsonReader;  ///< environment_geojson.cpp
extern const EnvironmentReader kWktReader;      ///< environment_wkt.cpp

/// "(x, y)" with 17 significant digits, for messages.
std::string fmt_point(const Point2& p);
/// Checks one vertex coordinate pair, already converted to doubles.
void check_vertex(const std::string& path, const SourceRing& r, size_t v, double x, double y);
/// Checks one geographic position (x = longitude, y = latitude, degrees): the WGS84 range and
/// the pole margin.
void check_lonlat(const std::string& path, const SourceRing& r, size_t v, double lon, double lat);
/// Checks closure, drops the closing point and requires three distinct vertices.
void finish_ring(const std::string& path, SourceRing& r);
/// Projects a geographic environment (positions read as x = lon, y = lat) to its local frame,
/// centred on the region's lon/lat bounding box unless `origin` is given, and adds the reader's
/// warnings (wide region, edges whose lon/lat and projected straight lines differ by > 1 m).
void project_to_local(RawEnvironment& env, const std::optional<LonLat>& origin);

}  // namespace diffeomap::formats::detail
