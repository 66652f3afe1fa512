// Geographic environments through the command line (issue 16): `validate --json` and `-o`, the
// .dmap's frame as runtime::Map::geo() sees it, `query --lonlat`, and refusals.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <string>

#include "../common/cli_run.hpp"
#include "diffeomap/runtime/map.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using nlohmann::json;
using test::quoted;

namespace {

const std::string kBled = std::string(DIFFEOMAP_SAMPLES_DIR) + "/bled.geojson";

/// A scratch folder of this test process below the test output.
std::filesystem::path scratch() {
  const auto dir = diffeomap::test::output_dir() / ("geo_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

test::Run mapcompiler(const std::string& args) { return test::run_captured(DIFFEOMAP_MAPCOMPILER, args, scratch()); }

json validate_json(const std::string& env) {
  const auto r = mapcompiler("validate " + quoted(env) + " --json");
  REQUIRE(r.code == 0);
  return json::parse(r.out);
}

/// Largest distance between corresponding vertices of two rings given as JSON arrays.
double ring_distance(const json& a, const json& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0.0;
  for (size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, std::hypot(a[i][0].get<double>() - b[i][0].get<double>(),
                                       a[i][1].get<double>() - b[i][1].get<double>()));
  return worst;
}

/// Compiles `env` at a small grid into the scratch folder and loads it.
std::shared_ptr<const runtime::Map> compile_small(const std::string& env, const std::string& name) {
  const std::string out = (scratch() / name).string();
  const auto r = mapcompiler("compile " + quoted(env) + " -o " + quoted(out) + " --grid 33 -q");
  INFO(r.err);
  REQUIRE(r.code == 0);
  return runtime::Map::load(out);
}

}  // namespace

TEST_CASE("geo cli: validate --json reports metres, the lon/lat frame, local rings and areas in m^2", "[geo][cli]") {
  const json j = validate_json(kBled);
  CHECK(j.at("units") == "m");
  CHECK(j.at("crs").at("kind") == "lonlat");
  CHECK(j.at("crs").at("projection") == "transverse_mercator");
  CHECK(j.at("crs").at("origin")[0].get<double>() == Approx(14.09325));
  CHECK(j.at("crs").at("origin")[1].get<double>() == Approx(46.36225));
  // 2.5 km x 1.7 km of lake: local coordinates within 1.3 km of the origin, area in m^2.
  for (const auto& p : j.at("region").at("ring")) CHECK(std::abs(p[0].get<double>()) < 1300.0);
  CHECK(j.at("stats").at("region_area").get<double>() == Approx(3.33e6).epsilon(0.01));
  CHECK(j.at("obstacles").size() == 5);
  CHECK(j.at("region").at("ring_lonlat")[0][1].get<double>() == Approx(46.36).margin(0.01));
  // The text form shows both frames.
  const auto text = mapcompiler("validate " + quoted(kBled));
  CHECK_THAT(text.out, Catch::Matchers::Contains("WGS84 lon/lat") && Catch::Matchers::Contains("local:") &&
                           Catch::Matchers::Contains("lon/lat: lon 14.077"));
}

TEST_CASE("geo cli: validate -o of a geographic file writes an environment that reads back to the same map",
          "[geo][cli]") {
  const std::string normalised = (scratch() / "bled.normalised.geojson").string();
  REQUIRE(mapcompiler("validate " + quoted(kBled) + " -o " + quoted(normalised)).code == 0);
  const json a = validate_json(kBled), b = validate_json(normalised);
  CHECK(b.at("crs") == a.at("crs"));
  CHECK(b.at("units") == "m");
  CHECK(ring_distance(a.at("region").at("ring"), b.at("region").at("ring")) < 1e-6);
  REQUIRE(b.at("obstacles").size() == a.at("obstacles").size());
  for (size_t k = 0; k < a.at("obstacles").size(); ++k)
    CHECK(ring_distance(a.at("obstacles")[k].at("ring"), b.at("obstacles")[k].at("ring")) < 1e-6);
  CHECK(b.at("stats").at("free_area").get<double>() == Approx(a.at("stats").at("free_area").get<double>()).epsilon(1e-12));
  // Compiled, both give a map in the same frame with the same geometry.
  const auto ma = compile_small(kBled, "bled_a.dmap"), mb = compile_small(normalised, "bled_b.dmap");
  REQUIRE(ma->geo());
  REQUIRE(mb->geo());
  CHECK(ma->geo()->origin().lon_deg == mb->geo()->origin().lon_deg);
  CHECK(ma->geo()->origin().lat_deg == mb->geo()->origin().lat_deg);
  CHECK(ma->file().stats.area_free == Approx(mb->file().stats.area_free).epsilon(1e-12));
  CHECK(ma->file().steps.size() == mb->file().steps.size());
  REQUIRE(ma->file().region.size() == mb->file().region.size());
  for (size_t i = 0; i < ma->file().region.size(); ++i) CHECK((ma->file().region[i] - mb->file().region[i]).norm() < 1e-6);
  const Point2 probe = ma->geo()->to_local({14.0850, 46.3600});
  REQUIRE(ma->phi(probe));
  CHECK((*ma->phi(probe) - *mb->phi(probe)).norm() < 1e-6);
}

TEST_CASE("geo cli: query --lonlat reads lon/lat for phi and prints lon/lat for phi-inv, inspect and Map::geo() give the frame", "[geo][cli]") {
  const auto map = compile_small(kBled, "bled_q.dmap");
  REQUIRE(map->geo());
  const std::string dmap = (scratch() / "bled_q.dmap").string();
  const auto inspect = mapcompiler("inspect " + quoted(dmap) + " --json");
  REQUIRE(inspect.code == 0);
  const json header = json::parse(inspect.out);
  CHECK(header.at("format_version") == diffeomap::formats::kDmapFormatVersion);
  CHECK(header.at("units") == "m");
  CHECK(header.at("crs").at("origin")[0].get<double>() == map->geo()->origin().lon_deg);
  const std::string in = (scratch() / "lonlat.txt").string();
  std::ofstream(in) << "14.0850 46.3600\n14.0990 46.3650\n14.0904 46.3620\n";  // the last on the island
  // --exact: the elementary maps, so that the lon/lat conversions are what is measured.
  const auto phi = mapcompiler("query " + quoted(dmap) + " --fn phi --lonlat --exact <" + quoted(in));
  REQUIRE(phi.code == 0);
  std::istringstream lines(phi.out);
  double u0, v0, u1, v1;
  std::string nan_u, nan_v;
  lines >> u0 >> v0 >> u1 >> v1 >> nan_u >> nan_v;
  // φ's output is metric, the same as φ of the projected point.
  const auto expect = map->phi_exact(map->geo()->to_local({14.0850, 46.3600}));
  REQUIRE(expect);
  CHECK(std::hypot(u0 - expect->x(), v0 - expect->y()) < 1e-6);
  CHECK(nan_u == "nan");  // inside the island: not in F
  const std::string uv = (scratch() / "uv.txt").string();
  std::ofstream(uv) << std::setprecision(17) << u0 << " " << v0 << "\n" << u1 << " " << v1 << "\n";
  const auto inv = mapcompiler("query " + quoted(dmap) + " --fn phi-inv --lonlat --exact <" + quoted(uv));
  REQUIRE(inv.code == 0);
  std::istringstream back(inv.out);
  double lon0, lat0, lon1, lat1;
  back >> lon0 >> lat0 >> lon1 >> lat1;
  // φ then φ⁻¹, exactly, is the identity: back to the lon/lat typed in (1e-9° ≈ 0.1 mm).
  CHECK(std::abs(lon0 - 14.0850) < 1e-9);
  CHECK(std::abs(lat0 - 46.3600) < 1e-9);
  CHECK(std::abs(lon1 - 14.0990) < 1e-9);
  CHECK(std::abs(lat1 - 46.3650) < 1e-9);
  // A version-1 file (planar, no GEO section) still loads, with no frame; --lonlat refuses it.
  const std::string golden = std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap";
  CHECK_FALSE(runtime::Map::load(golden)->geo());
  const auto planar = mapcompiler("query " + quoted(golden) + " --fn phi --lonlat <" + quoted(in));
  CHECK(planar.code != 0);
  CHECK_THAT(planar.err, Catch::Matchers::Contains("--lonlat needs a geographic map; this one is planar (units km)"));
}

TEST_CASE("geo cli: a bad coordinate stops compile with one line naming it, nothing written", "[geo][cli][reject]") {
  std::string text = test::slurp(kBled);
  const auto pos = text.find("[14.1036, 46.3648]");
  REQUIRE(pos != std::string::npos);
  text.replace(pos, 18, "[14.1036, 146.3648]");
  const std::string bad = (scratch() / "bled_bad.geojson").string();
  std::ofstream(bad) << text;
  const std::string out = (scratch() / "bled_bad.dmap").string();
  const auto r = mapcompiler("compile " + quoted(bad) + " -o " + quoted(out));
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Matchers::Contains("bled_bad.geojson: feature 3 ring 0 vertex 0: latitude 146.3648 is outside [-90, 90]"));
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK_FALSE(std::filesystem::exists(out));
}
