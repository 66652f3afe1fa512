// Geographic environments (formats/geo.hpp): the local transverse Mercator frame against
// GeographicLib's geodesics, the round trip, and the reader's refusals and warnings.
#include <catch2/catch.hpp>

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/PolygonArea.hpp>
#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include "../common/error_checks.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/environment.hpp"
#include "diffeomap/formats/geo.hpp"

using namespace diffeomap;
using namespace diffeomap::formats;

namespace {

/// The lon/lat box of a region about `side_m` metres on a side, centred on (lon0, lat0).
struct GeoBox {
  double lon0, lat0, dlon, dlat;  // centre and half extents, degrees
};
GeoBox box_of_side(double lon0, double lat0, double side_m) {
  const double m_per_deg_lat = 111132.0;
  const double m_per_deg_lon = 111320.0 * std::cos(lat0 * M_PI / 180.0);
  return {lon0, lat0, 0.5 * side_m / m_per_deg_lon, 0.5 * side_m / m_per_deg_lat};
}

/// A GeoJSON FeatureCollection (no "units": lon/lat) whose region ring is `ring` ("[lon, lat], ...").
std::string region_doc(const std::string& ring, const std::string& obstacle = "") {
  std::string doc = R"({"type": "FeatureCollection", "features": [
    {"type": "Feature", "properties": {"role": "region"}, "geometry": {"type": "Polygon", "coordinates": [[)" +
                    ring + "]]}}";
  if (!obstacle.empty()) {
    doc += R"(, {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon", "coordinates": [[)" +
           obstacle + "]]}}";
  }
  return doc + "]}";
}

std::string box_ring(double lon_lo, double lat_lo, double lon_hi, double lat_hi) {
  std::ostringstream s;
  s.precision(12);
  s << "[" << lon_lo << ", " << lat_lo << "], [" << lon_hi << ", " << lat_lo << "], [" << lon_hi << ", " << lat_hi
    << "], [" << lon_lo << ", " << lat_hi << "], [" << lon_lo << ", " << lat_lo << "]";
  return s.str();
}

std::string rejection(const std::string& doc) {
  return test::error_of([&] { parse_environment(doc, "geo.geojson"); });
}

}  // namespace

TEST_CASE("geo: projected lengths and areas of a 10 km region match GeographicLib's geodesics to 1e-4",
          "[geo]") {
  const GeographicLib::Geodesic& geod = GeographicLib::Geodesic::WGS84();
  for (const double lat0 : {0.0, 45.0, 70.0}) {
    CAPTURE(lat0);
    const GeoBox b = box_of_side(8.5, lat0, 10.0e3);
    const GeoFrame frame({b.lon0, b.lat0});
    std::mt19937_64 rng(16);
    std::uniform_real_distribution<double> lon(b.lon0 - b.dlon, b.lon0 + b.dlon), lat(b.lat0 - b.dlat, b.lat0 + b.dlat);
    double worst_length = 0.0;
    for (int k = 0; k < 200; ++k) {
      const LonLat p{lon(rng), lat(rng)}, q{lon(rng), lat(rng)};
      double geodesic_m = 0.0;
      geod.Inverse(p.lat_deg, p.lon_deg, q.lat_deg, q.lon_deg, geodesic_m);
      if (geodesic_m < 100.0) continue;  // relative error of a near-zero length says nothing
      const double projected_m = (frame.to_local(q) - frame.to_local(p)).norm();
      worst_length = std::max(worst_length, std::abs(projected_m - geodesic_m) / geodesic_m);
    }
    CHECK(worst_length <= 1e-4);
    // The region as read (edges straight in the projection) against the geodesic polygon.
    const RawEnvironment env =
        parse_environment(region_doc(box_ring(b.lon0 - b.dlon, b.lat0 - b.dlat, b.lon0 + b.dlon, b.lat0 + b.dlat)), "box");
    REQUIRE(env.geo);
    GeographicLib::PolygonArea polygon(geod);
    polygon.AddPoint(b.lat0 - b.dlat, b.lon0 - b.dlon);
    polygon.AddPoint(b.lat0 - b.dlat, b.lon0 + b.dlon);
    polygon.AddPoint(b.lat0 + b.dlat, b.lon0 + b.dlon);
    polygon.AddPoint(b.lat0 + b.dlat, b.lon0 - b.dlon);
    double perimeter_m = 0.0, area_m2 = 0.0;
    polygon.Compute(false, true, perimeter_m, area_m2);
    const double projected_area = std::abs(signed_area(env.region.points));
    CHECK(std::abs(projected_area - std::abs(area_m2)) / std::abs(area_m2) <= 1e-4);
    CHECK(projected_area == Approx(1.0e8).epsilon(0.01));  // it is the 10 km square it claims
    INFO("worst length error " << worst_length << ", area error "
                               << std::abs(projected_area - std::abs(area_m2)) / std::abs(area_m2));
  }
}

TEST_CASE("geo: lon/lat -> local -> lon/lat round trips to 1e-9 degrees", "[geo]") {
  for (const double lat0 : {0.0, 45.0, 70.0, -60.0, 88.5}) {
    CAPTURE(lat0);
    const GeoBox b = box_of_side(-122.3, lat0, 20.0e3);
    const GeoFrame frame({b.lon0, b.lat0});
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> lon(b.lon0 - b.dlon, b.lon0 + b.dlon), lat(b.lat0 - b.dlat, b.lat0 + b.dlat);
    double worst_deg = 0.0;
    for (int k = 0; k < 500; ++k) {
      const LonLat p{lon(rng), lat(rng)};
      const LonLat back = frame.to_lonlat(frame.to_local(p));
      worst_deg = std::max({worst_deg, std::abs(back.lon_deg - p.lon_deg), std::abs(back.lat_deg - p.lat_deg)});
    }
    CHECK(worst_deg <= 1e-9);
  }
  // The origin is the local (0, 0), and the frame is x east, y north.
  const GeoFrame frame({14.0, 46.0});
  CHECK(frame.to_local({14.0, 46.0}).norm() < 1e-9);
  CHECK(frame.to_local({14.01, 46.0}).x() > 700.0);
  CHECK(frame.to_local({14.0, 46.01}).y() > 1100.0);
  CHECK(frame.scale({0.0, 0.0}) == Approx(1.0).margin(1e-15));
}

TEST_CASE("geo: units absent or \"deg\" is lon/lat, \"km\" and \"m\" stay planar", "[geo]") {
  const std::string ring = box_ring(14.0, 46.0, 14.02, 46.01);
  const RawEnvironment none = parse_environment(region_doc(ring), "none");
  REQUIRE(none.geo);
  CHECK(none.units == Units::m);
  CHECK(none.geo->origin().lon_deg == Approx(14.01));
  CHECK(none.geo->origin().lat_deg == Approx(46.005));
  CHECK(std::string(to_string(none.geo->projection())) == "transverse_mercator");
  std::string deg = region_doc(ring);
  deg.insert(1, R"("units": "deg", )");
  const RawEnvironment d = parse_environment(deg, "deg");
  REQUIRE(d.geo);
  CHECK(d.region.points[2] == none.region.points[2]);
  // Local metres: the 0.02° x 0.01° box is about 1545 m x 1112 m at 46°.
  CHECK(std::abs(none.region.points[1].x() - none.region.points[0].x()) == Approx(1545.0).epsilon(0.01));
  CHECK(std::abs(none.region.points[2].y() - none.region.points[1].y()) == Approx(1112.0).epsilon(0.01));
  std::string km = region_doc(ring);
  km.insert(1, R"("units": "km", )");
  const RawEnvironment planar = parse_environment(km, "km");
  CHECK_FALSE(planar.geo);
  CHECK(planar.units == Units::km);
  CHECK(planar.region.points[1].x() == 14.02);
  // WKT has no coordinate reference: planar km.
  CHECK_FALSE(parse_environment("POLYGON ((14 46, 14.02 46, 14.02 46.01, 14 46))", "w.wkt").geo);
  CHECK(none.warnings.empty());
}

TEST_CASE("geo: bad coordinates are rejected with their feature, ring and vertex", "[geo][reject]") {
  const std::string region = box_ring(14.0, 46.0, 14.02, 46.01);
  CHECK_THAT(rejection(region_doc(region, "[14.005, 46.002], [14.006, 46.002], [200, 46.003], [14.005, 46.002]")),
             Catch::Matchers::StartsWith("geo.geojson: feature 1 ring 0 vertex 2: longitude 200 is outside [-180, 180]") &&
                 Catch::Matchers::Contains("\"units\": \"km\""));
  CHECK_THAT(rejection(region_doc("[14, 46], [14.02, 46], [14.02, 95], [14, 46]")),
             Catch::Matchers::StartsWith("geo.geojson: feature 0 ring 0 vertex 2: latitude 95 is outside [-90, 90]"));
  CHECK_THAT(rejection(region_doc("[14, 88.2], [14.5, 88.2], [14.5, 89.6], [14, 88.2]")),
             Catch::Matchers::StartsWith("geo.geojson: feature 0 ring 0 vertex 2: latitude 89.6 is within 1° of the north pole"));
  CHECK_THAT(rejection(region_doc("[179.9, -17], [-179.9, -17], [-179.9, -16.9], [179.9, -16.9], [179.9, -17]")),
             Catch::Matchers::StartsWith("geo.geojson: feature 0 ring 0 vertex 0: the edge to vertex 1") &&
                 Catch::Matchers::Contains("crosses the antimeridian"));
  CHECK_THAT(rejection(region_doc("[0, 0], [70, 0], [70, 1], [0, 0]")),
             Catch::Matchers::Contains("vertex 0: longitude 0 is more than 30° from the region's centre"));
  CHECK_THAT(rejection(R"({"units": "ft", "type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]})"),
             Catch::Matchers::Contains("\"deg\"") && Catch::Matchers::Contains("\"km\" or \"m\""));
  CHECK_THAT(rejection(R"({"units": "km", "projection_origin": [1, 2], "type": "Polygon",
                           "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]})"),
             Catch::Matchers::Contains("\"projection_origin\" is only allowed in a geographic"));
}

TEST_CASE("geo: wide regions and long edges are warned about, naming the distortion", "[geo]") {
  // 2° x 1° at 50°N: about 143 km x 111 km.
  const RawEnvironment wide = parse_environment(region_doc(box_ring(5.0, 50.0, 7.0, 51.0)), "wide.geojson");
  REQUIRE(wide.warnings.size() == 2);
  CHECK_THAT(wide.warnings[0], Catch::Matchers::StartsWith("wide.geojson: the region is ") &&
                                   Catch::Matchers::Contains("km across") && Catch::Matchers::Contains("stretches lengths by up to"));
  // Its 143 km east-west edges are far from straight in lon/lat.
  CHECK_THAT(wide.warnings[1], Catch::Matchers::Contains("4 edges are long enough") &&
                                   Catch::Matchers::Contains("RFC 7946"));
  // docs/formats.md: about 1 m at the middle of a 5 km east-west edge at 60°, no warning there;
  // 7 km at 60° is past the 1 m threshold.
  const GeoFrame f60({10.0, 60.0});
  const double dlon_5km = 5.0e3 / (111320.0 * 0.5);
  const double d5 = edge_deviation_m(f60, f60.to_local({10.0 - dlon_5km / 2, 60.0}), f60.to_local({10.0 + dlon_5km / 2, 60.0}));
  CHECK(d5 > 0.7);
  CHECK(d5 < kEdgeDeviationWarnM);
  const RawEnvironment seven =
      parse_environment(region_doc(box_ring(10.0, 60.0, 10.0 + 1.4 * dlon_5km, 60.01)), "seven.geojson");
  REQUIRE(seven.warnings.size() == 1);
  CHECK_THAT(seven.warnings[0], Catch::Matchers::StartsWith("seven.geojson: 2 edges are long enough") &&
                                    Catch::Matchers::Contains("feature 0 ring 0 vertex"));
  // A north-south edge is a meridian arc, straight in both: no warning however long.
  CHECK(edge_deviation_m(f60, f60.to_local({10.0, 59.9}), f60.to_local({10.0, 60.1})) < 1e-6);
}

TEST_CASE("geo: to_geojson writes lon/lat with the frame's origin and reads back to the same rings", "[geo]") {
  const RawEnvironment raw = parse_environment(
      region_doc(box_ring(14.0, 46.0, 14.02, 46.01), "[14.005, 46.002], [14.006, 46.002], [14.006, 46.003], [14.005, 46.002]"),
      "rt.geojson");
  Environment env;
  env.path = raw.path;
  env.units = raw.units;
  env.geo = raw.geo;
  env.region = raw.region.points;
  env.obstacles.push_back({raw.obstacles[0].points, {1}, ""});
  const std::string text = to_geojson(env);
  CHECK_THAT(text, Catch::Matchers::Contains("\"units\": \"deg\"") && Catch::Matchers::Contains("projection_origin"));
  const RawEnvironment back = parse_environment(text, "back.geojson");
  REQUIRE(back.geo);
  CHECK(back.geo->origin().lon_deg == env.geo->origin().lon_deg);
  CHECK(back.geo->origin().lat_deg == env.geo->origin().lat_deg);
  REQUIRE(back.region.points.size() == env.region.size());
  for (size_t i = 0; i < env.region.size(); ++i) CHECK((back.region.points[i] - env.region[i]).norm() < 1e-6);
  REQUIRE(back.obstacles.size() == 1);
  for (size_t i = 0; i < env.obstacles[0].ring.size(); ++i)
    CHECK((back.obstacles[0].points[i] - env.obstacles[0].ring[i]).norm() < 1e-6);
}
