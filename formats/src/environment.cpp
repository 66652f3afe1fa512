// Environment files: the checks every reader shares, the projection of geographic files and the
// registry of readers (one file each: environment_geojson.cpp, environment_wkt.cpp). Structural
// and numeric checks only; geometry is validated by mapcompiler::normalize_environment.
#include "diffeomap/formats/environment.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"
#include "environment_readers.hpp"

namespace diffeomap::formats {

const char* to_string(Units units) { return units == Units::km ? "km" : "m"; }

std::string SourceRing::where() const {
  std::ostringstream s;
  s << "feature " << feature;
  if (polygon > 0) s << " polygon " << polygon;
  s << " ring " << ring;
  return s.str();
}

namespace detail {

std::string fmt_point(const Point2& p) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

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

// ------------------------------------------------------------------------------ geographic

namespace {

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

}  // namespace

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

}  // namespace detail

namespace {

using nlohmann::json;

/// The environment formats, tried in this order; the first that recognises a text reads it.
const detail::EnvironmentReader* const kReaders[] = {
    &detail::kGeoJsonReader,
    &detail::kWktReader,
};

}  // namespace

RawEnvironment parse_environment(const std::string& text, const std::string& path) {
  // A UTF-8 byte order mark (as some editors write) is skipped; byte offsets still count it.
  const size_t bom = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  size_t first = bom;
  while (first < text.size() && std::isspace(static_cast<unsigned char>(text[first]))) ++first;
  if (first == text.size()) throw Error(path + ": file is empty");
  for (const detail::EnvironmentReader* reader : kReaders)
    if (reader->recognises(text, first)) return reader->read(text, first, path);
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
  json region_props = {{"role", "region"}};
  if (env.prepared_for_height_m) {
    region_props["prepared_for_height_m"] = *env.prepared_for_height_m;
    region_props["prepared_vertical_margin_m"] = env.prepared.vertical_margin_m;
    region_props["prepared_dropped_heights_m"] = env.prepared.dropped_heights_m;
  }
  features.push_back({{"type", "Feature"},
                      {"properties", region_props},
                      {"geometry", {{"type", "Polygon"}, {"coordinates", ring_json(file_ring(env.region))}}}});
  for (const auto& o : env.obstacles) {
    json props = {{"role", "obstacle"}, {"source_features", o.features}};
    if (!o.name.empty()) props["name"] = o.name;
    if (o.height_m) props["height_m"] = *o.height_m;
    features.push_back({{"type", "Feature"},
                        {"properties", props},
                        {"geometry", {{"type", "Polygon"}, {"coordinates", ring_json(file_ring(o.ring))}}}});
  }
  json doc = {{"type", "FeatureCollection"}, {"units", env.geo ? "deg" : to_string(env.units)}, {"features", features}};
  if (env.geo) doc["projection_origin"] = {env.geo->origin().lon_deg, env.geo->origin().lat_deg};
  return doc.dump(1) + "\n";
}

RawEnvironment read_environment(const std::string& path) {
  const std::string bytes = read_file(path);
  RawEnvironment raw = parse_environment(bytes, path);
  raw.source_hash = content_hash(bytes);
  return raw;
}

}  // namespace diffeomap::formats
