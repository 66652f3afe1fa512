// The local metric frame of geographic environments: GeographicLib's transverse Mercator.
#include "diffeomap/formats/geo.hpp"
#include "diffeomap/formats/place.hpp"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/TransverseMercator.hpp>
#include <algorithm>
#include <fmt/format.h>

namespace diffeomap::formats {

namespace {

/// WGS84 transverse Mercator with scale 1 on the central meridian (not UTM's 0.9996: the local
/// frame should measure true metres where the region is).
const GeographicLib::TransverseMercator& projection_wgs84() {
  static const GeographicLib::TransverseMercator tm(GeographicLib::Constants::WGS84_a(),
                                                    GeographicLib::Constants::WGS84_f(), 1.0);
  return tm;
}

}  // namespace

const char* to_string(Projection) { return "transverse_mercator"; }

GeoFrame::GeoFrame(const LonLat& origin) : origin_(origin), northing_origin_m_(0.0) {
  double x = 0.0, gamma = 0.0, k = 0.0;
  projection_wgs84().Forward(origin.lon_deg, origin.lat_deg, origin.lon_deg, x, northing_origin_m_, gamma, k);
}

Point2 GeoFrame::to_local(const LonLat& p) const {
  double x = 0.0, y = 0.0, gamma = 0.0, k = 0.0;
  projection_wgs84().Forward(origin_.lon_deg, p.lat_deg, p.lon_deg, x, y, gamma, k);
  return {x, y - northing_origin_m_};
}

LonLat GeoFrame::to_lonlat(const Point2& q) const {
  double lat = 0.0, lon = 0.0, gamma = 0.0, k = 0.0;
  projection_wgs84().Reverse(origin_.lon_deg, q.x(), q.y() + northing_origin_m_, lat, lon, gamma, k);
  return {lon, lat};
}

double GeoFrame::scale(const Point2& q) const {
  double lat = 0.0, lon = 0.0, gamma = 0.0, k = 0.0;
  projection_wgs84().Reverse(origin_.lon_deg, q.x(), q.y() + northing_origin_m_, lat, lon, gamma, k);
  return k;
}

double edge_deviation_m(const GeoFrame& frame, const Point2& a, const Point2& b) {
  const LonLat la = frame.to_lonlat(a), lb = frame.to_lonlat(b);
  double worst = 0.0;
  const Vector2 ab = b - a;
  const double length2 = ab.squaredNorm();
  for (double t : {0.25, 0.5, 0.75}) {
    // A point of the lon/lat line, and its distance to the projected segment (not to the point
    // of the same parameter: along a meridian both lines coincide, their parametrisations not).
    const LonLat on_lonlat_line{la.lon_deg + t * (lb.lon_deg - la.lon_deg), la.lat_deg + t * (lb.lat_deg - la.lat_deg)};
    const Point2 p = frame.to_local(on_lonlat_line);
    const double s = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
    worst = std::max(worst, (p - (a + s * ab)).norm());
  }
  return worst;
}

std::string format_lonlat(const LonLat& p) { return fmt::format("{:.8f}, {:.8f}", p.lon_deg, p.lat_deg); }

std::string format_place(const Point2& p, const std::optional<GeoFrame>& geo, int digits) {
  const std::string local = fmt::format("({:.{}g}, {:.{}g})", p.x(), digits, p.y(), digits);
  return geo ? local + " m = lon/lat " + format_lonlat(geo->to_lonlat(p)) : local;
}

}  // namespace diffeomap::formats
