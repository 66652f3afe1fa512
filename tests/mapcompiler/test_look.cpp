// Quick looks (issue 36, mapcompiler/look.hpp): a compiled map shows its own decomposition, the
// same as its environment's; the choice cache keys by content and compiler; the prediction takes
// what the construction can collapse; `diff` exits 0 / 1 / 2.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../common/cli_run.hpp"
#include "../common/test_output.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/look.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/render.hpp"
#include "diffeomap/version.hpp"

using namespace diffeomap;
using namespace diffeomap::mapcompiler;
namespace fs = std::filesystem;
using diffeomap::test::quoted;

namespace {

std::string sample(const std::string& name) { return std::string(DIFFEOMAP_SAMPLES_DIR) + "/" + name; }

/// A quick compile: coarse tables, no verification (the first build stage's choice stands).
formats::DmapFile quick_compile(const formats::Environment& env) {
  CompileOptions o;
  o.tabulate.grid_n = 33;
  o.verify = false;
  return compile_environment(env, o);
}

/// A copy of a sample in this test case's folder (its bytes can then be changed).
std::string copy_of(const std::string& name) {
  const fs::path to = diffeomap::test::output_dir() / name;
  fs::copy_file(sample(name), to, fs::copy_options::overwrite_existing);
  return to.string();
}

/// The pieces of every obstacle and bay, in order.
std::size_t piece_count(const Partition& p) {
  std::size_t n = 0;
  for (const auto& d : p.obstacles) n += d.pieces.size();
  for (const auto& d : p.bay_pieces) n += d.pieces.size();
  return n;
}

}  // namespace

TEST_CASE("look: a compiled map shows the decomposition and cells of its environment", "[look]") {
  // scenario1: a concave obstacle; deep_bay: a bay of a nonconvex region; comb5: a comb; bled:
  // convex cells whose neighbouring edges both run in increasing (x, y) order (a regression:
  // they were once merged into one line across the cell).
  for (const std::string name : {"scenario1.geojson", "deep_bay.geojson", "comb5.geojson", "bled.geojson"}) {
    INFO(name);
    const formats::Environment env = load_environment(sample(name));
    const formats::DmapFile map = quick_compile(env);
    const Look of_map = look_at_map(map, "x.dmap");
    const Look of_env = look_at_environment(env, DecompositionMethod::automatic);
    CHECK(of_map.origin == LookOrigin::compiled_map);
    CHECK(of_map.source == map.source);
    const PartitionDiff d = diff_partitions(of_env.env, of_env.partition, of_map.env, of_map.partition, "", "", "");
    CHECK(d.identical());
    CHECK(d.cells_a == static_cast<int>(map.cells.size()));
    // the same picture: the map's dividing lines are its cells' edges off conv(Q)'s boundary
    RenderOptions ro;
    ro.width = ro.height = 400;
    ro.layers = layer_no_text;
    const std::string a = diffeomap::test::output_path(name + "-env.png");
    const std::string b = diffeomap::test::output_path(name + "-map.png");
    render_partition(a, of_env.env, of_env.partition, ro);
    render_partition(b, of_map.env, of_map.partition, ro);
    const ImageDiff pixels = compare_png(a, b, 24, diffeomap::test::output_path(name + "-diff.png"));
    CHECK(pixels.same_size);
    CHECK(pixels.differing_fraction < 1e-3);
  }
}

TEST_CASE("look: a map without METHODS, or with METHODS that do not fit it, is refused with one line", "[look]") {
  const formats::DmapFile map = quick_compile(load_environment(sample("scenario1.geojson")));
  formats::DmapFile old = map;
  old.decompositions.clear();
  CHECK_THROWS_WITH(look_at_map(old, "old.dmap"), Catch::Contains("old.dmap: the map has no METHODS section"));
  formats::DmapFile wrong = map;
  wrong.decompositions.front().polygon = 7;
  CHECK_THROWS_WITH(look_at_map(wrong, "w.dmap"), Catch::Contains("w.dmap: METHODS names obstacle 7"));
  CHECK_THROWS_AS(look_at(sample("scenario1.dmap"), DecompositionMethod::paper), Error);
}

TEST_CASE("look: the choice cache shows compile's choice for the same bytes and compiler only", "[look][cache]") {
  // catch_main.cpp points DIFFEOMAP_CACHE_DIR at this test case's folder: it starts empty.
  const std::string file = copy_of("scenario1.geojson");
  const formats::Environment env = load_environment(file);
  REQUIRE(look_at_environment(env, DecompositionMethod::automatic).origin == LookOrigin::predicted);
  // A choice compile could have made (triangulation for the concave obstacle), remembered as
  // compile remembers it.
  formats::DmapFile map = quick_compile(env);
  REQUIRE(map.source_hash == formats::content_hash(formats::read_file(file)));
  REQUIRE(map.decompositions.size() == 1);
  map.decompositions[0].method = "triangulation";
  REQUIRE(remember_choice(map));
  const auto recalled = recall_choice(map.source_hash);
  REQUIRE(recalled);
  CHECK(recalled->at(0).method == "triangulation");

  const Look cached = look_at_environment(env, DecompositionMethod::automatic);
  CHECK(cached.origin == LookOrigin::compile_cache);
  CHECK(piece_count(cached.partition) ==
        decompose_polygon(env.obstacles[0].ring, DecompositionMethod::triangulation).pieces.size());
  // a named method is that method, whatever the cache holds
  CHECK(look_at_environment(env, DecompositionMethod::paper).origin == LookOrigin::named_method);

  // Other bytes (a trailing newline, the same environment): a prediction, not the cached choice.
  std::ofstream(file, std::ios::app) << "\n";
  const formats::Environment changed = load_environment(file);
  CHECK(look_at_environment(changed, DecompositionMethod::automatic).origin == LookOrigin::predicted);

  // Another compiler's entry for these bytes is not trusted.
  map.source_hash = changed.source_hash;
  map.generator = std::string(kCompilerGenerator) + "-other";
  REQUIRE(remember_choice(map));
  CHECK(!recall_choice(map.source_hash));
  CHECK(look_at_environment(changed, DecompositionMethod::automatic).origin == LookOrigin::predicted);
}

TEST_CASE("look: a cache folder that cannot be written is passed over", "[look][cache]") {
  const fs::path blocker = diffeomap::test::output_dir() / "not-a-folder";
  std::ofstream(blocker) << "x";
  ::setenv("DIFFEOMAP_CACHE_DIR", (blocker / "cache").c_str(), 1);
  const formats::Environment env = load_environment(sample("scenario2.geojson"));
  formats::DmapFile map = quick_compile(env);
  CHECK(!remember_choice(map));
  CHECK(!recall_choice(map.source_hash));
  map.source_hash.clear();  // compiled from memory: nothing to key by
  CHECK(!remember_choice(map));
}

TEST_CASE("look: the prediction takes another decomposition where the paper's cannot be collapsed", "[look]") {
  // Regression: --method paper refuses this comb, auto compiles it with another method for it.
  const formats::Environment env =
      load_environment(std::string(DIFFEOMAP_TEST_DATA) + "/env/paper_refuses_comb.geojson");
  CHECK_THROWS_AS(compile_plan(env, DecompositionMethod::paper), Error);
  const Partition predicted = decompose_as_compiled(env, DecompositionMethod::automatic);
  const CompilePlan plan = compile_plan(env, DecompositionMethod::automatic);
  REQUIRE(predicted.obstacles.size() == env.obstacles.size());
  bool other = false;
  for (std::size_t k = 0; k < env.obstacles.size(); ++k) {
    CHECK(predicted.obstacles[k].method == plan.methods[k]);
    other |= plan.methods[k] != DecompositionMethod::paper;
  }
  CHECK(other);
}

#ifdef DIFFEOMAP_MAPCOMPILER
TEST_CASE("mapcompiler diff: exit 0 when the same, 1 when they differ, 2 on an error; a picture only with -o",
          "[look][cli]") {
  const fs::path dir = diffeomap::test::output_dir();
  auto diff = [&](const std::string& args) { return test::run_captured(DIFFEOMAP_MAPCOMPILER, "diff " + args, dir); };
  const std::string s1 = quoted(sample("scenario1.geojson")), s2 = quoted(sample("scenario2.geojson"));

  const test::Run same = diff(s1 + " " + s1);
  CHECK(same.code == 0);
  CHECK_THAT(same.out, Catch::Contains("same decomposition: 0 piece(s) added, 0 removed, 0 polygon(s) changed"));
  CHECK(same.err.empty());

  auto pictures = [&dir] {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
    return n;
  };
  const int pictures_before = pictures();
  const test::Run other = diff(s1 + " " + s1 + " --method-b triangulation --json");
  CHECK(other.code == 1);
  const auto j = nlohmann::json::parse(other.out);
  CHECK(j.at("identical") == false);
  CHECK(j.at("polygons_changed") == 1);
  CHECK(j.at("pieces_added").get<int>() > 0);
  CHECK(j.at("pieces_removed").get<int>() > 0);
  CHECK(j.at("a").at("choice") == "predicted");
  CHECK(j.at("b").at("method") == "triangulation");
  CHECK(!j.contains("picture"));
  CHECK(pictures() == pictures_before);

  const std::string picture = (dir / "d.png").string();
  CHECK(diff(s1 + " " + s2 + " -o " + quoted(picture)).code == 1);
  CHECK(fs::exists(picture));

  const test::Run missing = diff(s1 + " " + quoted((dir / "none.geojson").string()));
  CHECK(missing.code == 2);
  CHECK_THAT(missing.err, Catch::Contains("none.geojson: cannot open file"));
  CHECK(std::count(missing.err.begin(), missing.err.end(), '\n') == 1);
  const test::Run method_on_map = diff(quoted(sample("scenario1.dmap")) + " " + s1 + " --method-a paper");
  CHECK(method_on_map.code == 2);
  CHECK_THAT(method_on_map.err, Catch::Contains("a compiled map shows its own decomposition"));
  CHECK(diff(s1).code == 2);  // a malformed command line
}

TEST_CASE("mapcompiler render and decompose of a .dmap show the map's own decomposition", "[look][cli]") {
  const fs::path dir = diffeomap::test::output_dir();
  auto mc = [&](const std::string& args) { return test::run_captured(DIFFEOMAP_MAPCOMPILER, args, dir); };
  const std::string env = copy_of("scenario2.geojson");
  const std::string map = (dir / "s2.dmap").string();
  REQUIRE(mc("compile " + quoted(env) + " -o " + quoted(map) + " --grid 33 -q").code == 0);
  const auto of_map = nlohmann::json::parse(mc("decompose " + quoted(map) + " --json").out);
  const auto of_env = nlohmann::json::parse(mc("decompose " + quoted(env) + " --json").out);
  CHECK(of_map.at("choice") == "map");
  CHECK(of_env.at("choice") == "compile cache");
  CHECK(of_map.at("methods") == of_env.at("methods"));
  CHECK(of_map.at("cells").size() == of_env.at("cells").size());
  const std::string a = (dir / "env.png").string(), b = (dir / "map.png").string();
  REQUIRE(mc("render " + quoted(env) + " -o " + quoted(a)).code == 0);
  REQUIRE(mc("render " + quoted(map) + " --show decomposition -o " + quoted(b)).code == 0);
  const ImageDiff pixels = compare_png(a, b, 24, (dir / "env-map-diff.png").string());
  CHECK(pixels.same_size);
  CHECK(pixels.differing_fraction < 1e-3);
  CHECK(mc("diff " + quoted(env) + " " + quoted(map)).code == 0);
  CHECK(mc("render " + quoted(env) + " --show phi -o " + quoted((dir / "x.png").string())).code == 1);
}
#endif
