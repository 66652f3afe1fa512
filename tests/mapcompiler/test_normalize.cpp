// Geometric validation and normalisation (mapcompiler::normalize_environment / load_environment)
// on the named files of tests/data/env/good and tests/data/bad/env, and the `mapcompiler validate` command on every one of
// them: exit code, exactly one line on stderr for a bad file, and no output file left behind.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

#include "../common/cli_run.hpp"
#include "../common/error_checks.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/environment.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using namespace diffeomap::formats;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
namespace fs = std::filesystem;

namespace {

const std::string kGood = std::string(DIFFEOMAP_TEST_DATA) + "/env/good/";
const std::string kBad = std::string(DIFFEOMAP_BAD_DATA) + "/env/";

Environment load_good(const std::string& name) { return mapcompiler::load_environment(kGood + name); }

/// The message load_environment throws for bad/<name> ("" when it is accepted).
std::string load_error(const std::string& name) {
  return diffeomap::test::error_of([&] { mapcompiler::load_environment(kBad + name); });
}

/// Loads bad/<name>, requires a rejection whose one-line message starts with the file name and
/// contains every fragment.
void expect_rejected(const std::string& name, std::initializer_list<const char*> fragments) {
  diffeomap::test::check_message(load_error(name), kBad + name + ": ", fragments);
}

/// Normalises in-memory GeoJSON/WKT; returns the error message or "".
std::string text_error(const std::string& text) {
  return diffeomap::test::error_of([&] { mapcompiler::normalize_environment(parse_environment(text, "mem.geojson")); });
}

Ring canonical(Ring r) {
  auto less = [](const Point2& a, const Point2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  };
  std::rotate(r.begin(), std::min_element(r.begin(), r.end(), less), r.end());
  return r;
}

/// Same vertex cycle, bit for bit (after rotating both to their smallest vertex).
bool same_cycle(const Ring& a, const Ring& b) {
  const Ring ca = canonical(a), cb = canonical(b);
  if (ca.size() != cb.size()) return false;
  for (size_t i = 0; i < ca.size(); ++i) {
    if (!(ca[i].x() == cb[i].x() && ca[i].y() == cb[i].y())) return false;
  }
  return true;
}

/// Same environment: units, region and obstacles as vertex cycles (obstacles in any order).
bool same_environment(const Environment& a, const Environment& b) {
  if (a.units != b.units || !same_cycle(a.region, b.region)) return false;
  if (a.obstacles.size() != b.obstacles.size()) return false;
  for (const auto& o : a.obstacles) {
    bool found = false;
    for (const auto& p : b.obstacles) found = found || same_cycle(o.ring, p.ring);
    if (!found) return false;
  }
  return true;
}

bool any_contains(const std::vector<std::string>& lines, const std::string& what) {
  return std::any_of(lines.begin(), lines.end(),
                     [&](const std::string& l) { return l.find(what) != std::string::npos; });
}

/// Every normalised ring is counter-clockwise with no repeated vertex.
void check_normal_form(const Environment& env) {
  CHECK(signed_area(env.region) > 0.0);
  for (const auto& o : env.obstacles) {
    CHECK(signed_area(o.ring) > 0.0);
    CHECK(o.ring.size() >= 3);
  }
}


// ------------------------------------------------------------------------------ the CLI runner

using test::quoted;
using test::Run;
using test::slurp;
/// Runs `mapcompiler ARGS` with stdout and stderr captured in files under `scratch`.
Run run_mapcompiler(const std::string& args, const fs::path& scratch) {
  return test::run_captured(DIFFEOMAP_MAPCOMPILER, args, scratch);
}

/// A fresh, empty directory under the test output tree.
fs::path fresh_dir(const std::string& name) {
  const fs::path d = diffeomap::test::output_dir() / "envtests" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}


std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream s(text);
  for (std::string l; std::getline(s, l);) v.push_back(l);
  return v;
}

std::vector<fs::path> files_in(const std::string& dir) {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) v.push_back(e.path());
  }
  std::sort(v.begin(), v.end());
  return v;
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
  return v;
}

}  // namespace

// ------------------------------------------------------------------------- accepted, normalised

TEST_CASE("normalise: FeatureCollection in metres, names and areas kept", "[normalize]") {
  const Environment env = load_good("feature_collection_m.geojson");
  check_normal_form(env);
  CHECK(env.units == Units::m);
  CHECK(signed_area(env.region) == Approx(8000.0));
  REQUIRE(env.obstacles.size() == 3);
  double total = 0.0;
  for (const auto& o : env.obstacles) total += signed_area(o.ring);
  CHECK(total == Approx(400.0 + 50.0 + 250.0));
  std::vector<std::string> names;
  for (const auto& o : env.obstacles) names.push_back(o.name);
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"barn", "trees", "trees"});
  CHECK(env.warnings.empty());
}

TEST_CASE("normalise: the holes of a Polygon feature become CCW obstacles", "[normalize]") {
  const Environment env = load_good("feature_with_holes.geojson");
  check_normal_form(env);
  REQUIRE(env.obstacles.size() == 2);
  for (const auto& o : env.obstacles) {
    CHECK(signed_area(o.ring) == Approx(4.0));
    CHECK(o.features == std::vector<int>{0});
    CHECK(o.name == "lake district");
  }
  CHECK(env.warnings.empty());
}

TEST_CASE("normalise: GeoJSON, WKT POLYGON, WKT MULTIPOLYGON and bare geometries agree",
          "[normalize]") {
  const Environment geo = load_good("feature_with_holes.geojson");
  CHECK(same_environment(geo, load_good("polygon.wkt")));
  CHECK(same_environment(geo, load_good("multipolygon.wkt")));
  CHECK(same_environment(geo, load_good("bare_multipolygon.geojson")));
  const Environment z = load_good("polygon_lowercase_z.wkt");
  CHECK(z.obstacles.size() == 1);
  const Environment bare = load_good("bare_polygon.geojson");
  CHECK(bare.units == Units::m);
  CHECK(signed_area(bare.region) - signed_area(bare.obstacles.at(0).ring) == Approx(184.0));
}

TEST_CASE("normalise: clockwise rings are reversed, vertices kept", "[normalize]") {
  const Environment env = load_good("clockwise.geojson");
  check_normal_form(env);
  CHECK(same_cycle(env.region, {{0, 0}, {10, 0}, {10, 10}, {0, 10}}));
  REQUIRE(env.obstacles.size() == 1);
  CHECK(same_cycle(env.obstacles[0].ring,
                   {{3, 3}, {7, 3}, {7, 7}, {6, 7}, {6, 4.5}, {4, 4.5}, {4, 7}, {3, 7}}));
  CHECK(env.warnings.empty());
}

TEST_CASE("normalise: repeated and collinear vertices are removed with a warning", "[normalize]") {
  const Environment env = load_good("repeated_collinear.geojson");
  CHECK(same_cycle(env.region, {{0, 0}, {10, 0}, {10, 10}, {0, 10}}));
  REQUIRE(env.obstacles.size() == 1);
  CHECK(same_cycle(env.obstacles[0].ring, {{2, 2}, {4, 2}, {4, 4}, {2, 4}}));
  REQUIRE(env.warnings.size() == 1);
  CHECK_THAT(env.warnings[0], Contains("removed 9 repeated or collinear vertices"));
}

TEST_CASE("normalise: overlapping and nested obstacles are united with a warning", "[normalize]") {
  const Environment env = load_good("overlapping.geojson");
  check_normal_form(env);
  REQUIRE(env.obstacles.size() == 2);
  const auto& united = signed_area(env.obstacles[0].ring) > 20 ? env.obstacles[0] : env.obstacles[1];
  const auto& alone = &united == &env.obstacles[0] ? env.obstacles[1] : env.obstacles[0];
  CHECK(signed_area(united.ring) == Approx(16.0 + 16.0 - 4.0));
  CHECK(united.ring.size() == 8);
  CHECK(united.features == std::vector<int>{1, 2, 3});
  CHECK(united.name == "a");
  CHECK(alone.features == std::vector<int>{4});
  CHECK(alone.name == "d alone");
  REQUIRE(env.warnings.size() == 1);
  CHECK_THAT(env.warnings[0], Contains("feature 1 ring 0, feature 2 ring 0, feature 3 ring 0") &&
                                  Contains("united"));
}

TEST_CASE("normalise: overlapping holes of one WKT polygon are united with a warning",
          "[normalize]") {
  const Environment env = mapcompiler::normalize_environment(parse_environment(
      "POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0), (2 2, 2 5, 5 5, 5 2, 2 2),"
      " (3 3, 3 6, 6 6, 6 3, 3 3), (7 7, 7 8, 8 8, 8 7, 7 7))",
      "holes.wkt"));
  REQUIRE(env.obstacles.size() == 2);
  REQUIRE(env.warnings.size() == 1);
  CHECK_THAT(env.warnings[0], StartsWith("holes.wkt: obstacles (feature 0 ring 1, feature 0 ring 2)"));
}

TEST_CASE("normalise: obstacles sharing an edge, or identical, are united", "[normalize]") {
  const Environment env = mapcompiler::normalize_environment(parse_environment(
      "MULTIPOLYGON (((0 0, 10 0, 10 10, 0 10, 0 0)), ((2 2, 4 2, 4 4, 2 4, 2 2)),"
      " ((4 2, 6 2, 6 4, 4 4, 4 2)), ((7 7, 8 7, 8 8, 7 8, 7 7)), ((7 7, 8 7, 8 8, 7 8, 7 7)))",
      "touch.wkt"));
  REQUIRE(env.obstacles.size() == 2);
  double total = 0.0;
  for (const auto& o : env.obstacles) total += signed_area(o.ring);
  CHECK(total == Approx(8.0 + 1.0));
  CHECK(env.warnings.size() == 2);
}

TEST_CASE("normalise: an obstacle touching the boundary along an edge becomes a bay",
          "[normalize]") {
  const Environment env = load_good("bay_touching.geojson");
  check_normal_form(env);
  CHECK(same_cycle(env.region,
                   {{0, 0}, {4, 0}, {4, 3}, {6, 3}, {6, 0}, {10, 0}, {10, 10}, {0, 10}}));
  REQUIRE(env.obstacles.size() == 1);
  CHECK(env.obstacles[0].name == "island");
  CHECK(env.obstacles[0].features == std::vector<int>{2});
  REQUIRE(env.warnings.size() == 1);
  CHECK_THAT(env.warnings[0], Contains("feature 1 ring 0") && Contains("bay"));
}

TEST_CASE("normalise: an obstacle crossing the boundary is clipped into a bay", "[normalize]") {
  const Environment env = load_good("bay_crossing.geojson");
  check_normal_form(env);
  CHECK(same_cycle(env.region,
                   {{0, 0}, {10, 0}, {10, 4}, {8, 4}, {8, 6}, {10, 6}, {10, 10}, {0, 10}}));
  CHECK(signed_area(env.region) == Approx(96.0));
  REQUIRE(env.obstacles.size() == 1);
  CHECK(env.obstacles[0].name == "island");
  REQUIRE(env.warnings.size() == 1);
  CHECK_THAT(env.warnings[0], Contains("feature 1 ring 0") && Contains("crosses the region boundary"));
}

TEST_CASE("normalise: the paper's sample environments are valid", "[normalize]") {
  for (const char* name : {"scenario1.geojson", "scenario2.geojson"}) {
    INFO(name);
    const Environment env =
        mapcompiler::load_environment(std::string(DIFFEOMAP_SAMPLES_DIR) + "/" + name);
    check_normal_form(env);
    CHECK(env.units == Units::km);
    CHECK_FALSE(env.obstacles.empty());
  }
}

TEST_CASE("normalise: a normalised environment is a fixed point of to_geojson + normalise",
          "[normalize]") {
  for (const auto& file : files_in(kGood)) {
    INFO(file);
    const Environment env = mapcompiler::load_environment(file.string());
    const Environment back =
        mapcompiler::normalize_environment(parse_environment(to_geojson(env), "back.geojson"));
    CHECK(same_environment(env, back));
    CHECK(back.warnings.empty());
  }
}

// -------------------------------------------------------------------------- geometric rejections

TEST_CASE("reject: self-intersecting region (bow tie)", "[normalize][reject]") {
  expect_rejected("bowtie_region.geojson",
                  {"feature 0 ring 0", "edge 0 and edge 2", "self-intersection", "edges cross"});
}

TEST_CASE("reject: self-intersecting obstacle (bow tie)", "[normalize][reject]") {
  expect_rejected("bowtie_obstacle.geojson",
                  {"feature 1 ring 0", "edge 0 and edge 2", "self-intersection"});
}

TEST_CASE("reject: self-intersecting WKT hole", "[normalize][reject]") {
  expect_rejected("wkt_bowtie_hole.wkt", {"feature 0 ring 1", "edge 0 and edge 2", "self-intersection"});
}

TEST_CASE("reject: pinched region (a vertex touching an edge)", "[normalize][reject]") {
  expect_rejected("pinch_region.geojson",
                  {"feature 0 ring 0", "pinch", "vertex 3 at (5, 0)", "touches another edge"});
}

TEST_CASE("reject: pinched obstacle", "[normalize][reject]") {
  expect_rejected("pinch_obstacle.geojson", {"feature 1 ring 0", "pinch", "vertex 3 at (4, 2)"});
}

TEST_CASE("reject: zero-width spike", "[normalize][reject]") {
  expect_rejected("spike.geojson", {"feature 1 ring 0 vertex 3", "doubles back", "(4, 6)", "spike"});
}

TEST_CASE("reject: a ring of collinear points (zero area)", "[normalize][reject]") {
  expect_rejected("collinear_ring.geojson",
                  {"feature 1 ring 0", "fewer than three distinct, non-collinear", "zero area"});
}

TEST_CASE("reject: obstacle wholly outside the region", "[normalize][reject]") {
  expect_rejected("obstacle_outside.geojson",
                  {"feature 2 ring 0", "obstacle lies wholly outside the region"});
}

TEST_CASE("reject: obstacle outside but touching the region boundary", "[normalize][reject]") {
  expect_rejected("obstacle_outside_touching.geojson", {"feature 1 ring 0", "wholly outside"});
}

TEST_CASE("reject: a hole of the region polygon lying outside it", "[normalize][reject]") {
  expect_rejected("hole_outside_region.geojson", {"feature 0 ring 1", "wholly outside"});
}

TEST_CASE("reject: obstacles that leave no free space", "[normalize][reject]") {
  expect_rejected("no_free_space.geojson",
                  {"feature 0 ring 0", "(feature 1 ring 0)", "cover the whole region", "no free space"});
}

TEST_CASE("reject: an obstacle equal to the region leaves no free space", "[normalize][reject]") {
  expect_rejected("no_free_space_exact.geojson", {"feature 1 ring 0", "no free space"});
}

TEST_CASE("reject: free space split in two", "[normalize][reject]") {
  expect_rejected("split_free_space.geojson",
                  {"split the free space into 2 disconnected parts", "connected",
                   "reaching the region boundary: feature 1 ring 0"});
}

TEST_CASE("reject: two obstacles touching at a single point", "[normalize][reject]") {
  expect_rejected("obstacles_touch_at_point.geojson",
                  {"obstacle (feature 1)", "obstacle (feature 2)", "touch at a single point",
                   "(4, 4)"});
}

TEST_CASE("reject: an obstacle touching the region boundary at a single point",
          "[normalize][reject]") {
  expect_rejected("obstacle_touches_region_at_point.geojson",
                  {"region boundary", "obstacle (feature 1)", "single point", "(0, 5)"});
}

TEST_CASE("reject: a bay whose tip touches the opposite boundary pinches the free space",
          "[normalize][reject]") {
  expect_rejected("bay_pinches_region.wkt",
                  {"region boundary with the bays of feature 0 polygon 1 ring 0",
                   "touches itself at a single point", "(5, 10)"});
  CHECK_THAT(load_error("bay_pinches_region.wkt"), !Contains("self-intersection"));
}

TEST_CASE("reject: a hole touching the outer ring at a vertex", "[normalize][reject]") {
  expect_rejected("hole_touches_region_at_vertex.wkt",
                  {"region boundary", "obstacle (feature 0)", "single point", "(0, 0)"});
}

TEST_CASE("reject: obstacles enclosing a pocket of free space", "[normalize][reject]") {
  expect_rejected("pocket_enclosed.wkt",
                  {"2 disconnected parts", "enclose a pocket", "feature 0 polygon 1 ring 0",
                   "feature 0 polygon 4 ring 0"});
}

TEST_CASE("normalise: a hole sharing the outer ring's corner edges becomes a bay", "[normalize]") {
  const Environment env = load_good("hole_touching_outer.wkt");
  CHECK(env.obstacles.empty());
  CHECK(same_cycle(env.region, {{3, 0}, {10, 0}, {10, 10}, {0, 10}, {0, 3}, {3, 3}}));
  REQUIRE(env.warnings.size() == 1);
  CHECK_THAT(env.warnings[0], Contains("feature 0 ring 1") && Contains("bay"));
}

TEST_CASE("reject: geometric problems in memory name feature, ring and vertex", "[normalize][reject]") {
  // A bay whose obstacle touches an island at one point pinches the free space as well.
  CHECK_THAT(text_error("POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0), (4 -1, 6 -1, 5 4, 4 -1),"
                        " (5 4, 6 6, 4 6, 5 4))"),
             Contains("single point") && Contains("(5, 4)"));
  // Many obstacles covering the region: the list is capped.
  CHECK_THAT(text_error("MULTIPOLYGON (((0 0, 1 0, 1 1, 0 1, 0 0)), ((0 0, 1 0, 1 1, 0 0)),"
                        " ((0 0, 1 1, 0 1, 0 0)), ((0 0, 1 0, 1 1, 0 0)), ((0 0, 1 0, 1 1, 0 0)),"
                        " ((0 0, 1 0, 1 1, 0 0)), ((0 0, 1 0, 1 1, 0 0)))"),
             Contains("no free space") && Contains("and 1 more"));
  // A region split by two bays that meet in the middle.
  CHECK_THAT(text_error("MULTIPOLYGON (((0 0, 10 0, 10 10, 0 10, 0 0)), ((4 -1, 6 -1, 6 6, 4 6, 4 -1)),"
                        " ((4 5, 6 5, 6 11, 4 11, 4 5)))"),
             Contains("2 disconnected parts") && Contains("polygon 1 ring 0") &&
                 Contains("polygon 2 ring 0"));
}

// ------------------------------------------------------------------------- mapcompiler validate

TEST_CASE("cli: every bad file exits 1 with one line on stderr and writes nothing",
          "[normalize][cli]") {
  const auto files = files_in(kBad);
  REQUIRE(files.size() >= 45);
  for (const auto& file : files) {
    const fs::path scratch = fresh_dir("bad_" + file.stem().string());
    const fs::path out_dir = scratch / "out";
    fs::create_directories(out_dir);
    const Run r = run_mapcompiler(
        "validate " + quoted(file) + " -o " + quoted(out_dir / "env.geojson"), scratch);
    INFO(file.filename().string() << ": stderr: " << r.err);
    CHECK(r.code == 1);
    CHECK(r.out.empty());
    const auto lines = lines_of(r.err);
    REQUIRE(lines.size() == 1);
    CHECK(r.err.back() == '\n');
    CHECK_THAT(lines[0], StartsWith("mapcompiler: " + file.string() + ": "));
    CHECK_THAT(lines[0], !Contains("internal error"));
    CHECK(names_in(out_dir).empty());  // neither the output nor a temporary file
  }
}

TEST_CASE("cli: a failed validate leaves an existing output file untouched", "[normalize][cli]") {
  const fs::path scratch = fresh_dir("keep_old");
  const fs::path out = scratch / "env.geojson";
  {
    std::ofstream(out) << "old content\n";
  }
  for (const char* bad : {"bowtie_region.geojson", "truncated.geojson", "wkt_missing_comma.wkt"}) {
    const Run r = run_mapcompiler("validate " + quoted(kBad + bad) + " -o " + quoted(out), scratch);
    CHECK(r.code == 1);
    CHECK(slurp(out.string()) == "old content\n");
  }
  std::vector<std::string> names = names_in(scratch);
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"env.geojson", "stderr.txt", "stdout.txt"});
}

TEST_CASE("cli: an output path that cannot be written exits 1, one line, no temporary file",
          "[normalize][cli]") {
  const fs::path scratch = fresh_dir("unwritable");
  const fs::path target = scratch / "is_a_directory";
  fs::create_directories(target / "inside");  // rename onto a non-empty directory fails
  const Run r = run_mapcompiler(
      "validate " + quoted(kGood + "polygon.wkt") + " -o " + quoted(target), scratch);
  INFO(r.err);
  CHECK(r.code == 1);
  const auto lines = lines_of(r.err);
  REQUIRE(lines.size() == 1);
  CHECK_THAT(lines[0], Contains(target.string()));
  std::vector<std::string> names = names_in(scratch);
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"is_a_directory", "stderr.txt", "stdout.txt"});
  const Run missing = run_mapcompiler("validate " + quoted(kGood + "polygon.wkt") + " -o " +
                                          quoted(scratch / "no/such/dir/x.geojson"),
                                      scratch);
  CHECK(missing.code == 1);
  CHECK(lines_of(missing.err).size() == 1);
}

TEST_CASE("cli: every good file validates, and -o writes an environment that reads back the same",
          "[normalize][cli]") {
  const auto files = files_in(kGood);
  REQUIRE(files.size() >= 10);
  for (const auto& file : files) {
    const fs::path scratch = fresh_dir("good_" + file.stem().string());
    const fs::path out = scratch / "normalised.geojson";
    const Run r = run_mapcompiler("validate " + quoted(file) + " -o " + quoted(out), scratch);
    INFO(file.filename().string() << ": stderr: " << r.err);
    CHECK(r.code == 0);
    CHECK_THAT(r.out, Contains("valid environment") && Contains("free space"));
    const Environment env = mapcompiler::load_environment(file.string());
    for (const auto& l : lines_of(r.err)) CHECK_THAT(l, StartsWith("warning: "));
    CHECK(lines_of(r.err).size() == env.warnings.size());
    REQUIRE(fs::exists(out));
    const Environment back = mapcompiler::load_environment(out.string());
    CHECK(same_environment(env, back));
    CHECK(names_in(scratch).size() == 3);  // no temporary file beside the output
  }
}

TEST_CASE("cli: validate --json prints the normalised environment and its statistics",
          "[normalize][cli]") {
  const fs::path scratch = fresh_dir("json");
  const Run r =
      run_mapcompiler("validate " + quoted(kGood + "overlapping.geojson") + " --json", scratch);
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  CHECK(j.at("units") == "km");
  CHECK(j.at("obstacles").size() == 2);
  CHECK(j.at("region").at("ring").size() == 4);
  CHECK(j.at("warnings").size() == 1);
  CHECK(j.at("stats").at("region_area").get<double>() == Approx(200.0));
  CHECK(j.at("stats").at("obstacle_area").get<double>() == Approx(28.0 + 16.0));
  CHECK(j.at("stats").at("free_area").get<double>() == Approx(156.0));
  CHECK(lines_of(r.err).size() == 1);  // the warning
}

TEST_CASE("cli: validate --help explains input, --json and -o", "[normalize][cli]") {
  const fs::path scratch = fresh_dir("help");
  const Run r = run_mapcompiler("validate --help", scratch);
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("ENV") && Contains("--json") && Contains("--output"));
}
