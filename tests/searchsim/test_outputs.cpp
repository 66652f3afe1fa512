// searchsim's files for other tools (samples/searchsim/outputs.hpp, video.hpp): the GeoJSON parses
// as RFC 7946 with its LineStrings inside the region, the KML parses (Python's XML parser) with one
// LineString per UAV, the QGroundControl plans carry the structure QGroundControl reads, and
// `run --video` writes a GIF with a frame every 5 steps and the last (read back with giflib).
// The lon/lat paths run through a test converter (equirectangular around Zürich), since the
// projection of geographic maps is not these writers' business.
#include <catch2/catch.hpp>

#include <gif_lib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>

#include "../common/cli_run.hpp"
#include "diffeomap/formats/scenario.hpp"
#include "mapcache.hpp"
#include "outputs.hpp"
#include "report.hpp"
#include "sim.hpp"
#include "video.hpp"
#include "../common/test_output.hpp"

using namespace searchsim;
namespace fs = std::filesystem;
using diffeomap::test::quoted;
using nlohmann::json;

namespace {

const std::string kTiny = std::string(DIFFEOMAP_TEST_DATA) + "/scenarios/tiny.json";

/// A traced 40 s run of the cooperative search on the tiny world (φ = identity), seed 1.
struct TinyRun {
  std::unique_ptr<World> world;
  RunResult run;
};

TinyRun tiny_run() {
  const auto s = diffeomap::formats::read_scenario(kTiny);
  TinyRun t;
  t.world = make_world(s, load_transform("identity", s.environment_path), "");
  RunOptions opt;
  opt.trace = true;
  opt.horizon_s = 40;
  opt.stop_when_all_found = false;
  t.run = run_once(*t.world, AlgorithmKind::coverage, 1, opt);
  return t;
}

// The test converter: equirectangular around (lon0, lat0), exact inverse, metres from the unit.
constexpr double kLon0Deg = 8.54, kLat0Deg = 47.37;
constexpr double kEarthRadiusM = 6371008.8;  // mean radius
constexpr double kDeg = M_PI / 180.0;

OutputCoordinates equirectangular(double metres_per_unit) {
  return {[metres_per_unit](const Point2& p) {
            return Point2(kLon0Deg + p.x() * metres_per_unit / (kEarthRadiusM * std::cos(kLat0Deg * kDeg)) / kDeg,
                          kLat0Deg + p.y() * metres_per_unit / kEarthRadiusM / kDeg);
          },
          true};
}

Point2 from_equirectangular(const Point2& lonlat, double metres_per_unit) {
  return Point2((lonlat.x() - kLon0Deg) * kDeg * kEarthRadiusM * std::cos(kLat0Deg * kDeg) / metres_per_unit,
                (lonlat.y() - kLat0Deg) * kDeg * kEarthRadiusM / metres_per_unit);
}

/// An open ring from a closed GeoJSON ring (checks that it is closed).
Ring open_ring(const json& ring) {
  REQUIRE(ring.size() >= 4);
  REQUIRE(ring.front() == ring.back());
  Ring r;
  for (size_t k = 0; k + 1 < ring.size(); ++k) r.emplace_back(ring[k][0].get<double>(), ring[k][1].get<double>());
  return r;
}

/// The features of a collection by their "role" property.
std::vector<json> with_role(const json& fc, const std::string& role) {
  std::vector<json> out;
  for (const json& f : fc["features"])
    if (f["properties"]["role"] == role) out.push_back(f);
  return out;
}

/// Checks a written FeatureCollection against RFC 7946 and the run: every feature a Feature with
/// properties and a geometry; a Polygon for the region and each obstacle, a LineString of the
/// flown path per UAV, a Point per target; every LineString position inside the region (or within
/// `edge_tolerance` of its boundary, in the file's unit) and outside every obstacle's interior.
void check_geojson(const json& fc, const World& world, const RunResult& run, const std::string& units,
                   double edge_tolerance) {
  REQUIRE(fc["type"] == "FeatureCollection");
  CHECK(fc["units"] == units);
  for (const json& f : fc["features"]) {
    REQUIRE(f["type"] == "Feature");
    REQUIRE(f["properties"].is_object());
    REQUIRE(f["geometry"].is_object());
    CHECK(f["properties"]["units"] == units);
  }
  const auto regions = with_role(fc, "region"), obstacles = with_role(fc, "obstacle");
  const auto lines = with_role(fc, "trajectory"), targets = with_role(fc, "target");
  REQUIRE(regions.size() == 1);
  CHECK(obstacles.size() == world.free.obstacles().size());
  const size_t uavs = run.trace->poses.front().size();
  REQUIRE(lines.size() == uavs);
  CHECK(targets.size() == run.truth.targets.size());
  REQUIRE(regions[0]["geometry"]["type"] == "Polygon");
  const Ring region = open_ring(regions[0]["geometry"]["coordinates"][0]);
  CHECK(ring_area(region) > 0);  // RFC 7946: exterior rings counter-clockwise
  std::vector<Ring> blocks;
  for (const json& o : obstacles) {
    REQUIRE(o["geometry"]["type"] == "Polygon");
    blocks.push_back(open_ring(o["geometry"]["coordinates"][0]));
  }
  std::set<int> uav_ids;
  for (const json& l : lines) {
    REQUIRE(l["geometry"]["type"] == "LineString");
    const json& coords = l["geometry"]["coordinates"];
    CHECK(coords.size() == run.trace->poses.size());
    uav_ids.insert(l["properties"]["uav"].get<int>());
    int outside = 0, in_obstacle = 0;
    for (const json& c : coords) {
      REQUIRE(c.size() == 2);
      const Point2 p(c[0].get<double>(), c[1].get<double>());
      if (!point_in_ring(p, region) && distance_to_ring(p, region) > edge_tolerance) ++outside;
      for (const Ring& b : blocks)
        if (point_in_ring(p, b) && distance_to_ring(p, b) > edge_tolerance) ++in_obstacle;
    }
    CHECK(outside == 0);
    CHECK(in_obstacle == 0);
  }
  CHECK(uav_ids.size() == uavs);
  for (const json& t : targets) {
    REQUIRE(t["geometry"]["type"] == "Point");
    const size_t k = t["properties"]["index"].get<size_t>();
    REQUIRE(k < run.truth.targets.size());
    const bool found = !std::isnan(run.metrics.found_time_s[k]);
    CHECK(t["properties"]["found"] == found);
    CHECK(t["properties"]["found_time_s"].is_null() == !found);
  }
}

}  // namespace

TEST_CASE("douglas_peucker keeps the ends, drops what lies within its tolerance, nothing more",
          "[searchsim][outputs]") {
  CHECK(douglas_peucker({}, 1.0).empty());
  CHECK(douglas_peucker({{1, 1}}, 1.0) == std::vector<size_t>{0});
  CHECK(douglas_peucker({{0, 0}, {5, 0}}, 1.0) == std::vector<size_t>{0, 1});
  // Collinear steps of a straight leg: only the ends; an L: the corner too.
  std::vector<Point2> straight, ell;
  for (int k = 0; k <= 20; ++k) straight.emplace_back(0.1 * k, 0.05 * k);
  CHECK(douglas_peucker(straight, 1e-9) == std::vector<size_t>{0, 20});
  for (int k = 0; k <= 10; ++k) ell.emplace_back(k, 0);
  for (int k = 1; k <= 10; ++k) ell.emplace_back(10, k);
  CHECK(douglas_peucker(ell, 0.01) == std::vector<size_t>{0, 10, 20});
  // Property (random turn-limited walks, seed 5): every dropped vertex lies within the tolerance of
  // the kept segment spanning it, and a tolerance of 0 drops only exactly collinear vertices.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> turn(-1.0, 1.0);
  for (int walk = 0; walk < 50; ++walk) {
    std::vector<Point2> path{{0, 0}};
    double heading = 0.0;
    for (int k = 0; k < 300; ++k) {
      heading += turn(rng);
      path.push_back(path.back() + Vector2(std::cos(heading), std::sin(heading)));
    }
    const double tolerance = 0.5 + walk * 0.1;
    const auto kept = douglas_peucker(path, tolerance);
    REQUIRE(kept.front() == 0);
    REQUIRE(kept.back() == path.size() - 1);
    for (size_t s = 0; s + 1 < kept.size(); ++s) {
      REQUIRE(kept[s] < kept[s + 1]);
      for (size_t k = kept[s] + 1; k < kept[s + 1]; ++k)
        CHECK(point_segment_distance(path[k], path[kept[s]], path[kept[s + 1]]) <= tolerance);
    }
    CHECK(kept.size() < path.size());
    CHECK(douglas_peucker(path, 0.0).size() == path.size());
  }
}

TEST_CASE("trajectories.geojson: RFC 7946 structure, LineStrings inside the region, planar and lon/lat",
          "[searchsim][outputs]") {
  const TinyRun t = tiny_run();
  REQUIRE(t.run.metrics.incursions == 0);
  const double diameter = t.world->free.diameter();
  SECTION("planar: the environment's km") {
    const json fc = json::parse(trajectories_geojson(*t.world, t.run, OutputCoordinates::planar()).dump());
    check_geojson(fc, *t.world, t.run, "km", 1e-9 * diameter);
    // The planar coordinates are the trace's.
    const auto lines = with_role(fc, "trajectory");
    const Point2 start = t.run.trace->poses[0][0].position;
    CHECK(lines[0]["geometry"]["coordinates"][0] == json::array({start.x(), start.y()}));
  }
  SECTION("geographic: lon/lat through the converter") {
    const double m_per_unit = 1000.0 * t.world->scenario.km_per_unit();
    const json fc = json::parse(trajectories_geojson(*t.world, t.run, equirectangular(m_per_unit)).dump());
    // Edge tolerance: 1 mm in degrees of latitude (the converter is affine, so containment is
    // exact up to rounding).
    check_geojson(fc, *t.world, t.run, "deg", 1e-3 / kEarthRadiusM / kDeg);
    for (const json& f : fc["features"])
      if (f["geometry"]["type"] == "Point") {
        const double lon = f["geometry"]["coordinates"][0], lat = f["geometry"]["coordinates"][1];
        CHECK(std::abs(lon - kLon0Deg) < 0.1);  // a 2 km world near the origin
        CHECK(std::abs(lat - kLat0Deg) < 0.1);
      }
    // Back through the inverse: the UAVs' positions to 1e-9 km.
    const auto lines = with_role(fc, "trajectory");
    for (size_t i = 0; i < lines.size(); ++i) {
      const size_t uav = lines[i]["properties"]["uav"].get<size_t>();
      const json& c = lines[i]["geometry"]["coordinates"];
      for (size_t k = 0; k < c.size(); k += 7) {
        const Point2 back = from_equirectangular({c[k][0].get<double>(), c[k][1].get<double>()}, m_per_unit);
        CHECK((back - t.run.trace->poses[k][uav].position).norm() < 1e-9);
      }
    }
  }
}

#ifdef DIFFEOMAP_PYTHON3
TEST_CASE("trajectories.kml parses (Python's XML parser) with one LineString per UAV", "[searchsim][outputs]") {
  TinyRun t = tiny_run();
  // Every XML special character in the one free-text field that reaches the file.
  t.world->scenario.name = "tiny <&> \"quoted\" 'x'";
  const fs::path dir = diffeomap::test::output_dir() / "searchsim_kml";
  fs::create_directories(dir);
  const std::vector<OutputCoordinates> frames{OutputCoordinates::planar(), equirectangular(1000.0)};
  std::string files;
  for (size_t f = 0; f < frames.size(); ++f) {
    const fs::path kml = dir / (frames[f].geographic ? "lonlat.kml" : "planar.kml");
    write_text_atomically(kml.string(), trajectories_kml(*t.world, t.run, frames[f]));
    files += " " + quoted(kml);
  }
  // One interpreter for both files: its start-up is most of this test's time.
  const auto r = diffeomap::test::run_captured(
      DIFFEOMAP_PYTHON3, quoted(fs::path(DIFFEOMAP_TESTS_DIR) / "searchsim" / "kml_summary.py") + files, dir);
  REQUIRE(r.code == 0);
  const json summaries = json::parse(r.out);
  REQUIRE(summaries.size() == frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    const OutputCoordinates& coords = frames[f];
    INFO((coords.geographic ? "lon/lat" : "planar"));
    const json& s = summaries[f];
    CHECK(s["root"] == "{http://www.opengis.net/kml/2.2}kml");
    CHECK(s["name"] == t.world->scenario.name + " coverage seed 1");
    const size_t uavs = t.run.trace->poses.front().size();
    REQUIRE(s["lines"].size() == uavs);
    std::set<std::string> ids;
    for (const json& l : s["lines"]) {
      const size_t uav = std::stoul(l["uav"].get<std::string>());
      ids.insert(l["uav"].get<std::string>());
      REQUIRE(uav < uavs);
      REQUIRE(l["coordinates"].size() == t.run.trace->poses.size());
      for (size_t k = 0; k < l["coordinates"].size(); ++k) {
        const Point2 want = coords.to_output(t.run.trace->poses[k][uav].position);
        CHECK(l["coordinates"][k][0].get<double>() == Approx(want.x()).epsilon(1e-11));
        CHECK(l["coordinates"][k][1].get<double>() == Approx(want.y()).epsilon(1e-11));
      }
    }
    CHECK(ids.size() == uavs);
    CHECK(s["points"].size() == t.run.truth.targets.size());
    CHECK(s["polygons"].size() == 1 + t.world->free.obstacles().size());
  }
}
#endif

TEST_CASE("the .plan files carry QGroundControl's structure and replay the flown path within tolerance",
          "[searchsim][outputs]") {
  const TinyRun t = tiny_run();
  const double m_per_unit = 1000.0 * t.world->scenario.km_per_unit();
  const OutputCoordinates coords = equirectangular(m_per_unit);
  const size_t uavs = t.run.trace->poses.front().size();
  for (size_t uav = 0; uav < uavs; ++uav) {
    INFO("uav " << uav);
    const json plan = json::parse(uav_plan(*t.world, t.run, uav, coords).dump());
    CHECK(plan["fileType"] == "Plan");
    CHECK(plan["version"] == 1);
    CHECK(plan["groundStation"].is_string());
    const json& mission = plan["mission"];
    CHECK(mission["version"] == 2);
    CHECK(mission["firmwareType"].is_number_integer());
    CHECK(mission["vehicleType"].is_number_integer());
    CHECK(mission["cruiseSpeed"].get<double>() == Approx(100.0));  // 0.1 km/s
    CHECK(mission["hoverSpeed"].is_number());
    REQUIRE(mission["plannedHomePosition"].size() == 3);  // [lat, lon, alt]
    const Point2 start = coords.to_output(t.run.trace->poses[0][uav].position);
    CHECK(mission["plannedHomePosition"][0].get<double>() == Approx(start.y()));
    CHECK(mission["plannedHomePosition"][1].get<double>() == Approx(start.x()));
    CHECK(plan["geoFence"]["version"] == 2);
    CHECK(plan["rallyPoints"]["version"] == 2);
    const json& items = mission["items"];
    REQUIRE(items.size() >= 2);
    std::vector<Point2> waypoints;  // back in the environment's frame
    for (size_t k = 0; k < items.size(); ++k) {
      const json& it = items[k];
      CHECK(it["type"] == "SimpleItem");
      CHECK(it["autoContinue"] == true);
      CHECK(it["command"] == (k == 0 ? 22 : 16));  // NAV_TAKEOFF, then NAV_WAYPOINT
      CHECK(it["doJumpId"] == k + 1);
      CHECK(it["frame"] == 3);                     // MAV_FRAME_GLOBAL_RELATIVE_ALT
      REQUIRE(it["params"].size() == 7);
      CHECK(it["params"][6].get<double>() == Approx(t.world->scenario.height_m));
      // A fixed wing's takeoff climbs at QGroundControl's default minimum pitch; waypoints hold 0.
      CHECK(it["params"][0].get<double>() == (k == 0 ? 15.0 : 0.0));
      waypoints.push_back(
          from_equirectangular({it["params"][5].get<double>(), it["params"][4].get<double>()}, m_per_unit));
    }
    // The mission is decimated, and every flown position lies within the tolerance of the
    // waypoint polyline (takeoff point included): the replay is the flown path.
    CHECK(items.size() < t.run.trace->poses.size());
    const double tolerance = kPlanToleranceM / m_per_unit;
    for (const auto& step : t.run.trace->poses) {
      double nearest = 1e300;
      for (size_t w = 0; w + 1 < waypoints.size(); ++w)
        nearest = std::min(nearest, point_segment_distance(step[uav].position, waypoints[w], waypoints[w + 1]));
      CHECK(nearest <= tolerance * (1 + 1e-9));
    }
  }
}

TEST_CASE("run --out --video: GeoJSON, KML and a GIF with a frame every 5 steps and the last, an MP4 with ffmpeg",
          "[searchsim][outputs][video]") {
  const fs::path dir = diffeomap::test::output_dir() / "searchsim_video";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // 23 steps: frames at steps 0, 5, 10, 15, 20 and 23. No ffmpeg on this PATH: the GIF only.
  const std::string args = "PATH=/nonexistent " + quoted(SEARCHSIM_EXE) + " run " + quoted(kTiny) +
                           " --map identity --horizon 23 --full --json --video --out " + quoted(dir / "out");
  const auto r = diffeomap::test::run_captured("/usr/bin/env", args, dir);
  REQUIRE(r.code == 0);
  CHECK(r.err == "searchsim: note: ffmpeg is not on the PATH: wrote the GIF only\n");
  const json m = json::parse(r.out);
  CHECK(m["steps"] == 23);
  CHECK(m["video"]["frames"] == 6);
  CHECK(m["video"]["mp4"].is_null());
  const fs::path base = dir / "out" / "tiny_coverage";
  int error = 0;
  GifFileType* gif = DGifOpenFileName((base.string() + "_video.gif").c_str(), &error);
  REQUIRE(gif != nullptr);
  REQUIRE(DGifSlurp(gif) == GIF_OK);
  CHECK(gif->ImageCount == 6);
  CHECK(gif->SWidth == kVideoSidePx);
  CHECK(gif->SHeight == kVideoSidePx);
  GraphicsControlBlock gcb{};
  REQUIRE(DGifSavedExtensionToGCB(gif, 0, &gcb) == GIF_OK);
  CHECK(gcb.DelayTime == 100 / kVideoFramesPerSecond);
  DGifCloseFile(gif, &error);
  const json fc = json::parse(diffeomap::test::slurp(base.string() + "_trajectories.geojson"));
  CHECK(with_role(fc, "trajectory").size() == 2);
  CHECK(fs::file_size(base.string() + "_trajectories.kml") > 0);
  CHECK(m["exports"].size() == 2);  // planar: no .plan
  for (const auto& e : fs::directory_iterator(dir / "out")) {
    CHECK(e.path().extension() != ".plan");
    CHECK(e.path().string().find(".tmp") == std::string::npos);  // no temporary left behind
    CHECK(e.path().extension() != ".mp4");
  }
  // An ffmpeg that fails at once (it reads nothing: searchsim's writes then meet a closed pipe,
  // which must not kill it): a note, the GIF, no MP4 and no temporary.
  {
    const fs::path fake = dir / "fake-bin";
    fs::create_directories(fake);
    std::ofstream(fake / "ffmpeg") << "#!/bin/sh\nexit 3\n";
    fs::permissions(fake / "ffmpeg", fs::perms::owner_all);
    const auto failed = diffeomap::test::run_captured(
        "/usr/bin/env",
        "PATH=" + quoted(fake) + " " + quoted(SEARCHSIM_EXE) + " run " + quoted(kTiny) +
            " --map identity --horizon 23 --full --json --video --out " + quoted(dir / "failed"),
        dir);
    REQUIRE(failed.code == 0);
    const std::string mp4 = (dir / "failed" / "tiny_coverage_video.mp4").string();
    CHECK(failed.err == "searchsim: note: ffmpeg failed: no MP4 written (" + mp4 + ")\n");
    CHECK(json::parse(failed.out)["video"]["frames"] == 6);
    CHECK(!fs::exists(mp4));
    CHECK(fs::exists(dir / "failed" / "tiny_coverage_video.gif"));
    for (const auto& e : fs::directory_iterator(dir / "failed"))
      CHECK(e.path().string().find(".tmp") == std::string::npos);
  }
  // An output folder that cannot be made (below a file): one line, exit 1, no internal error.
  {
    std::ofstream(dir / "a-file") << "x";
    const auto bad = diffeomap::test::run_captured(
        SEARCHSIM_EXE, "run " + quoted(kTiny) + " --map identity --video --out " + quoted(dir / "a-file" / "sub"), dir);
    CHECK(bad.code == 1);
    CHECK(bad.err == "searchsim: " + (dir / "a-file" / "sub").string() + ": cannot create the output folder (" +
                         std::make_error_code(std::errc::not_a_directory).message() + ")\n");
  }
  // With ffmpeg (when this machine has it; CI need not): the MP4 too, an ISO media file.
  if (const auto ffmpeg = find_program("ffmpeg")) {
    const std::string with = quoted(SEARCHSIM_EXE) + " run " + quoted(kTiny) +
                             " --map identity --horizon 10 --full --json --video --out " + quoted(dir / "mp4");
    const auto r2 = diffeomap::test::run_captured("/usr/bin/env", with, dir);
    REQUIRE(r2.code == 0);
    const json m2 = json::parse(r2.out);
    CHECK(m2["video"]["frames"] == 3);
    REQUIRE(m2["video"]["mp4"].is_string());
    const std::string mp4 = diffeomap::test::slurp(m2["video"]["mp4"].get<std::string>());
    REQUIRE(mp4.size() > 12);
    CHECK(mp4.substr(4, 4) == "ftyp");
  } else {
    WARN("ffmpeg is not on the PATH: the MP4 half of this test did not run");
  }
}
