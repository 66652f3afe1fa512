// GeoJSON, KML and QGroundControl plans of a run (see outputs.hpp).
#include "outputs.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/text.hpp"
#include "render.hpp"

namespace searchsim {

using nlohmann::json;

OutputCoordinates OutputCoordinates::planar() {
  return OutputCoordinates{[](const Point2& p) { return p; }, false};
}

std::vector<size_t> douglas_peucker(const std::vector<Point2>& path, double tolerance) {
  DIFFEOMAP_ASSERT(tolerance >= 0.0, "negative tolerance");
  std::vector<size_t> kept;
  if (path.empty()) return kept;
  std::vector<std::uint8_t> keep(path.size(), 0);
  keep.front() = keep.back() = 1;
  // An explicit stack of [first, last] spans: a path of thousands of steps must not recurse.
  std::vector<std::pair<size_t, size_t>> spans;
  if (path.size() > 2) spans.push_back({0, path.size() - 1});
  while (!spans.empty()) {
    const auto [first, last] = spans.back();
    spans.pop_back();
    double worst = -1.0;
    size_t at = first;
    for (size_t k = first + 1; k < last; ++k) {
      const double d = point_segment_distance(path[k], path[first], path[last]);
      if (d > worst) {
        worst = d;
        at = k;
      }
    }
    if (worst <= tolerance) continue;
    keep[at] = 1;
    if (at - first > 1) spans.push_back({first, at});
    if (last - at > 1) spans.push_back({at, last});
  }
  for (size_t k = 0; k < path.size(); ++k)
    if (keep[k]) kept.push_back(k);
  return kept;
}

std::string xml_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

/// The flown path of UAV `uav`: its position at every traced step (environment frame).
std::vector<Point2> flown_path(const Trace& tr, size_t uav) {
  std::vector<Point2> path;
  path.reserve(tr.poses.size());
  for (const auto& step : tr.poses) path.push_back(step[uav].position);
  return path;
}

size_t uav_count(const RunResult& run) {
  DIFFEOMAP_ASSERT(run.trace.has_value() && !run.trace->poses.empty(), "the outputs need a traced run");
  return run.trace->poses.front().size();
}

double path_length(const std::vector<Point2>& path) {
  double length = 0.0;
  for (size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

/// "deg" for lon/lat files, else the environment's unit.
std::string units_of(const World& world, const OutputCoordinates& coords) {
  return coords.geographic ? "deg" : diffeomap::formats::to_string(world.scenario.units);
}

double metres_per_unit(const World& world) { return world.scenario.km_per_unit() * 1000.0; }

json position(const OutputCoordinates& coords, const Point2& p) {
  const Point2 q = coords.to_output(p);
  return json::array({q.x(), q.y()});
}

/// A closed GeoJSON linear ring, counter-clockwise as RFC 7946 asks of exterior rings (the free
/// space stores its rings CCW; lon/lat keeps the orientation of an east-north frame).
json closed_ring(const OutputCoordinates& coords, const Ring& ring) {
  json r = json::array();
  for (const Point2& p : ring) r.push_back(position(coords, p));
  if (!ring.empty()) r.push_back(position(coords, ring.front()));
  return r;
}

/// Per target: the time it was found, NaN while not found.
double found_time(const RunResult& run, size_t k) {
  return k < run.metrics.found_time_s.size() ? run.metrics.found_time_s[k] : std::nan("");
}

json feature(json geometry, json properties) {
  return {{"type", "Feature"}, {"properties", std::move(properties)}, {"geometry", std::move(geometry)}};
}

}  // namespace

json trajectories_geojson(const World& world, const RunResult& run, const OutputCoordinates& coords) {
  const size_t uavs = uav_count(run);
  const Trace& tr = *run.trace;
  const std::string units = units_of(world, coords);
  json features = json::array();
  features.push_back(feature({{"type", "Polygon"}, {"coordinates", {closed_ring(coords, world.free.region())}}},
                             {{"role", "region"}, {"units", units}}));
  for (size_t o = 0; o < world.free.obstacles().size(); ++o)
    features.push_back(
        feature({{"type", "Polygon"}, {"coordinates", {closed_ring(coords, world.free.obstacles()[o])}}},
                {{"role", "obstacle"}, {"index", o}, {"units", units}}));
  for (size_t i = 0; i < uavs; ++i) {
    const std::vector<Point2> path = flown_path(tr, i);
    json line = json::array();
    for (const Point2& p : path) line.push_back(position(coords, p));
    if (line.size() == 1) line.push_back(line.front());  // RFC 7946: two or more positions
    features.push_back(feature({{"type", "LineString"}, {"coordinates", line}},
                               {{"role", "trajectory"},
                                {"uav", i},
                                {"positions", path.size()},
                                {"t_end_s", tr.t_s.back()},
                                {"length_m", path_length(path) * metres_per_unit(world)},
                                {"units", units}}));
  }
  for (size_t k = 0; k < run.truth.targets.size(); ++k) {
    const double t = found_time(run, k);
    features.push_back(feature({{"type", "Point"}, {"coordinates", position(coords, run.truth.targets[k])}},
                               {{"role", "target"},
                                {"index", k},
                                {"found", !std::isnan(t)},
                                {"found_time_s", std::isnan(t) ? json(nullptr) : json(t)},
                                {"units", units}}));
  }
  return {{"type", "FeatureCollection"},
          {"name", world.scenario.name + " " + to_string(run.algorithm) + " seed " + std::to_string(run.seed)},
          {"units", units},
          {"features", features}};
}

namespace {

/// "x,y x,y ..." of KML, 12 significant digits (0.1 mm in degrees).
std::string kml_coordinates(const OutputCoordinates& coords, const std::vector<Point2>& points) {
  std::string out;
  for (size_t k = 0; k < points.size(); ++k) {
    const Point2 q = coords.to_output(points[k]);
    if (k) out += ' ';
    out += diffeomap::printf_string("%.12g,%.12g", q.x(), q.y());
  }
  return out;
}

/// A KML colour, aabbggrr, from UAV i's picture colour.
std::string kml_colour(int i) {
  const auto c = uav_rgb(i);
  auto byte = [](double v) { return static_cast<int>(std::lround(std::clamp(v, 0.0, 1.0) * 255)); };
  return diffeomap::printf_string("ff%02x%02x%02x", byte(c[2]), byte(c[1]), byte(c[0]));
}

std::string kml_data(const std::string& name, const std::string& value) {
  return "<Data name=\"" + xml_escape(name) + "\"><value>" + xml_escape(value) + "</value></Data>";
}

std::string kml_polygon(const std::string& name, const std::string& style, const OutputCoordinates& coords,
                        const Ring& ring) {
  std::vector<Point2> closed(ring.begin(), ring.end());
  if (!ring.empty()) closed.push_back(ring.front());
  return "      <Placemark><name>" + xml_escape(name) + "</name><styleUrl>#" + style +
         "</styleUrl><Polygon><outerBoundaryIs><LinearRing><coordinates>" + kml_coordinates(coords, closed) +
         "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>\n";
}

}  // namespace

std::string trajectories_kml(const World& world, const RunResult& run, const OutputCoordinates& coords) {
  const size_t uavs = uav_count(run);
  const Trace& tr = *run.trace;
  const std::string title =
      world.scenario.name + " " + to_string(run.algorithm) + " seed " + std::to_string(run.seed);
  std::ostringstream os;
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n"
     << "  <Document>\n"
     << "    <name>" << xml_escape(title) << "</name>\n"
     << "    <description>"
     << xml_escape(coords.geographic ? "searchsim run, WGS84 longitude and latitude"
                                     : "searchsim run, planar coordinates in " +
                                           units_of(world, coords) + " (not lon/lat)")
     << "</description>\n";
  for (size_t i = 0; i < uavs; ++i)
    os << "    <Style id=\"uav" << i << "\"><LineStyle><color>" << kml_colour(static_cast<int>(i))
       << "</color><width>2</width></LineStyle></Style>\n";
  os << "    <Style id=\"region\"><LineStyle><color>ff000000</color><width>2</width></LineStyle>"
        "<PolyStyle><fill>0</fill></PolyStyle></Style>\n"
     << "    <Style id=\"obstacle\"><LineStyle><color>ff333333</color><width>1</width></LineStyle>"
        "<PolyStyle><color>b08c8c8c</color></PolyStyle></Style>\n";
  os << "    <Folder><name>Trajectories</name>\n";
  for (size_t i = 0; i < uavs; ++i) {
    std::vector<Point2> path = flown_path(tr, i);
    if (path.size() == 1) path.push_back(path.front());  // a LineString needs two coordinates
    os << "      <Placemark><name>UAV " << i << "</name><styleUrl>#uav" << i << "</styleUrl><ExtendedData>"
       << kml_data("uav", std::to_string(i)) << kml_data("positions", std::to_string(tr.poses.size()))
       << kml_data("t_end_s", diffeomap::printf_string("%g", tr.t_s.back()))
       << "</ExtendedData><LineString><tessellate>1</tessellate><coordinates>" << kml_coordinates(coords, path)
       << "</coordinates></LineString></Placemark>\n";
  }
  os << "    </Folder>\n    <Folder><name>Targets</name>\n";
  for (size_t k = 0; k < run.truth.targets.size(); ++k) {
    const double t = found_time(run, k);
    const std::string name = std::isnan(t) ? "target " + std::to_string(k) + " (not found)"
                                           : diffeomap::printf_string("target %zu (found at %g s)", k, t);
    os << "      <Placemark><name>" << xml_escape(name) << "</name><ExtendedData>"
       << kml_data("index", std::to_string(k)) << kml_data("found", std::isnan(t) ? "false" : "true")
       << (std::isnan(t) ? "" : kml_data("found_time_s", diffeomap::printf_string("%g", t)))
       << "</ExtendedData><Point><coordinates>" << kml_coordinates(coords, {run.truth.targets[k]})
       << "</coordinates></Point></Placemark>\n";
  }
  os << "    </Folder>\n    <Folder><name>Environment</name>\n";
  os << kml_polygon("region", "region", coords, world.free.region());
  for (size_t o = 0; o < world.free.obstacles().size(); ++o)
    os << kml_polygon("obstacle " + std::to_string(o), "obstacle", coords, world.free.obstacles()[o]);
  os << "    </Folder>\n  </Document>\n</kml>\n";
  return os.str();
}

namespace {

// MAVLink numbers the plan uses (common.xml).
constexpr int kMavCmdNavWaypoint = 16;
constexpr int kMavCmdNavTakeoff = 22;
constexpr int kMavFrameGlobalRelativeAlt = 3;
constexpr int kMavAutopilotPx4 = 12;    // MAV_AUTOPILOT_PX4: the firmware QGroundControl plans most
constexpr int kMavTypeFixedWing = 1;    // MAV_TYPE_FIXED_WING: constant speed, bounded turn rate
constexpr int kQgcAltitudeRelative = 1; // QGroundControl's AltitudeMode "relative to launch"
// NAV_TAKEOFF's param 1 for a fixed wing: the minimum climb pitch, QGroundControl's default.
constexpr double kTakeoffPitchDeg = 15.0;

json plan_item(int command, int jump_id, const Point2& lonlat, double altitude_m, double param1 = 0.0) {
  // params: 1-3 the command's own (waypoint: no hold, default acceptance radius, pass through;
  // takeoff: param 1 the minimum pitch), 4 yaw (null = NaN: the autopilot's default heading, as QGroundControl writes it),
  // 5-7 latitude, longitude, altitude.
  return {{"type", "SimpleItem"},
          {"autoContinue", true},
          {"command", command},
          {"doJumpId", jump_id},
          {"frame", kMavFrameGlobalRelativeAlt},
          {"params", {param1, 0, 0, nullptr, lonlat.y(), lonlat.x(), altitude_m}},
          {"Altitude", altitude_m},
          {"AltitudeMode", kQgcAltitudeRelative},
          {"AMSLAltAboveTerrain", nullptr}};
}

}  // namespace

json uav_plan(const World& world, const RunResult& run, size_t uav, const OutputCoordinates& coords) {
  DIFFEOMAP_ASSERT(coords.geographic, "a .plan needs geographic coordinates");
  DIFFEOMAP_ASSERT(uav < uav_count(run), "no such UAV");
  const std::vector<Point2> path = flown_path(*run.trace, uav);
  const double altitude_m = world.scenario.height_m;
  const double speed_m_s = world.scenario.speed * metres_per_unit(world);
  const std::vector<size_t> kept = douglas_peucker(path, kPlanToleranceM / metres_per_unit(world));
  const Point2 home = coords.to_output(path.front());
  json items = json::array();
  int jump_id = 1;
  items.push_back(plan_item(kMavCmdNavTakeoff, jump_id++, home, altitude_m, kTakeoffPitchDeg));
  for (size_t k : kept)
    if (k > 0) items.push_back(plan_item(kMavCmdNavWaypoint, jump_id++, coords.to_output(path[k]), altitude_m));
  return {{"fileType", "Plan"},
          {"version", 1},
          {"groundStation", "Diffeomap searchsim"},  // QGroundControl checks only that it is a string
          {"mission",
           {{"version", 2},
            {"firmwareType", kMavAutopilotPx4},
            {"vehicleType", kMavTypeFixedWing},
            {"cruiseSpeed", speed_m_s},
            {"hoverSpeed", speed_m_s},
            {"globalPlanAltitudeMode", kQgcAltitudeRelative},
            {"plannedHomePosition", {home.y(), home.x(), 0.0}},
            {"items", items}}},
          {"geoFence", {{"version", 2}, {"circles", json::array()}, {"polygons", json::array()}}},
          {"rallyPoints", {{"version", 2}, {"points", json::array()}}}};
}

}  // namespace searchsim
