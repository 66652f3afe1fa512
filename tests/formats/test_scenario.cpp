// Scenario files: the samples parse; every bad field is rejected with "FILE: JSON.PATH: problem".
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/scenario.hpp"

using namespace diffeomap;
using namespace diffeomap::formats;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

const std::string kSample = std::string(DIFFEOMAP_SAMPLES_DIR) + "/scenario1.json";

/// Parses the scenario `file` (default: the sample scenario1.json) with `from` replaced by `to`
/// (exactly once) and returns the error message ("" when it parsed).
std::string error_after_edit(const std::string& from, const std::string& to, const std::string& file = kSample) {
  std::string text = slurp(file);
  const auto pos = text.find(from);
  REQUIRE(pos != std::string::npos);
  text.replace(pos, from.size(), to);
  try {
    parse_scenario(text, file);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("the sample scenarios parse with Table 1's values", "[scenario]") {
  const Scenario s = read_scenario(kSample);
  CHECK(s.name == "scenario1");
  CHECK(s.units == Units::km);
  CHECK(std::filesystem::path(s.environment_path) ==
        (std::filesystem::path(DIFFEOMAP_SAMPLES_DIR) / "scenario1.geojson").lexically_normal());
  CHECK(s.dt_s == Approx(1.0));
  CHECK(s.horizon_s == Approx(500.0));
  CHECK(s.cell == Approx(0.1));
  CHECK(s.uav_count == 5);
  CHECK(s.initial_poses.empty());
  CHECK(s.speed == Approx(0.1));
  CHECK(s.max_turn_rad == Approx(60.0 * M_PI / 180.0));
  CHECK(s.height_m == Approx(100.0));
  CHECK(s.alpha_rad == Approx(M_PI / 4));
  CHECK(s.p0 == Approx(0.9));
  CHECK(s.false_alarm == Approx(0.1));
  CHECK(s.p_max == Approx(0.9));
  CHECK(s.fov == FovFrame::rotated);
  CHECK(s.update == MapUpdate::cell);
  CHECK(s.comms_range == Approx(5.0));
  CHECK(s.truth == TargetTruth::mean);
  CHECK(s.prior == TargetPrior::paper);
  CHECK(s.sigma == Approx(1.0));
  REQUIRE(s.means.size() == 6);
  CHECK(s.means[2].x() == Approx(5.0));
  CHECK(s.means[2].y() == Approx(5.8));

  const Scenario s2 = read_scenario(std::string(DIFFEOMAP_SAMPLES_DIR) + "/scenario2.json");
  CHECK(s2.means.size() == 6);
}

TEST_CASE("given initial poses, metres and random means are read", "[scenario]") {
  const Scenario t = read_scenario(std::string(DIFFEOMAP_TEST_DATA) + "/scenarios/tiny.json");
  REQUIRE(t.initial_poses.size() == 2);
  CHECK(t.initial_poses[1].heading_rad == Approx(M_PI));
  std::string text = slurp(kSample);
  text.replace(text.find("\"units\": \"km\""), 13, "\"units\": \"m\"");
  const Scenario m = parse_scenario(text, kSample);
  CHECK(m.cell == Approx(100.0));
  CHECK(m.speed == Approx(100.0));
  CHECK(m.sigma == Approx(1000.0));
  std::string r = slurp(kSample);
  const auto a = r.find("\"means\": [[");
  r.replace(a, r.find("]]}", a) + 2 - a, "\"means\": \"random\", \"count\": 20");
  const Scenario rs = parse_scenario(r, kSample);
  CHECK(rs.means.empty());
  CHECK(rs.random_means == 20);
}

TEST_CASE("a bad field gets one line naming the file and the JSON path", "[scenario]") {
  CHECK(error_after_edit("\"p0\": 0.9", "\"p0\": 1.5") == "scenario1.json: sensor.p0: must be in (0,1]");
  CHECK(error_after_edit("\"p0\": 0.9", "\"p0\": \"high\"") == "scenario1.json: sensor.p0: must be a number");
  CHECK(error_after_edit("\"p0\": 0.9, ", "") == "scenario1.json: sensor.p0: missing");
  CHECK(error_after_edit("\"false_alarm\": 0.1", "\"false_alarm\": 0.95").rfind(
            "scenario1.json: sensor.false_alarm: must be < sensor.p0", 0) == 0);
  CHECK(error_after_edit("\"count\": 5", "\"count\": 0") ==
        "scenario1.json: uavs.count: must be an integer in [1,1000]");
  CHECK(error_after_edit("\"count\": 5", "\"count\": 2.5") == "scenario1.json: uavs.count: must be an integer");
  CHECK(error_after_edit("\"dt_s\": 1.0", "\"dt_s\": -1") == "scenario1.json: time.dt_s: must be > 0");
  CHECK(error_after_edit("\"truth\": \"mean\"", "\"truth\": \"exact\"") ==
        "scenario1.json: targets.truth: must be one of \"mean\", \"sampled\" (got \"exact\")");
  CHECK(error_after_edit("[5, 5.8]", "[5]") == "scenario1.json: targets.means[2]: must be [x, y]");
  CHECK(error_after_edit("\"lambda\": 1.0", "\"lamda\": 1.0") == "scenario1.json: sensor.lambda: missing");
  CHECK(error_after_edit("\"p_max\": 0.9", "\"p_max\": 0.9, \"pmax\": 1") ==
        "scenario1.json: sensor.pmax: unknown field");
  CHECK(error_after_edit("\"initial\": \"random\"", "\"initial\": [[1, 1]]") ==
        "scenario1.json: uavs.initial: has 1 poses but uavs.count is 5");
  CHECK(error_after_edit("\"comms\": {\"range_km\": 5.0}", "\"comms\": 5") ==
        "scenario1.json: comms: must be an object");
  CHECK(error_after_edit("\"max_turn_deg\": 60", "\"max_turn_deg\": 0") ==
        "scenario1.json: uavs.max_turn_deg: must be in (0,180]");
}

TEST_CASE("bad scenario files are rejected with their clear line", "[scenario]") {
  const std::string dir = std::string(DIFFEOMAP_TEST_DATA) + "/scenarios/";
  CHECK_THROWS_WITH(read_scenario(dir + "bad_p0.json"), "bad_p0.json: sensor.p0: must be in (0,1]");
  CHECK_THROWS_WITH(read_scenario(dir + "bad_syntax.json"), Catch::StartsWith("bad_syntax.json: byte "));
  CHECK_THROWS_WITH(read_scenario(dir + "missing.json"), Catch::StartsWith("missing.json: cannot open"));
}

TEST_CASE("the optional coverage block is read and checked", "[scenario]") {
  const std::string add = "\"comms\": {\"range_km\": 5.0},\n  \"coverage\": {\"preset\": \"paper\", \"goal\": \"footprint\", \"confirm_looks\": 2, \"found_clear_radius_km\": 0.2}";
  std::string text = slurp(kSample);
  text.replace(text.find("\"comms\": {\"range_km\": 5.0}"), 26, add);
  const Scenario s = parse_scenario(text, kSample);
  CHECK(s.coverage.preset == CoveragePreset::paper);
  CHECK(s.coverage.goal == std::optional<std::string>("footprint"));
  CHECK(s.coverage.confirm_looks == std::optional<int>(2));
  CHECK(s.coverage.found_clear_radius.value_or(0) == Approx(0.2));
  CHECK(!s.coverage.stage_switch);
  CHECK(read_scenario(kSample).coverage.preset == CoveragePreset::engineered);
  CHECK(error_after_edit("\"comms\": {\"range_km\": 5.0}", "\"comms\": {\"range_km\": 5.0}, \"coverage\": {\"goal\": \"nose\"}") ==
        "scenario1.json: coverage.goal: must be one of \"airframe\", \"footprint\" (got \"nose\")");
  CHECK(error_after_edit("\"comms\": {\"range_km\": 5.0}", "\"comms\": {\"range_km\": 5.0}, \"coverage\": {\"gian\": 1}") ==
        "scenario1.json: coverage.gian: unknown field");
  // The belief-peak plan's options.
  std::string plan = slurp(kSample);
  plan.replace(plan.find("\"comms\": {\"range_km\": 5.0}"), 26,
               "\"comms\": {\"range_km\": 5.0}, \"coverage\": {\"plan\": \"voronoi\", \"peak_share\": 0.8, \"peak_reference\": \"exhausted\", \"replan_s\": 30, \"plan_hysteresis\": 0}");
  const Scenario sp = parse_scenario(plan, kSample);
  CHECK(sp.coverage.plan == std::optional<std::string>("voronoi"));
  CHECK(sp.coverage.peak_share.value_or(0) == Approx(0.8));
  CHECK(sp.coverage.peak_reference == std::optional<std::string>("exhausted"));
  CHECK(sp.coverage.replan_s.value_or(0) == Approx(30));
  CHECK(sp.coverage.plan_hysteresis == std::optional<double>(0.0));
  CHECK(error_after_edit("\"comms\": {\"range_km\": 5.0}", "\"comms\": {\"range_km\": 5.0}, \"coverage\": {\"plan\": \"tsp\"}") ==
        "scenario1.json: coverage.plan: must be one of \"voronoi\", \"peaks\" (got \"tsp\")");
  CHECK(error_after_edit("\"comms\": {\"range_km\": 5.0}",
                         "\"comms\": {\"range_km\": 5.0}, \"coverage\": {\"peak_reference\": \"now\"}") ==
        "scenario1.json: coverage.peak_reference: must be one of \"prior\", \"exhausted\" (got \"now\")");
  CHECK_THROWS_WITH(parse_scenario(std::string(plan).replace(plan.find("\"plan_hysteresis\": 0"), 20, "\"plan_hysteresis\": 1"), kSample),
                    Catch::StartsWith("scenario1.json: coverage.plan_hysteresis: must be in"));
}

TEST_CASE("targets that move: targets.motion and the prediction options are read and checked", "[scenario]") {
  const std::string sigma = "\"sigma_km\": 1.0";
  REQUIRE(slurp(kSample).find(sigma) != std::string::npos);
  const auto with = [&](const std::string& motion) {
    std::string text = slurp(kSample);
    text.replace(text.find(sigma), sigma.size(), sigma + ", \"motion\": " + motion);
    return parse_scenario(text, kSample);
  };
  const Scenario one = with("{\"drift\": [0.001, -0.0005], \"diffusion\": 1e-6}");
  REQUIRE(one.motion);
  CHECK(one.motion->drift_of(4) == Vector2(0.001, -0.0005));
  CHECK(one.motion->diffusion == 1e-6);
  CHECK(one.motion->mean_drift(one.target_count()) == Vector2(0.001, -0.0005));
  const Scenario each = with("{\"drift\": [[1,0],[0,1],[0,0],[0,0],[0,0],[1,1]]}");
  CHECK(each.motion->drift_of(1) == Vector2(0, 1));
  CHECK(each.motion->diffusion == 0.0);
  CHECK(each.motion->mean_drift(6).isApprox(Vector2(2.0 / 6.0, 2.0 / 6.0)));
  CHECK_FALSE(read_scenario(kSample).motion);  // absent: static, as before
  CHECK_THROWS_WITH(with("{\"drift\": [[1,0],[0,1]]}"),
                    "scenario1.json: targets.motion.drift: lists 2 drifts for 6 targets (give one [vx, vy] for all, or one per target)");
  CHECK_THROWS_WITH(with("{\"drift\": [0, 0], \"diffusion\": -1}"), "scenario1.json: targets.motion.diffusion: must be >= 0");
  CHECK_THROWS_WITH(with("{\"drift\": 3}"), Catch::StartsWith("scenario1.json: targets.motion.drift: must be [vx, vy]"));
  CHECK_THROWS_WITH(with("{\"drift\": [0, 0], \"speed\": 1}"), "scenario1.json: targets.motion.speed: unknown field");
  CHECK(error_after_edit("\"comms\": {\"range_km\": 5.0}", "\"comms\": {\"range_km\": 5.0}, \"coverage\": {\"predict\": 1}") ==
        "scenario1.json: coverage.predict: must be true or false");
  CHECK(error_after_edit("\"comms\": {\"range_km\": 5.0}", "\"comms\": {\"range_km\": 5.0}, \"coverage\": {\"predict_every\": 0}") ==
        "scenario1.json: coverage.predict_every: must be an integer in [1,1000000]");
}

TEST_CASE("a directory given as the scenario is named as one", "[scenario]") {
  // It opens like a file on Linux and reads as nothing: it was reported as "file is empty".
  const std::string dir = std::string(DIFFEOMAP_TEST_DATA) + "/scenarios";
  CHECK_THROWS_WITH(read_scenario(dir), "scenarios: is a directory, not a file (" + dir + ")");
}

// ------------------------------------------------------------------ geographic scenarios (issue 16)

namespace {
const std::string kBled = std::string(DIFFEOMAP_SAMPLES_DIR) + "/bled.json";

/// samples/bled.json with `from` replaced by `to` (once): the error message, "" when it parsed.
std::string bled_error_after_edit(const std::string& from, const std::string& to) {
  return error_after_edit(from, to, kBled);
}
}  // namespace

TEST_CASE("a scenario over a lon/lat environment takes [lon, lat] positions and metric lengths", "[scenario][geo]") {
  const Scenario s = read_scenario(kBled);
  REQUIRE(s.geo);
  CHECK(s.units == Units::m);
  CHECK(s.speed == Approx(15.0));  // uavs.speed_km_s 0.015, in metres per second
  CHECK(s.cell == Approx(25.0));
  CHECK(s.sigma == Approx(200.0));
  REQUIRE(s.initial_poses.size() == 3);
  const Point2 start = s.geo->to_local({14.1060, 46.3610});
  CHECK((s.initial_poses[0].position - start).norm() < 1e-9);
  CHECK(s.initial_poses[0].heading_rad == Approx(M_PI));
  REQUIRE(s.means.size() == 4);
  const LonLat first = s.geo->to_lonlat(s.means[0]);
  CHECK(first.lon_deg == Approx(14.0840).margin(1e-9));
  CHECK(first.lat_deg == Approx(46.3600).margin(1e-9));
  // The safety margin of a geographic scenario defaults to 20 m; a planar one keeps the runtime's.
  REQUIRE(s.coverage.clearance);
  CHECK(*s.coverage.clearance == kGeoClearanceM);
  CHECK_FALSE(read_scenario(kSample).coverage.clearance);
  CHECK_FALSE(read_scenario(kSample).geo);
  CHECK(bled_error_after_edit("\"coverage\": {", "\"coverage\": {\"clearance_km\": 0.005, ").empty());
}

TEST_CASE("a geographic scenario's units and positions are checked", "[scenario][geo][reject]") {
  CHECK_THAT(bled_error_after_edit("\"environment\"", "\"units\": \"km\", \"environment\""),
             Catch::Matchers::StartsWith("bled.json: units: the environment is geographic"));
  CHECK(bled_error_after_edit("\"environment\"", "\"units\": \"deg\", \"environment\"").empty());
  CHECK_THAT(bled_error_after_edit("[14.0840, 46.3600]", "[46.36, 194.08]"),
             Catch::Matchers::StartsWith("bled.json: targets.means[0]: [lon, lat] outside"));
  CHECK_THAT(error_after_edit("\"units\": \"km\"", "\"units\": \"deg\""),
             Catch::Matchers::StartsWith("scenario1.json: units: \"deg\" but the environment is planar (km)"));
}

// ------------------------------------------------------- environments prepared for a height (issue 38)

TEST_CASE("a scenario flown at another height than its environment was prepared for warns with the count",
          "[scenario][heights]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("diffeomap-prepared-height-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // What `prepare --above 100` writes: the heights of the parts it left out on the region, each
  // obstacle's height (one unknown).
  const std::string env = R"({"type": "FeatureCollection", "units": "km", "features": [
    {"type": "Feature", "properties": {"role": "region", "prepared_for_height_m": 100,
      "prepared_vertical_margin_m": 10, "prepared_dropped_heights_m": [85, 60, 42.5, 12]},
     "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]]}},
    {"type": "Feature", "properties": {"role": "obstacle", "height_m": 150},
     "geometry": {"type": "Polygon", "coordinates": [[[1, 1], [2, 1], [2, 2], [1, 2], [1, 1]]]}},
    {"type": "Feature", "properties": {"role": "obstacle", "height_m": 95},
     "geometry": {"type": "Polygon", "coordinates": [[[4, 4], [5, 4], [5, 5], [4, 5], [4, 4]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"},
     "geometry": {"type": "Polygon", "coordinates": [[[7, 7], [8, 7], [8, 8], [7, 8], [7, 7]]]}}]})";
  std::ofstream(dir / "env.geojson") << env;
  std::string text = slurp(kSample);
  const std::string from = "\"environment\": \"scenario1.geojson\"";
  REQUIRE(text.find(from) != std::string::npos);
  text.replace(text.find(from), from.size(), "\"environment\": \"env.geojson\"");
  auto warnings_at = [&](const std::string& height) {
    std::string t = text;
    const std::string h = "\"height_m\": 100";
    REQUIRE(t.find(h) != std::string::npos);
    t.replace(t.find(h), h.size(), "\"height_m\": " + height);
    return parse_scenario(t, (dir / "s.json").string()).warnings;
  };
  CHECK(warnings_at("100").empty());  // the height it was prepared for
  // Flying at 60 m: the parts left out at 85 m and 60 m reach 60 - 10 m (unsafe).
  const auto low = warnings_at("60");
  REQUIRE(low.size() == 1);
  CHECK_THAT(low[0], Catch::Contains("2 parts it left out") && Catch::Contains("unsafe") &&
                         Catch::Contains("--above 60"));
  // Flying at 200 m: the 150 m and 95 m obstacles are lower than 200 - 10 m; the unknown one is kept.
  const auto high = warnings_at("200");
  REQUIRE(high.size() == 1);
  CHECK_THAT(high[0], Catch::Contains("2 obstacles are lower than the flight height"));
  // Flying at 130 m: only the 95 m obstacle is lower than 120 m.
  CHECK_THAT(warnings_at("130").at(0), Catch::Contains("1 obstacles"));
  fs::remove_all(dir);
}
