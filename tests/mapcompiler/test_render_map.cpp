// Pictures of compiled maps (render_map, `mapcompiler render OUT.dmap`): layers really change the
// picture, output is deterministic, formats by extension, bad options and paths fail cleanly.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/render.hpp"
#include "diffeomap/mapcompiler/render_map.hpp"
#include "../common/test_output.hpp"

namespace fs = std::filesystem;
using namespace diffeomap;
using namespace diffeomap::mapcompiler;

namespace {
const std::string kGolden = std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap";

std::string out_dir() {
  const fs::path d = diffeomap::test::output_dir() / "render_map";
  fs::create_directories(d);
  return d.string();
}

MapRenderOptions small(unsigned layers) {
  MapRenderOptions o;
  o.width = 400;
  o.height = 200;
  o.layers = layers;
  o.cond_side = 40;
  return o;
}
}  // namespace

TEST_CASE("map layer names parse, unknown names are rejected") {
  CHECK(parse_map_layers("all") == map_layer_all);
  CHECK(parse_map_layers("warp,points") == (map_layer_warp | map_layer_points));
  CHECK(parse_map_layers("notext") == (map_layer_all & ~map_layer_text));
  CHECK_THROWS_WITH(parse_map_layers("warp,bogus"), Catch::Contains("bogus"));
  CHECK_THROWS_AS(parse_map_layers(""), Error);
}

TEST_CASE("every map layer changes the picture and rendering is deterministic") {
  const formats::DmapFile map = formats::read_dmap(kGolden);
  const std::string d = out_dir();
  const std::string base = d + "/frame.png";
  render_map(base, map, small(map_layer_points));
  for (const auto& [name, layer] : {std::pair{"warp", map_layer_warp}, std::pair{"cond", map_layer_cond}}) {
    const std::string with = d + "/" + name + ".png";
    render_map(with, map, small(map_layer_points | layer));
    const ImageDiff diff = compare_png(base, with, 8, d + "/" + name + "-diff.png");
    INFO(name);
    REQUIRE(diff.same_size);
    CHECK(diff.differing_fraction > 0.01);
  }
  const std::string again = d + "/frame-again.png";
  render_map(again, map, small(map_layer_points));
  const ImageDiff same = compare_png(base, again, 0, d + "/frame-again-diff.png");
  REQUIRE(same.same_size);
  CHECK(same.differing_fraction == 0.0);
}

TEST_CASE("map pictures: SVG by extension, unknown extension and unwritable path fail cleanly") {
  const formats::DmapFile map = formats::read_dmap(kGolden);
  const std::string d = out_dir();
  const std::string svg = d + "/map.svg";
  render_map(svg, map, small(map_layer_warp));
  std::ifstream in(svg);
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK(ss.str().find("<svg") != std::string::npos);

  const std::string bad = d + "/map.bmp";
  CHECK_THROWS_AS(render_map(bad, map, small(map_layer_warp)), Error);
  CHECK_FALSE(fs::exists(bad));
  const std::string nowhere = d + "/no/such/dir/map.png";
  CHECK_THROWS_AS(render_map(nowhere, map, small(map_layer_warp)), Error);
  CHECK_FALSE(fs::exists(nowhere));
  MapRenderOptions tiny = small(map_layer_warp);
  tiny.width = 10;
  CHECK_THROWS_AS(render_map(d + "/tiny.png", map, tiny), Error);
}

TEST_CASE("the heat map's saturation changes the cond picture; one at or below 1 is refused") {
  // cond_saturation: the comb's cond spans 1-1e4 (docs/transformation.md), the default 100 paints
  // everything near it the same dark red.
  const formats::DmapFile map = formats::read_dmap(kGolden);
  const std::string d = out_dir();
  MapRenderOptions wide = small(map_layer_cond);
  render_map(d + "/cond-100.png", map, wide);
  wide.cond_saturation = 1e4;
  render_map(d + "/cond-1e4.png", map, wide);
  const ImageDiff diff =
      compare_png(d + "/cond-100.png", d + "/cond-1e4.png", 8, d + "/cond-saturation-diff.png");
  REQUIRE(diff.same_size);
  CHECK(diff.differing_fraction > 0.01);
  wide.cond_saturation = 1.0;
  CHECK_THROWS_AS(render_map(d + "/cond-1.png", map, wide), Error);
}
