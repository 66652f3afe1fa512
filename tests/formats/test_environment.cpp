// Environment reader (formats::read_environment / parse_environment): every accepted form is read
// into the same rings, and every structurally bad file is rejected with ONE line naming the file,
// the place (feature / ring / vertex, or byte offset) and the problem. No CGAL here: the geometric
// rejections (self-intersection, pinch, outside, no free space...) are tested in
// tests/mapcompiler/test_normalize.cpp.
#include <catch2/catch.hpp>

#include <cmath>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <string>

#include "../common/error_checks.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/environment.hpp"

using namespace diffeomap;
using namespace diffeomap::formats;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

const std::string kGood = std::string(DIFFEOMAP_TEST_DATA) + "/env/good/";
const std::string kBad = std::string(DIFFEOMAP_BAD_DATA) + "/env/";

/// The message read_environment throws for tests/data/bad/env/<name> ("" when it is accepted).
std::string reader_error(const std::string& name) {
  return diffeomap::test::error_of([&] { read_environment(kBad + name); });
}

/// Reads bad/<name> and checks the message: starts with the file name, is one line, and contains
/// every fragment (location and problem words).
void expect_rejected(const std::string& name, std::initializer_list<const char*> fragments) {
  diffeomap::test::check_message(reader_error(name), kBad + name + ": ", fragments);
}

/// Message of parse_environment on in-memory text ("" when accepted).
std::string text_error(const std::string& text) {
  return diffeomap::test::error_of([&] { parse_environment(text, "mem.geojson"); });
}

bool same(const Point2& a, double x, double y) { return a.x() == x && a.y() == y; }

/// A GeoJSON region square [0,10]^2 with one obstacle whose first ring is `ring`.
std::string with_obstacle_ring(const std::string& ring) {
  return R"({"units": "km", "type": "FeatureCollection", "features": [
    {"type": "Feature", "properties": {"role": "region"}, "geometry": {"type": "Polygon",
      "coordinates": [[[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
      "coordinates": [)" +
         ring + "]}}]}";
}

}  // namespace

// ------------------------------------------------------------------------------ accepted forms

TEST_CASE("FeatureCollection: region, Polygon and MultiPolygon obstacles, units m", "[environment]") {
  const RawEnvironment env = read_environment(kGood + "feature_collection_m.geojson");
  CHECK(env.path == kGood + "feature_collection_m.geojson");
  CHECK(env.units == Units::m);
  REQUIRE(env.region.points.size() == 4);  // closing point dropped
  CHECK(same(env.region.points[0], 0, 0));
  CHECK(same(env.region.points[2], 100, 80));
  CHECK(env.region.feature == 0);
  CHECK(env.region.name == "field");
  REQUIRE(env.obstacles.size() == 3);
  CHECK(env.obstacles[0].feature == 1);
  CHECK(env.obstacles[0].name == "barn");
  CHECK(env.obstacles[0].points.size() == 4);
  // The MultiPolygon feature gives one obstacle per polygon, with its polygon index.
  CHECK(env.obstacles[1].feature == 2);
  CHECK(env.obstacles[1].polygon == 0);
  CHECK(env.obstacles[1].points.size() == 3);
  CHECK(env.obstacles[2].feature == 2);
  CHECK(env.obstacles[2].polygon == 1);
  CHECK(env.obstacles[2].points.size() == 8);
  CHECK(env.obstacles[2].name == "trees");
  CHECK(env.obstacles[2].where() == "feature 2 polygon 1 ring 0");
}

TEST_CASE("FeatureCollection: holes of the region polygon are obstacles too", "[environment]") {
  const RawEnvironment env = parse_environment(
      R"({"units": "km", "type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"role": "obstacle", "name": "first"},
         "geometry": {"type": "Polygon", "coordinates": [[[6, 6], [7, 6], [7, 7], [6, 6]]]}},
        {"type": "Feature", "properties": {"role": "region"},
         "geometry": {"type": "MultiPolygon", "coordinates": [[[[0, 0], [9, 0], [9, 9], [0, 0]],
                                                                [[5, 1], [6, 1], [6, 2], [5, 1]]]]}}]})",
      "holes.geojson");
  CHECK(env.region.feature == 1);  // the region need not come first
  CHECK(env.region.points.size() == 3);
  REQUIRE(env.obstacles.size() == 2);
  CHECK(env.obstacles[0].name == "first");
  CHECK(env.obstacles[1].feature == 1);
  CHECK(env.obstacles[1].ring == 1);
}

TEST_CASE("a single Polygon Feature: outer ring is the region, holes are obstacles, km default",
          "[environment]") {
  const RawEnvironment env = read_environment(kGood + "feature_with_holes.geojson");
  CHECK(env.units == Units::km);
  CHECK(env.region.points.size() == 4);
  CHECK(env.region.name == "lake district");
  REQUIRE(env.obstacles.size() == 2);
  CHECK(env.obstacles[0].ring == 1);
  CHECK(env.obstacles[1].ring == 2);
  CHECK(env.obstacles[1].where() == "feature 0 ring 2");
  CHECK(same(env.obstacles[1].points[0], 6, 6));
}

TEST_CASE("a bare Polygon geometry with a top-level units member", "[environment]") {
  const RawEnvironment env = read_environment(kGood + "bare_polygon.geojson");
  CHECK(env.units == Units::m);
  CHECK(env.region.points.size() == 4);
  REQUIRE(env.obstacles.size() == 1);
  CHECK(same(env.obstacles[0].points[0], 5, 3));
}

TEST_CASE("a bare MultiPolygon: first outer ring the region, every other ring an obstacle",
          "[environment]") {
  const RawEnvironment env = read_environment(kGood + "bare_multipolygon.geojson");
  CHECK(env.region.points.size() == 4);
  REQUIRE(env.obstacles.size() == 2);
  CHECK(env.obstacles[0].polygon == 0);
  CHECK(env.obstacles[0].ring == 1);
  CHECK(env.obstacles[1].polygon == 1);
  CHECK(env.obstacles[1].ring == 0);
}

TEST_CASE("WKT POLYGON and MULTIPOLYGON read to the same rings as GeoJSON", "[environment][wkt]") {
  const RawEnvironment geo = read_environment(kGood + "feature_with_holes.geojson");
  const RawEnvironment poly = read_environment(kGood + "polygon.wkt");
  const RawEnvironment multi = read_environment(kGood + "multipolygon.wkt");
  for (const RawEnvironment* w : {&poly, &multi}) {
    CHECK(w->units == Units::km);
    REQUIRE(w->region.points == geo.region.points);
    REQUIRE(w->obstacles.size() == 2);
  }
  CHECK(poly.obstacles[0].points == geo.obstacles[0].points);
  CHECK(poly.obstacles[1].points == geo.obstacles[1].points);
  CHECK(multi.obstacles[0].points == geo.obstacles[0].points);
  CHECK(multi.obstacles[1].polygon == 1);
  CHECK(multi.obstacles[1].points.size() == 4);
}

TEST_CASE("WKT: lower case, a Z tag and Z ordinates are accepted, Z is ignored", "[environment][wkt]") {
  const RawEnvironment env = read_environment(kGood + "polygon_lowercase_z.wkt");
  REQUIRE(env.region.points.size() == 4);
  CHECK(same(env.region.points[1], 10, 0));
  REQUIRE(env.obstacles.size() == 1);
  CHECK(same(env.obstacles[0].points[2], 4, 4));
  // Untagged 3D positions are fine as long as every position has the same dimension.
  const RawEnvironment u = parse_environment("POLYGON ((0 0 1, 1 0 1, 1 1 1, 0 0 1))", "m.wkt");
  CHECK(u.region.points.size() == 3);
  const RawEnvironment zm =
      parse_environment("POLYGON ZM ((0 0 1 2, 1 0 1 2, 1 1 1 2, 0 0 1 2))", "m.wkt");
  CHECK(zm.region.points.size() == 3);
}

TEST_CASE("GeoJSON positions with a third ordinate are accepted and the Z is ignored", "[environment]") {
  const RawEnvironment env = parse_environment(
      R"({"units": "km", "type": "Polygon", "coordinates": [[[0, 0, 7], [4, 0, 7], [4, 3, 7], [0, 0, 7]]]})", "z.geojson");
  REQUIRE(env.region.points.size() == 3);
  CHECK(same(env.region.points[2], 4, 3));
}

TEST_CASE("clockwise rings, repeated and collinear vertices are left to the normaliser",
          "[environment]") {
  // The reader only drops the closing point; winding, repeats and collinear points stay as read.
  const RawEnvironment cw = read_environment(kGood + "clockwise.geojson");
  CHECK(same(cw.region.points[1], 0, 10));
  const RawEnvironment rc = read_environment(kGood + "repeated_collinear.geojson");
  CHECK(rc.region.points.size() == 9);
  CHECK(rc.obstacles.at(0).points.size() == 8);
}

TEST_CASE("a UTF-8 byte order mark before the document is skipped", "[environment]") {
  const std::string ring = "((0 0, 3 0, 3 3, 0 0))";
  CHECK(parse_environment("\xEF\xBB\xBFPOLYGON " + ring, "bom.wkt").region.points.size() == 3);
  CHECK(parse_environment("\xEF\xBB\xBF{\"units\": \"km\", \"type\": \"Polygon\", \"coordinates\": "
                          "[[[0, 0], [3, 0], [3, 3], [0, 0]]]}",
                          "bom.geojson")
            .region.points.size() == 3);
}

TEST_CASE("the coordinate range is inclusive: |x| = kMaxAbsCoordinate is accepted", "[environment]") {
  std::ostringstream s;
  s.precision(17);
  const double m = kMaxAbsCoordinate;
  s << "POLYGON ((" << -m << " " << -m << ", " << m << " " << -m << ", " << m << " " << m << ", "
    << -m << " " << -m << "))";
  CHECK(parse_environment(s.str(), "edge.wkt").region.points.size() == 3);
  std::ostringstream t;
  t.precision(17);
  const double beyond = std::nextafter(m, 2 * m);
  t << "POLYGON ((0 0, " << beyond << " 0, 1 1, 0 0))";
  CHECK_THAT(text_error(t.str()), Contains("vertex 1") && Contains("beyond the supported range"));
}

TEST_CASE("to_geojson writes closed rings at full precision and reads back", "[environment]") {
  Environment env;
  env.path = "x";
  env.units = Units::m;
  env.region = {{0.1, 0.2}, {10.0 / 3.0, 0.2}, {10.0 / 3.0, M_PI}, {0.1, M_PI}};
  Obstacle o;
  o.ring = {{1.0 / 7.0, 1.0}, {2.0, 1.0}, {2.0, 2.0 / 3.0 + 1.0}};
  o.features = {3, 4};
  o.name = "rock";
  env.obstacles.push_back(o);
  const std::string text = to_geojson(env);
  const RawEnvironment back = parse_environment(text, "back.geojson");
  CHECK(back.units == Units::m);
  CHECK(back.region.points == env.region);  // bit-exact doubles
  REQUIRE(back.obstacles.size() == 1);
  CHECK(back.obstacles[0].points == o.ring);
  CHECK(back.obstacles[0].name == "rock");
  CHECK(back.obstacles[0].feature == 1);
}

TEST_CASE("signed_area is positive for counter-clockwise rings", "[environment]") {
  const Ring ccw = {{0, 0}, {4, 0}, {4, 3}};
  const Ring cw = {{0, 0}, {4, 3}, {4, 0}};
  CHECK(signed_area(ccw) == Approx(6.0));
  CHECK(signed_area(cw) == Approx(-6.0));
  CHECK(std::string(to_string(Units::km)) == "km");
  CHECK(std::string(to_string(Units::m)) == "m");
}

// ------------------------------------------------------------------------- structural rejections

TEST_CASE("reject: empty file", "[environment][reject]") {
  expect_rejected("empty.geojson", {"file is empty"});
}

TEST_CASE("reject: file with only white space", "[environment][reject]") {
  expect_rejected("blank.geojson", {"file is empty"});
}

TEST_CASE("reject: missing file", "[environment][reject]") {
  expect_rejected("does_not_exist.geojson", {"cannot open file"});
}

TEST_CASE("reject: not JSON (unquoted key)", "[environment][reject]") {
  expect_rejected("not_json.geojson", {"byte 4", "not valid JSON"});
}

TEST_CASE("reject: neither JSON nor WKT", "[environment][reject]") {
  expect_rejected("not_json_nor_wkt.kml", {"byte 0", "neither JSON", "nor WKT"});
}

TEST_CASE("reject: truncated JSON", "[environment][reject]") {
  expect_rejected("truncated.geojson", {"byte 201", "truncated JSON"});
}

TEST_CASE("reject: top level is a JSON array", "[environment][reject]") {
  expect_rejected("top_level_array.geojson", {"top level must be a GeoJSON object"});
}

TEST_CASE("reject: wrong top-level type", "[environment][reject]") {
  expect_rejected("wrong_top_level_type.geojson",
                  {"wrong top-level type \"GeometryCollection\"", "FeatureCollection"});
}

TEST_CASE("reject: FeatureCollection without a features array", "[environment][reject]") {
  expect_rejected("features_not_array.geojson", {"\"features\" array"});
}

TEST_CASE("reject: wrong geometry type (LineString obstacle)", "[environment][reject]") {
  expect_rejected("wrong_geometry_type.geojson",
                  {"feature 1", "wrong geometry type \"LineString\"", "Polygon or MultiPolygon"});
}

TEST_CASE("reject: feature without geometry", "[environment][reject]") {
  expect_rejected("no_geometry.geojson", {"feature 1", "no \"geometry\""});
}

TEST_CASE("reject: null geometry", "[environment][reject]") {
  expect_rejected("null_geometry.geojson", {"feature 1", "geometry must be an object"});
}

TEST_CASE("reject: no region", "[environment][reject]") {
  expect_rejected("no_region.geojson", {"no region", "role = \"region\""});
}

TEST_CASE("reject: more than one region", "[environment][reject]") {
  expect_rejected("two_regions.geojson",
                  {"feature 1 ring 0", "more than one region", "the first is feature 0"});
}

TEST_CASE("reject: region MultiPolygon with two polygons", "[environment][reject]") {
  expect_rejected("region_multipolygon.geojson",
                  {"feature 0", "MultiPolygon with 2 polygons", "exactly one region"});
}

TEST_CASE("reject: missing role", "[environment][reject]") {
  expect_rejected("missing_role.geojson", {"feature 1", "properties.role", "(missing)"});
}

TEST_CASE("reject: unknown role", "[environment][reject]") {
  expect_rejected("unknown_role.geojson", {"feature 1", "properties.role", "got \"hole\""});
}

TEST_CASE("reject: unknown units", "[environment][reject]") {
  expect_rejected("unknown_units.geojson", {"\"units\"", "\"km\" or \"m\""});
}

TEST_CASE("reject: obstacle with a hole", "[environment][reject]") {
  expect_rejected("obstacle_with_hole.geojson",
                  {"feature 1 ring 1", "obstacle with a hole", "unreachable"});
}

TEST_CASE("reject: unclosed ring", "[environment][reject]") {
  expect_rejected("unclosed_ring.geojson",
                  {"feature 1 ring 0 vertex 4", "not closed", "(2, 3)", "(2, 2)"});
}

TEST_CASE("reject: ring with too few positions", "[environment][reject]") {
  expect_rejected("too_few_positions.geojson", {"feature 1 ring 0", "3 positions", "at least 4"});
}

TEST_CASE("reject: ring with fewer than three distinct vertices", "[environment][reject]") {
  expect_rejected("two_distinct_vertices.geojson",
                  {"feature 1 ring 0", "fewer than three distinct vertices"});
}

TEST_CASE("reject: infinite coordinate (1e999 overflows a double)", "[environment][reject]") {
  expect_rejected("infinite.geojson", {"byte 335", "overflows a double", "1e999"});
}

TEST_CASE("reject: NaN literal in GeoJSON", "[environment][reject]") {
  // JSON has no NaN: the parser stops at it and the message shows what it read.
  expect_rejected("nan.geojson", {"byte 336", "not valid JSON", "[N"});
}

TEST_CASE("reject: non-numeric coordinate (string)", "[environment][reject]") {
  expect_rejected("non_numeric.geojson", {"feature 1 ring 0 vertex 2", "not a number"});
}

TEST_CASE("reject: null coordinate", "[environment][reject]") {
  expect_rejected("null_coordinate.geojson", {"feature 1 ring 0 vertex 2", "not a number"});
}

TEST_CASE("reject: position with one ordinate", "[environment][reject]") {
  expect_rejected("short_position.geojson", {"feature 1 ring 0 vertex 2", "array [x, y]"});
}

TEST_CASE("reject: coordinate beyond kMaxAbsCoordinate", "[environment][reject]") {
  expect_rejected("beyond_range.geojson",
                  {"feature 0 ring 0 vertex 1", "(20000000, 0)", "beyond the supported range",
                   "1e+07"});
}

TEST_CASE("reject: WKT truncated", "[environment][reject][wkt]") {
  expect_rejected("wkt_truncated.wkt", {"byte 39", "truncated WKT", "expected ')'"});
}

TEST_CASE("reject: WKT text after the geometry", "[environment][reject][wkt]") {
  expect_rejected("wkt_trailing_text.wkt", {"byte 40", "unexpected text after the geometry"});
}

TEST_CASE("reject: WKT wrong geometry type", "[environment][reject][wkt]") {
  expect_rejected("wkt_wrong_type.wkt",
                  {"byte 0", "wrong geometry type \"LINESTRING\"", "POLYGON or MULTIPOLYGON"});
}

TEST_CASE("WKT is recognised by its keyword, not by a leading letter", "[environment][wkt]") {
  const std::string ring = "((0 0, 4 0, 4 4, 0 0))";
  // Leading white space, any case: still WKT.
  CHECK(parse_environment(" \n\t POLYGON " + ring, "ws.wkt").region.points.size() == 3);
  CHECK(parse_environment("Polygon " + ring, "mixed.wkt").region.points.size() == 3);
  CHECK(parse_environment("multipolygon (" + ring + ")", "lower.wkt").region.points.size() == 3);
  // Other WKT keywords are WKT too, refused by type as before.
  CHECK_THAT(text_error("GEOMETRYCOLLECTION (POLYGON " + ring + ")"),
             Contains("byte 0") && Contains("wrong geometry type \"GEOMETRYCOLLECTION\""));
  CHECK_THAT(text_error("  linestring (0 0, 1 1)"), Contains("byte 2") && Contains("wrong geometry type \"LINESTRING\""));
  // A word that is no WKT keyword is neither format.
  CHECK_THAT(text_error("POLYGONS " + ring), Contains("byte 0") && Contains("neither JSON") && Contains("nor WKT"));
  CHECK_THAT(text_error("hello " + ring), Contains("byte 0") && Contains("neither JSON"));
  // JSON whose text starts with a letter (a literal) is read as JSON, not misread as WKT.
  CHECK_THAT(text_error("null"), !Contains("WKT") && !Contains("geometry type"));
  CHECK_THAT(text_error(" true\n"), !Contains("WKT") && !Contains("geometry type"));
}

TEST_CASE("reject: WKT non-numeric coordinate", "[environment][reject][wkt]") {
  expect_rejected("wkt_non_numeric.wkt",
                  {"byte 24", "feature 0 ring 0 vertex 2", "\"ten\" is not a number"});
}

TEST_CASE("reject: WKT NaN coordinate", "[environment][reject][wkt]") {
  expect_rejected("wkt_nan.wkt", {"feature 0 ring 0 vertex 2", "NaN or infinite"});
}

TEST_CASE("reject: WKT infinite coordinate", "[environment][reject][wkt]") {
  expect_rejected("wkt_infinite.wkt", {"feature 0 ring 0 vertex 2", "NaN or infinite"});
}

TEST_CASE("reject: WKT missing comma between positions", "[environment][reject][wkt]") {
  // "10 0 10 10" used to be read silently as one vertex (10, 0) with Z and M.
  expect_rejected("wkt_missing_comma.wkt",
                  {"byte 15", "feature 0 ring 0 vertex 1", "4 ordinates", "missing comma"});
}

TEST_CASE("reject: WKT missing comma between rings", "[environment][reject][wkt]") {
  expect_rejected("wkt_missing_ring_comma.wkt", {"byte 39", "expected ')'", "found '('"});
}

TEST_CASE("reject: WKT unclosed ring", "[environment][reject][wkt]") {
  expect_rejected("wkt_unclosed.wkt", {"feature 0 ring 0 vertex 3", "not closed"});
}

TEST_CASE("reject: malformed WKT in memory (EMPTY, bad tag, missing ordinate, 5 ordinates)",
          "[environment][reject][wkt]") {
  CHECK_THAT(text_error("POLYGON EMPTY"), Contains("mem.geojson: byte 8") && Contains("empty"));
  CHECK_THAT(text_error("POLYGON XY ((0 0, 1 0, 1 1, 0 0))"),
             Contains("byte 8") && Contains("unexpected \"XY\""));
  CHECK_THAT(text_error("POLYGON ((0 0, 1, 1 1, 0 0))"),
             Contains("vertex 1") && Contains("not a number"));
  CHECK_THAT(text_error("POLYGON ((0 0 0 0 0, 1 0 0 0 0, 1 1 0 0 0, 0 0 0 0 0))"),
             Contains("vertex 0") && Contains("at most 4"));
  CHECK_THAT(text_error("POLYGON Z ((0 0, 1 0, 1 1, 0 0))"),
             Contains("vertex 0") && Contains("2 ordinates") && Contains("have 3"));
  CHECK_THAT(text_error("MULTIPOLYGON (((0 0, 1 0, 1 1, 0 0))"), Contains("truncated WKT"));
}

TEST_CASE("reject: in-memory GeoJSON problems name the feature and vertex", "[environment][reject]") {
  CHECK_THAT(text_error(with_obstacle_ring("[[1, 1], [2, 1], [2, true], [1, 1]]")),
             StartsWith("mem.geojson: feature 1 ring 0 vertex 2: coordinate is not a number"));
  CHECK_THAT(text_error(with_obstacle_ring("[[1, 1], [2, 1], [2, 2], [1, 1]], 5")),
             Contains("feature 1 ring 1") && Contains("ring must be an array"));
  CHECK_THAT(text_error(R"({"units": "km", "type": "Polygon", "coordinates": []})"),
             Contains("feature 0") && Contains("non-empty array of rings"));
  CHECK_THAT(text_error(R"({"units": "km", "type": "Polygon"})"), Contains("no \"coordinates\""));
  CHECK_THAT(text_error(R"({"coordinates": []})"), Contains("no \"type\""));
  CHECK_THAT(text_error("{}\n"), Contains("no \"type\""));
  CHECK_THAT(text_error(R"({"units": "km", "type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]}} x)"),
             Contains("byte") && Contains("not valid JSON"));
}

TEST_CASE("every rejection message is a single line", "[environment][reject]") {
  // Messages embed text from the file (a token, a role); a newline in it must not leak through.
  for (const std::string text :
       {std::string("{\"a\":\n\n nul"), std::string("{\"type\": \"Feature\",\n \"x\": [1,\n2,]}"),
        std::string("POLYGON ((0 0,\n 1 0,\n 1\n")}) {
    const std::string m = text_error(text);
    INFO(m);
    REQUIRE_FALSE(m.empty());
    CHECK(m.find('\n') == std::string::npos);
  }
}

TEST_CASE("a directory given as the environment is named as one", "[environment]") {
  // It opens like a file on Linux and reads as nothing: it was reported as "file is empty".
  const std::string dir = std::string(DIFFEOMAP_TEST_DATA) + "/env";
  CHECK(diffeomap::test::error_of([&] { read_environment(dir); }) == dir + ": is a directory, not a file");
}
