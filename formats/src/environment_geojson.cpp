// GeoJSON environment files (RFC 7946 with the "units", "role" and "projection_origin"
// extensions of docs/formats.md), read with nlohmann-json.
#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/text.hpp"
#include "environment_readers.hpp"
#include "json_text.hpp"

namespace diffeomap::formats::detail {

namespace {

using nlohmann::json;

struct GeoReader {
  std::string path;
  RawEnvironment env;
  bool have_region = false;
  int region_feature = -1;
  bool geographic = false;              ///< lon/lat file ("deg" or no "units")
  std::optional<LonLat> origin_given;   ///< "projection_origin", as validate -o writes it
  std::vector<std::string> holes;       ///< obstacles with holes: "feature F ring R at X, Y"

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
        std::optional<double> prepared_for, height;
        PreparedHeights prepared;
        if (auto p = feat.find("properties"); p != feat.end() && p->is_object()) {
          if (auto r = p->find("role"); r != p->end() && r->is_string()) role = *r;
          if (auto n = p->find("name"); n != p->end() && n->is_string()) name = *n;
          auto number = [&](const char* key) -> std::optional<double> {
            const auto h = p->find(key);
            return h != p->end() && h->is_number() ? std::optional<double>(h->get<double>()) : std::nullopt;
          };
          prepared_for = number("prepared_for_height_m");
          height = number("height_m");
          prepared.vertical_margin_m = number("prepared_vertical_margin_m").value_or(0.0);
          if (auto d = p->find("prepared_dropped_heights_m"); d != p->end() && d->is_array())
            for (const auto& x : *d)
              if (x.is_number()) prepared.dropped_heights_m.push_back(x.get<double>());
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
          env.prepared_for_height_m = prepared_for;
          env.prepared = prepared;
        } else {
          for (const auto& poly : polys) {
            if (poly.size() > 1) {  // every one is listed at the end
              std::ostringstream at;
              at.precision(10);
              at << poly[1].where() << " at " << (geographic ? "lon/lat " : "") << poly[1].points[0].x() << ", "
                 << poly[1].points[0].y();
              holes.push_back(at.str());
            }
            env.obstacles.push_back(poly[0]);
            env.obstacles.back().height_m = height;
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
    if (!holes.empty()) {
      std::string m = path + ": " + holes.front() +
                      ": an obstacle with a hole encloses unreachable free space (a courtyard); fill the hole "
                      "(mapcompiler prepare fills courtyards) or split the obstacle";
      throw Error(with_listing(m, holes, "holes"));
    }
    if (!have_region) {
      throw Error(path + ": no region (a feature with properties.role = \"region\" is required)");
    }
  }
};

/// JSON: a text that opens an object or an array, or one of JSON's literals (a file holding
/// `null` or `true` is JSON, whose reader says what is wrong with it, not WKT).
bool recognises_geojson(const std::string& text, std::size_t first) {
  if (text[first] == '{' || text[first] == '[') return true;
  for (const char* literal : {"null", "true", "false"}) {
    const std::size_t n = std::char_traits<char>::length(literal);
    if (text.compare(first, n, literal) == 0 &&
        (first + n == text.size() || !std::isalnum(static_cast<unsigned char>(text[first + n]))))
      return true;
  }
  return false;
}

RawEnvironment read_geojson(const std::string& text, std::size_t /*first*/, const std::string& path) {
  const json doc = parse_json_text(text, path);
  GeoReader reader{path, {}, false, -1, false, std::nullopt, {}};
  reader.env.path = path;
  reader.read(doc);
  if (reader.geographic) project_to_local(reader.env, reader.origin_given);
  return reader.env;
}

}  // namespace

const EnvironmentReader kGeoJsonReader{recognises_geojson, read_geojson};

}  // namespace diffeomap::formats::detail
