// Environment files: GeoJSON (nlohmann-json) and WKT (a small recursive-descent reader).
// Structural and numeric checks only; geometry is validated by mapcompiler::normalize_environment.
#include "diffeomap/formats/environment.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"

namespace diffeomap::formats {

const char* to_string(Units units) { return units == Units::km ? "km" : "m"; }

std::string SourceRing::where() const {
  std::ostringstream s;
  s << "feature " << feature;
  if (polygon > 0) s << " polygon " << polygon;
  s << " ring " << ring;
  return s.str();
}


namespace {

using nlohmann::json;

std::string fmt_point(const Point2& p) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

/// Checks one vertex coordinate pair, already converted to doubles.
void check_vertex(const std::string& path, const SourceRing& r, size_t v, double x, double y) {
  if (!std::isfinite(x) || !std::isfinite(y)) {
    throw Error(path + ": " + r.where() + " vertex " + std::to_string(v) +
                ": coordinate is NaN or infinite");
  }
  if (std::abs(x) > kMaxAbsCoordinate || std::abs(y) > kMaxAbsCoordinate) {
    std::ostringstream s;
    s << path << ": " << r.where() << " vertex " << v << ": coordinate " << fmt_point({x, y})
      << " is beyond the supported range |x|, |y| <= " << kMaxAbsCoordinate;
    throw Error(s.str());
  }
}

/// Checks one geographic position (x = longitude, y = latitude, degrees): the WGS84 range and
/// the pole margin.
void check_lonlat(const std::string& path, const SourceRing& r, size_t v, double lon, double lat) {
  std::ostringstream s;
  s << path << ": " << r.where() << " vertex " << v << ": ";
  if (!std::isfinite(lon) || !std::isfinite(lat)) {
    s << "coordinate is NaN or infinite";
  } else if (std::abs(lon) > 180.0) {
    s.precision(12);
    s << "longitude " << lon << " is outside [-180, 180] (a geographic file: lon/lat degrees; "
      << "say \"units\": \"km\" or \"m\" for planar coordinates)";
  } else if (std::abs(lat) > 90.0) {
    s.precision(12);
    s << "latitude " << lat << " is outside [-90, 90] (a geographic file: lon/lat degrees; "
      << "say \"units\": \"km\" or \"m\" for planar coordinates)";
  } else if (std::abs(lat) > 90.0 - kPoleMarginDeg) {
    s.precision(12);
    s << "latitude " << lat << " is within " << kPoleMarginDeg << "° of the "
      << (lat > 0 ? "north" : "south") << " pole; polar regions are not supported";
  } else {
    return;
  }
  throw Error(s.str());
}

/// Checks closure, drops the closing point and requires three distinct vertices.
void finish_ring(const std::string& path, SourceRing& r) {
  auto& pts = r.points;
  if (pts.size() < 4) {
    throw Error(path + ": " + r.where() + ": ring has " + std::to_string(pts.size()) +
                " positions; a closed ring needs at least 4 (three vertices and the closing one)");
  }
  if (!(pts.front().x() == pts.back().x() && pts.front().y() == pts.back().y())) {
    throw Error(path + ": " + r.where() + " vertex " + std::to_string(pts.size() - 1) +
                ": ring is not closed (last position " + fmt_point(pts.back()) +
                " differs from the first " + fmt_point(pts.front()) + ")");
  }
  pts.pop_back();
  // Count distinct vertices (exact coordinate identity is what "repeated" means).
  std::vector<Point2> distinct;
  for (const auto& p : pts) {
    bool seen = false;
    for (const auto& q : distinct) seen = seen || (p.x() == q.x() && p.y() == q.y());
    if (!seen) distinct.push_back(p);
    if (distinct.size() >= 3) break;
  }
  if (distinct.size() < 3) {
    throw Error(path + ": " + r.where() + ": ring has fewer than three distinct vertices");
  }
}

// ------------------------------------------------------------------------------------ GeoJSON

struct GeoReader {
  std::string path;
  RawEnvironment env;
  bool have_region = false;
  int region_feature = -1;
  bool geographic = false;              ///< lon/lat file ("deg" or no "units")
  std::optional<LonLat> origin_given;   ///< "projection_origin", as validate -o writes it

  SourceRing read_ring(const json& j, int feature, int polygon, int ring, const std::string& name) {
    SourceRing r;
    r.feature = feature;
    r.polygon = polygon;
    r.ring = ring;
    r.name = name;
    if (!j.is_array()) {
      throw Error(path + ": " + r.where() + ": ring must be an array of [x, y] positions");
    }
    for (size_t v = 0; v < j.size(); ++v) {
      const json& pos = j[v];
      if (!pos.is_array() || pos.size() < 2) {
        throw Error(path + ": " + r.where() + " vertex " + std::to_string(v) +
                    ": position must be an array [x, y]");
      }
      if (!pos[0].is_number() || !pos[1].is_number()) {
        throw Error(path + ": " + r.where() + " vertex " + std::to_string(v) +
                    ": coordinate is not a number");
      }
      const double x = pos[0].get<double>();
      const double y = pos[1].get<double>();
      if (geographic) {
        check_lonlat(path, r, v, x, y);
      } else {
        check_vertex(path, r, v, x, y);
      }
      r.points.emplace_back(x, y);
    }
    finish_ring(path, r);
    return r;
  }

  /// Reads the rings of a Polygon's "coordinates".
  std::vector<SourceRing> read_polygon(const json& coords, int feature, int polygon,
                                       const std::string& name) {
    if (!coords.is_array() || coords.empty()) {
      throw Error(path + ": feature " + std::to_string(feature) +
                  ": Polygon coordinates must be a non-empty array of rings");
    }
    std::vector<SourceRing> rings;
    for (size_t k = 0; k < coords.size(); ++k) {
      rings.push_back(read_ring(coords[k], feature, polygon, static_cast<int>(k), name));
    }
    return rings;
  }

  /// Reads a geometry object into polygons (each a list of rings).
  std::vector<std::vector<SourceRing>> read_geometry(const json& g, int feature,
                                                     const std::string& name) {
    const std::string f = "feature " + std::to_string(feature);
    if (!g.is_object()) throw Error(path + ": " + f + ": geometry must be an object");
    auto t = g.find("type");
    if (t == g.end() || !t->is_string()) {
      throw Error(path + ": " + f + ": geometry has no \"type\"");
    }
    const std::string type = t->get<std::string>();
    auto c = g.find("coordinates");
    if (type != "Polygon" && type != "MultiPolygon") {
      throw Error(path + ": " + f + ": wrong geometry type \"" + type +
                  "\" (expected Polygon or MultiPolygon)");
    }
    if (c == g.end()) throw Error(path + ": " + f + ": geometry has no \"coordinates\"");
    std::vector<std::vector<SourceRing>> polys;
    if (type == "Polygon") {
      polys.push_back(read_polygon(*c, feature, 0, name));
    } else {
      if (!c->is_array() || c->empty()) {
        throw Error(path + ": " + f + ": MultiPolygon coordinates must be a non-empty array");
      }
      for (size_t k = 0; k < c->size(); ++k) {
        polys.push_back(read_polygon((*c)[k], feature, static_cast<int>(k), name));
      }
    }
    return polys;
  }

  void set_region(const SourceRing& r) {
    if (have_region) {
      throw Error(path + ": " + r.where() + ": more than one region (the first is feature " +
                  std::to_string(region_feature) + "); exactly one is required");
    }
    have_region = true;
    region_feature = r.feature;
    env.region = r;
  }

  /// A polygon list whose first outer ring is the region and every other ring an obstacle.
  void add_region_polygons(const std::vector<std::vector<SourceRing>>& polys) {
    for (size_t k = 0; k < polys.size(); ++k) {
      for (size_t r = 0; r < polys[k].size(); ++r) {
        if (k == 0 && r == 0) {
          set_region(polys[k][r]);
        } else {
          env.obstacles.push_back(polys[k][r]);
        }
      }
    }
  }

  void read(const json& doc) {
    if (!doc.is_object()) {
      throw Error(path + ": top level must be a GeoJSON object (FeatureCollection, Feature or "
                         "Polygon)");
    }
    geographic = true;  // RFC 7946: GeoJSON positions are WGS84 lon/lat unless told otherwise
    if (auto u = doc.find("units"); u != doc.end()) {
      if (!u->is_string() || (*u != "km" && *u != "m" && *u != "deg")) {
        throw Error(path + ": \"units\" must be \"deg\" (WGS84 lon/lat, the default), \"km\" or \"m\"");
      }
      geographic = *u == "deg";
      env.units = *u == "km" ? Units::km : Units::m;
    } else {
      env.units = Units::m;
    }
    if (auto o = doc.find("projection_origin"); o != doc.end()) {
      if (!geographic) throw Error(path + ": \"projection_origin\" is only allowed in a geographic (lon/lat) file");
      if (!o->is_array() || o->size() != 2 || !(*o)[0].is_number() || !(*o)[1].is_number() ||
          std::abs((*o)[0].get<double>()) > 180.0 || std::abs((*o)[1].get<double>()) > 90.0 - kPoleMarginDeg) {
        throw Error(path + ": \"projection_origin\" must be [lon, lat] in degrees, within the supported range");
      }
      origin_given = LonLat{(*o)[0].get<double>(), (*o)[1].get<double>()};
    }
    auto t = doc.find("type");
    if (t == doc.end() || !t->is_string()) throw Error(path + ": top level has no \"type\"");
    const std::string type = t->get<std::string>();
    if (type == "FeatureCollection") {
      auto fs = doc.find("features");
      if (fs == doc.end() || !fs->is_array()) {
        throw Error(path + ": FeatureCollection has no \"features\" array");
      }
      for (size_t i = 0; i < fs->size(); ++i) {
        const json& feat = (*fs)[i];
        const int fi = static_cast<int>(i);
        const std::string f = "feature " + std::to_string(i);
        if (!feat.is_object()) throw Error(path + ": " + f + ": must be an object");
        std::string role, name;
        if (auto p = feat.find("properties"); p != feat.end() && p->is_object()) {
          if (auto r = p->find("role"); r != p->end() && r->is_string()) role = *r;
          if (auto n = p->find("name"); n != p->end() && n->is_string()) name = *n;
        }
        if (role != "region" && role != "obstacle") {
          throw Error(path + ": " + f +
                      ": properties.role must be \"region\" or \"obstacle\"" +
                      (role.empty() ? std::string(" (missing)") : " (got \"" + role + "\")"));
        }
        auto g = feat.find("geometry");
        if (g == feat.end()) throw Error(path + ": " + f + ": feature has no \"geometry\"");
        auto polys = read_geometry(*g, fi, name);
        if (role == "region") {
          if (polys.size() > 1) {
            throw Error(path + ": " + f + ": region is a MultiPolygon with " +
                        std::to_string(polys.size()) + " polygons; exactly one region is required");
          }
          add_region_polygons(polys);
        } else {
          for (const auto& poly : polys) {
            if (poly.size() > 1) {
              throw Error(path + ": " + poly[1].where() +
                          ": an obstacle with a hole encloses unreachable free space; split it");
            }
            env.obstacles.push_back(poly[0]);
          }
        }
      }
    } else if (type == "Feature") {
      auto g = doc.find("geometry");
      if (g == doc.end()) throw Error(path + ": feature 0: feature has no \"geometry\"");
      std::string name;
      if (auto p = doc.find("properties"); p != doc.end() && p->is_object()) {
        if (auto n = p->find("name"); n != p->end() && n->is_string()) name = *n;
      }
      add_region_polygons(read_geometry(*g, 0, name));
    } else if (type == "Polygon" || type == "MultiPolygon") {
      add_region_polygons(read_geometry(doc, 0, ""));
    } else {
      throw Error(path + ": wrong top-level type \"" + type +
                  "\" (expected FeatureCollection, Feature, Polygon or MultiPolygon)");
    }
    if (!have_region) {
      throw Error(path + ": no region (a feature with properties.role = \"region\" is required)");
    }
  }
};

// ------------------------------------------------------------------------------ geographic

/// One local transverse Mercator frame is used within this many degrees of longitude of the
/// region's centre: its scale error there is already ~14 % at the equator, and at 90° the
/// projection is singular.
constexpr double kMaxLonFromCentreDeg = 30.0;

/// The rings of an environment, region first.
std::vector<SourceRing*> rings_of(RawEnvironment& env) {
  std::vector<SourceRing*> rings{&env.region};
  for (auto& o : env.obstacles) rings.push_back(&o);
  return rings;
}

/// Refuses an edge whose ends are more than 180° of longitude apart: it crosses the antimeridian.
void check_antimeridian(const std::string& path, const SourceRing& r) {
  const size_t n = r.points.size();
  for (size_t i = 0; i < n; ++i) {
    const Point2& a = r.points[i];
    const Point2& b = r.points[(i + 1) % n];
    if (std::abs(b.x() - a.x()) > 180.0) {
      std::ostringstream s;
      s.precision(12);
      s << path << ": " << r.where() << " vertex " << i << ": the edge to vertex " << (i + 1) % n
        << " (longitudes " << a.x() << " and " << b.x()
        << ") crosses the antimeridian (±180°); regions crossing it are not supported";
      throw Error(s.str());
    }
  }
}

/// Projects a geographic environment (positions read as x = lon, y = lat) to its local frame,
/// centred on the region's lon/lat bounding box unless `origin` is given, and adds the reader's
/// warnings (wide region, edges whose lon/lat and projected straight lines differ by > 1 m).
void project_to_local(RawEnvironment& env, const std::optional<LonLat>& origin) {
  const std::string& path = env.path;
  const auto rings = rings_of(env);
  for (const SourceRing* r : rings) check_antimeridian(path, *r);
  LonLat centre{0.0, 0.0};
  if (origin) {
    centre = *origin;
  } else {
    const Box2 box = bounding_box(env.region.points);
    centre = {0.5 * (box.min.x() + box.max.x()), 0.5 * (box.min.y() + box.max.y())};
  }
  const GeoFrame frame(centre);
  for (SourceRing* r : rings) {
    for (size_t v = 0; v < r->points.size(); ++v) {
      Point2& p = r->points[v];
      if (std::abs(p.x() - centre.lon_deg) > kMaxLonFromCentreDeg) {
        std::ostringstream s;
        s.precision(12);
        s << path << ": " << r->where() << " vertex " << v << ": longitude " << p.x() << " is more than "
          << kMaxLonFromCentreDeg << "° from the region's centre (" << centre.lon_deg
          << "); one local projection cannot cover it";
        throw Error(s.str());
      }
      p = frame.to_local({p.x(), p.y()});
    }
  }
  // Warnings, measured in the frame the compiler will use.
  double worst_scale = 1.0;
  for (const auto& p : env.region.points) worst_scale = std::max(worst_scale, frame.scale(p));
  const double across_m = bounding_box(env.region.points).extent().norm();
  if (across_m > kWideRegionWarnM) {
    std::ostringstream s;
    s.precision(3);
    s << path << ": the region is " << across_m / 1000.0 << " km across: its local transverse Mercator frame (centred on "
      << format_lonlat(centre) << ") stretches lengths by up to " << 100.0 * (worst_scale - 1.0) << " % and areas by "
      << 100.0 * (worst_scale * worst_scale - 1.0)
      << " % at its edges (if the coordinates are planar, say \"units\": \"km\" or \"m\")";
    env.warnings.push_back(s.str());
  }
  int long_edges = 0;
  double worst_m = 0.0;
  std::string worst_where;
  for (const SourceRing* r : rings) {
    const size_t n = r->points.size();
    for (size_t i = 0; i < n; ++i) {
      const double d = edge_deviation_m(frame, r->points[i], r->points[(i + 1) % n]);
      if (d <= kEdgeDeviationWarnM) continue;
      ++long_edges;
      if (d > worst_m) {
        worst_m = d;
        worst_where = r->where() + " vertex " + std::to_string(i) + " to " + std::to_string((i + 1) % n);
      }
    }
  }
  if (long_edges > 0) {
    std::ostringstream s;
    s.precision(3);
    s << path << ": " << long_edges << (long_edges == 1 ? " edge is" : " edges are")
      << " long enough that the straight line in the local projection (used here) and the straight line in lon/lat "
         "(RFC 7946) differ by more than "
      << kEdgeDeviationWarnM << " m; the worst, " << worst_where << ", by " << worst_m
      << " m (add vertices along such edges to follow either line)";
    env.warnings.push_back(s.str());
  }
  env.geo = frame;
}

// ---------------------------------------------------------------------------------------- WKT

struct WktReader {
  std::string path;
  const std::string& s;
  size_t pos = 0;
  int dims = 0;  ///< ordinates per position: fixed by a Z/M/ZM tag or by the first position

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path + ": byte " + std::to_string(pos) + ": " + what);
  }
  void skip() {
    while (pos < s.size() && std::isspace(static_cast<unsigned char>(s[pos]))) ++pos;
  }
  bool eat(char c) {
    skip();
    if (pos < s.size() && s[pos] == c) {
      ++pos;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!eat(c)) {
      if (pos >= s.size()) fail(std::string("truncated WKT: expected '") + c + "'");
      fail(std::string("expected '") + c + "', found '" + s[pos] + "'");
    }
  }
  std::string word() {
    skip();
    size_t b = pos;
    while (pos < s.size() && std::isalpha(static_cast<unsigned char>(s[pos]))) ++pos;
    std::string w = s.substr(b, pos - b);
    for (auto& ch : w) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    return w;
  }
  double number(const SourceRing& r, size_t v) {
    skip();
    const size_t b = pos;
    while (pos < s.size() && !std::isspace(static_cast<unsigned char>(s[pos])) && s[pos] != ',' &&
           s[pos] != ')' && s[pos] != '(') {
      ++pos;
    }
    const std::string tok = s.substr(b, pos - b);
    if (tok.empty()) {
      pos = b;
      if (pos >= s.size()) fail("truncated WKT in " + r.where() + " vertex " + std::to_string(v));
      fail(r.where() + " vertex " + std::to_string(v) + ": coordinate is not a number");
    }
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end != tok.c_str() + tok.size()) {
      pos = b;
      fail(r.where() + " vertex " + std::to_string(v) + ": coordinate \"" + tok +
           "\" is not a number");
    }
    return x;
  }
  SourceRing ring(int polygon, int index) {
    SourceRing r;
    r.polygon = polygon;
    r.ring = index;
    expect('(');
    size_t v = 0;
    do {
      skip();
      const size_t start = pos;
      const double x = number(r, v);
      const double y = number(r, v);
      skip();
      // Z / M ordinates are read and ignored, but every position must have the same number of
      // ordinates: otherwise a missing comma ("10 0 10 10") would silently merge two vertices.
      int n = 2;
      while (pos < s.size() && s[pos] != ',' && s[pos] != ')') {
        number(r, v);
        ++n;
        skip();
      }
      if (dims == 0) dims = n;
      if (n > 4 || n != dims) {
        pos = start;
        fail(r.where() + " vertex " + std::to_string(v) + ": position has " + std::to_string(n) +
             " ordinates but " + (n > 4 ? std::string("at most 4 (x y z m) are allowed")
                                        : "the geometry's positions have " + std::to_string(dims)) +
             " (missing comma?)");
      }
      check_vertex(path, r, v, x, y);
      r.points.emplace_back(x, y);
      ++v;
    } while (eat(','));
    expect(')');
    finish_ring(path, r);
    return r;
  }
  std::vector<SourceRing> polygon(int polygon_index) {
    std::vector<SourceRing> rings;
    expect('(');
    int k = 0;
    do {
      rings.push_back(ring(polygon_index, k++));
    } while (eat(','));
    expect(')');
    return rings;
  }
  RawEnvironment read() {
    RawEnvironment env;
    env.path = path;
    const size_t type_pos = pos;
    const std::string type = word();
    if (type == "POLYGON" || type == "MULTIPOLYGON") {
      // Optional dimension tag (ISO WKT): POLYGON Z ((...)), POLYGON M, POLYGON ZM.
      skip();
      const size_t tag_pos = pos;
      const std::string tag = word();
      if (tag == "Z" || tag == "M") {
        dims = 3;
      } else if (tag == "ZM") {
        dims = 4;
      } else if (tag == "EMPTY") {
        pos = tag_pos;
        fail("empty geometry (" + type + " EMPTY); the region needs a ring");
      } else if (!tag.empty()) {
        pos = tag_pos;
        fail("unexpected \"" + tag + "\" after " + type + " (expected '(' or Z, M, ZM)");
      }
    }
    std::vector<std::vector<SourceRing>> polys;
    if (type == "POLYGON") {
      polys.push_back(polygon(0));
    } else if (type == "MULTIPOLYGON") {
      expect('(');
      int k = 0;
      do {
        polys.push_back(polygon(k++));
      } while (eat(','));
      expect(')');
    } else {
      pos = type_pos;
      fail("wrong geometry type \"" + type + "\" (expected POLYGON or MULTIPOLYGON)");
    }
    skip();
    if (pos < s.size()) fail("unexpected text after the geometry");
    bool first = true;
    for (auto& poly : polys) {
      for (auto& r : poly) {
        if (first) {
          env.region = r;
          first = false;
        } else {
          env.obstacles.push_back(r);
        }
      }
    }
    return env;
  }
};

/// The useful tail of a nlohmann-json message ("[json.exception...] parse error at line 1,
/// column 8: syntax error ... - invalid literal; last read: '[N'"), as " (invalid literal; ...)".
std::string json_error_detail(const std::string& what) {
  std::string d = what;
  if (auto k = d.find(" - "); k != std::string::npos) {
    d = d.substr(k + 3);
  } else if (auto c = d.find("] "); c != std::string::npos) {
    d = d.substr(c + 2);
  }
  for (auto& ch : d) {
    if (ch == '\n' || ch == '\r') ch = ' ';
  }
  return d.empty() ? std::string() : " (" + d + ")";
}

/// Byte offset of the overflowing number named in nlohmann's "number overflow parsing 'TOKEN'".
size_t overflow_byte(const std::string& text, const std::string& what) {
  const auto a = what.find('\'');
  const auto b = what.rfind('\'');
  if (a == std::string::npos || b <= a + 1) return 0;
  const std::string token = what.substr(a + 1, b - a - 1);
  auto is_num = [](char ch) {
    return std::isdigit(static_cast<unsigned char>(ch)) || ch == '.' || ch == 'e' || ch == 'E' ||
           ch == '+' || ch == '-';
  };
  for (size_t k = text.find(token); k != std::string::npos; k = text.find(token, k + 1)) {
    const bool left = k == 0 || !is_num(text[k - 1]);
    const bool right = k + token.size() >= text.size() || !is_num(text[k + token.size()]);
    if (left && right) return k;
  }
  return 0;
}

}  // namespace

RawEnvironment parse_environment(const std::string& text, const std::string& path) {
  // A UTF-8 byte order mark (as some editors write) is skipped; byte offsets still count it.
  const size_t bom = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  size_t first = bom;
  while (first < text.size() && std::isspace(static_cast<unsigned char>(text[first]))) ++first;
  if (first == text.size()) throw Error(path + ": file is empty");
  if (text[first] == '{' || text[first] == '[') {
    json doc;
    try {
      doc = json::parse(text);
    } catch (const json::parse_error& e) {
      // Truncation is what the parser says, not a position test: trailing garbage at the very
      // end ("} x") also stops the parser at the last byte.
      if (std::string(e.what()).find("unexpected end of input") != std::string::npos) {
        throw Error(path + ": byte " + std::to_string(e.byte) +
                    ": truncated JSON (unexpected end of input)");
      }
      throw Error(path + ": byte " + std::to_string(e.byte) + ": not valid JSON" +
                  json_error_detail(e.what()));
    } catch (const json::out_of_range& e) {
      // nlohmann reports a number that overflows a double (e.g. 1e999) as out_of_range.406,
      // without a position: locate the offending token in the text ourselves.
      const std::string what = e.what();
      const auto a = what.find('\''), b = what.rfind('\'');
      const std::string token = a != std::string::npos && b > a ? what.substr(a, b - a + 1) : "";
      throw Error(path + ": byte " + std::to_string(overflow_byte(text, what)) + ": number " +
                  token + " overflows a double (coordinate is infinite)");
    } catch (const json::exception& e) {
      throw Error(path + ": not valid JSON" + json_error_detail(e.what()));
    }
    GeoReader reader{path, {}, false, -1, false, std::nullopt};
    reader.env.path = path;
    reader.read(doc);
    if (reader.geographic) project_to_local(reader.env, reader.origin_given);
    return reader.env;
  }
  if (std::isalpha(static_cast<unsigned char>(text[first]))) {
    WktReader reader{path, text, first, 0};
    return reader.read();
  }
  throw Error(path + ": byte " + std::to_string(first) +
              ": neither JSON (GeoJSON) nor WKT (POLYGON / MULTIPOLYGON)");
}

std::string to_geojson(const Environment& env) {
  auto ring_json = [](const Ring& r) {
    json a = json::array();
    for (const auto& p : r) a.push_back({p.x(), p.y()});
    if (!r.empty()) a.push_back({r.front().x(), r.front().y()});
    return json::array({a});
  };
  // A geographic environment goes back to lon/lat, so that GIS tools read it (RFC 7946).
  auto file_ring = [&env](const Ring& r) {
    if (!env.geo) return r;
    Ring out;
    for (const auto& p : r) {
      const LonLat g = env.geo->to_lonlat(p);
      out.emplace_back(g.lon_deg, g.lat_deg);
    }
    return out;
  };
  json features = json::array();
  features.push_back({{"type", "Feature"},
                      {"properties", {{"role", "region"}}},
                      {"geometry", {{"type", "Polygon"}, {"coordinates", ring_json(file_ring(env.region))}}}});
  for (const auto& o : env.obstacles) {
    json props = {{"role", "obstacle"}, {"source_features", o.features}};
    if (!o.name.empty()) props["name"] = o.name;
    features.push_back({{"type", "Feature"},
                        {"properties", props},
                        {"geometry", {{"type", "Polygon"}, {"coordinates", ring_json(file_ring(o.ring))}}}});
  }
  json doc = {{"type", "FeatureCollection"}, {"units", env.geo ? "deg" : to_string(env.units)}, {"features", features}};
  if (env.geo) doc["projection_origin"] = {env.geo->origin().lon_deg, env.geo->origin().lat_deg};
  return doc.dump(1) + "\n";
}

RawEnvironment read_environment(const std::string& path) {
  return parse_environment(read_file(path), path);
}

}  // namespace diffeomap::formats
