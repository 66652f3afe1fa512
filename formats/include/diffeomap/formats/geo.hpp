#pragma once
/// @file geo.hpp
/// Geographic (WGS84 longitude/latitude) environments and their local metric frame.
///
/// A GeoJSON environment without "units" (or with "units": "deg") is WGS84 lon/lat, as RFC 7946
/// says. The compiler and the runtime work in a local metric frame: a **transverse Mercator
/// projection centred on the region** (GeographicLib::TransverseMercator, WGS84 ellipsoid, scale
/// 1 on the central meridian = the origin's longitude), shifted so that the origin (the centre of
/// the region's lon/lat bounding box) is (0, 0); x east, y north, metres.
///
/// Why transverse Mercator and not LocalCartesian (ENU tangent plane): it is conformal, so the
/// headings and turn angles the control law limits are true angles, and its scale error is
/// 1 + x²/(2R²) in the distance x from the central meridian — 3·10⁻⁷ at 5 km, 3·10⁻⁵ at 50 km —
/// with no height coordinate to drop (a tangent plane's points leave the ellipsoid's surface by
/// d²/2R, and dropping that height shortens lengths by a comparable amount without being
/// conformal). GeographicLib's Krüger series is accurate to 5 nm within 3900 km of the central
/// meridian, far beyond any region accepted here.
///
/// Edges are straight in this projected frame. RFC 7946 draws them straight in lon/lat; the two
/// differ by about 1 m at the middle of a 5 km east-west edge at 60° latitude (a parallel is
/// curved in the projection, sagitta L²·tan φ/(8R)); `edge_deviation_m` measures it.

#include <string>

#include "diffeomap/types.hpp"

namespace diffeomap::formats {

/// A WGS84 position, degrees.
struct LonLat {
  double lon_deg;  ///< longitude, degrees east, [-180, 180]
  double lat_deg;  ///< latitude, degrees north, [-90, 90]
};

/// Which projection a GeoFrame uses (one today; an enum so that the .dmap field has a meaning).
enum class Projection : std::uint8_t {
  transverse_mercator = 0,  ///< WGS84 transverse Mercator, scale 1 on the origin's meridian
};

/// "transverse_mercator".
const char* to_string(Projection projection);

/// Regions that come closer than this to a pole are refused: meridians converge there and the
/// region's lon/lat bounding box, whose centre is the origin, stops describing the region.
inline constexpr double kPoleMarginDeg = 1.0;

/// A region wider than this (bounding-box diagonal in the local frame) gets a warning naming
/// the projection's scale error at its farthest vertex.
inline constexpr double kWideRegionWarnM = 100.0e3;

/// `validate` warns when an edge's straight-in-projection and straight-in-lon/lat versions are
/// farther apart than this somewhere along the edge.
inline constexpr double kEdgeDeviationWarnM = 1.0;

/// The local metric frame of a geographic environment: a transverse Mercator projection centred
/// on `origin` (see the file comment). A plain value: copying it is cheap and two frames with
/// the same origin project identically.
class GeoFrame {
 public:
  /// A frame whose local (0, 0) is `origin`; the central meridian is origin.lon_deg.
  /// @param origin the region's centre, within [-180, 180] × (-90, 90)
  explicit GeoFrame(const LonLat& origin);

  /// Local coordinates, metres (x east, y north), of a WGS84 position.
  Point2 to_local(const LonLat& position) const;
  /// WGS84 position of a local point (metres, x east, y north). Inverse of to_local to ~1e-15°.
  LonLat to_lonlat(const Point2& local_m) const;
  /// The projection's point scale at a local point (1 on the central meridian, 1 + x²/2R² off it).
  double scale(const Point2& local_m) const;

  /// Centre of the frame (local (0, 0)), degrees.
  const LonLat& origin() const { return origin_; }
  /// The projection used.
  Projection projection() const { return Projection::transverse_mercator; }

 private:
  LonLat origin_;
  double northing_origin_m_;  // transverse Mercator northing of the origin, removed from y
};

/// Largest distance, metres, between the edge a→b drawn straight in the local frame and the
/// same edge drawn straight in lon/lat (RFC 7946): the distance to the segment a–b of the lon/lat
/// line's quarter points (their curve bows away most near the middle).
/// @param a, b edge ends in the local frame, metres
double edge_deviation_m(const GeoFrame& frame, const Point2& a, const Point2& b);

/// "lon, lat" with enough digits for 1 mm (8 decimals), for messages and `validate`.
std::string format_lonlat(const LonLat& position);

}  // namespace diffeomap::formats
