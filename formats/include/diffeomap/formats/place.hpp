#pragma once
/// @file place.hpp
/// One way to name a place in a message: local coordinates, and lon/lat for a geographic map.

#include <optional>
#include <string>

#include "diffeomap/formats/geo.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::formats {

/// "(x, y)" in the map's local coordinates with `digits` significant digits; for a geographic map
/// also " m = lon/lat LON, LAT" (format_lonlat), so that a user finds the place in their GIS.
/// @param p a point in the local frame (map unit)
/// @param geo the map's frame, empty for planar maps
/// @param digits significant digits of x and y
std::string format_place(const Point2& p, const std::optional<GeoFrame>& geo = std::nullopt, int digits = 12);

}  // namespace diffeomap::formats
