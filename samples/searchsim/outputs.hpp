#pragma once
/// @file outputs.hpp
/// Files of a run that other tools open (`searchsim run --out DIR`): the flown paths, the targets,
/// the region and the obstacles as GeoJSON (RFC 7946) and KML 2.2, and for geographic maps one
/// QGroundControl mission (.plan) per UAV replaying its flown path. Every writer takes the
/// coordinate conversion as a parameter (OutputCoordinates), so that the same code writes the
/// planar frame and lon/lat.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim.hpp"

namespace searchsim {

/// How the writers turn the environment's planar coordinates into the files' coordinates.
struct OutputCoordinates {
  /// Environment frame (the scenario's unit) → output: (lon_deg, lat_deg) when `geographic`,
  /// else the planar coordinates unchanged.
  std::function<Point2(const Point2&)> to_output;
  /// True when to_output gives WGS84 longitude and latitude in degrees.
  bool geographic = false;
  /// The identity: planar files in the environment's unit.
  static OutputCoordinates planar();
};

/// Douglas–Peucker tolerance of the .plan waypoints, metres: the replayed path stays within this
/// of the flown one. Small against the field of view (73–273 m ahead, 164 m wide with Table 1),
/// so that the replay sees what the run saw, while straight and gently curved legs shed their
/// one-vertex-per-step detail.
inline constexpr double kPlanToleranceM = 10.0;

/// Indices of the vertices Douglas–Peucker keeps of a polyline: the first and the last always, and
/// between two kept vertices every vertex lies within `tolerance` of the segment joining them.
/// @param path the polyline (any unit); @param tolerance in the path's unit (≥ 0)
/// @return increasing indices into `path` (empty for an empty path)
std::vector<size_t> douglas_peucker(const std::vector<Point2>& path, double tolerance);

/// The run as a GeoJSON FeatureCollection (RFC 7946: [x, y] = [lon, lat] when geographic):
/// one Polygon for the region (properties role "region") and one per obstacle (role
/// "obstacle", index), one LineString per UAV with its flown path (role "trajectory", uav,
/// positions (one per step), t_end_s, length_m), one Point per target (role "target",
/// index, found, found_time_s or null). Every feature's properties and the collection carry
/// "units": "deg" when geographic, else the environment's unit ("km" or "m").
/// @pre run.trace (a traced run)
nlohmann::json trajectories_geojson(const World& world, const RunResult& run, const OutputCoordinates& coords);

/// The same as a KML 2.2 document: a Folder of one Placemark LineString per UAV (its flown
/// path), a Folder of target Placemark Points, and a Folder with the region and the obstacles as
/// Polygons. KML coordinates are lon,lat: planar files carry the environment's coordinates.
/// @pre run.trace
std::string trajectories_kml(const World& world, const RunResult& run, const OutputCoordinates& coords);

/// One QGroundControl plan (fileType "Plan", version 1; mission version 2) replaying UAV `uav`'s
/// flown path: a takeoff (MAV_CMD_NAV_TAKEOFF, 22) at its start, then one MAV_CMD_NAV_WAYPOINT
/// (16) per Douglas–Peucker vertex of the path (kPlanToleranceM), all at the scenario's flight
/// height uavs.height_m in MAV_FRAME_GLOBAL_RELATIVE_ALT (3); cruise speed v_max; home at the
/// start, altitude 0 (unknown terrain: QGroundControl shows it relative).
/// @pre coords.geographic and run.trace; uav < number of UAVs
nlohmann::json uav_plan(const World& world, const RunResult& run, size_t uav, const OutputCoordinates& coords);

/// Replaces the five XML special characters by their entities.
std::string xml_escape(const std::string& text);

}  // namespace searchsim
