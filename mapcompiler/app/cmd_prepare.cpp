// `mapcompiler prepare INPUT -o ENV.geojson`: real data (any GDAL vector file, a ROS map) to an
// environment that `compile` accepts.
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "diffeomap/mapcompiler/prepare.hpp"

namespace diffeomap::app {
namespace {

struct PrepareCommand {
  std::string input, output, units, unknown_height = "keep", unknown_cells = "obstacle";
  std::vector<double> bbox, keep;
  std::optional<double> simplify;
  bool json = false;
  mapcompiler::PrepareOptions options;
};

nlohmann::json report_json(const mapcompiler::PrepareReport& r, const formats::Environment& env) {
  nlohmann::json changes = nlohmann::json::array();
  for (const auto& c : r.changes) {
    nlohmann::json j = {{"kind", c.kind},
                        {"count", c.count},
                        {"area_m2", c.area_m2},
                        {"largest_area_m2", c.largest_area_m2},
                        {"largest_at", {c.largest_at.x(), c.largest_at.y()}},
                        {"unreachable", c.unreachable}};
    if (env.geo) {
      const formats::LonLat g = env.geo->to_lonlat(c.largest_at);
      j["largest_at_lonlat"] = {g.lon_deg, g.lat_deg};
    }
    changes.push_back(j);
  }
  nlohmann::json j = {
      {"input", r.input},
      {"source", r.source_kind},
      {"region", r.region_source},
      {"read",
       {{"features", r.features_read},
        {"polygons", r.polygons_read},
        {"lines_skipped", r.lines_skipped},
        {"points_skipped", r.points_skipped},
        {"empty_skipped", r.empty_skipped},
        {"no_fly_polygons", r.no_fly_polygons}}},
      {"heights",
       {{"known", r.height_known},
        {"unknown_kept", r.height_unknown_kept},
        {"unknown_dropped", r.height_unknown_dropped},
        {"low_dropped", r.height_low_dropped},
        {"bad_values", r.height_bad_values},
        {"bad_examples", r.height_bad_examples}}},
      {"changes", changes},
      {"free_area_before_m2", r.free_area_before_m2},
      {"free_area_after_m2", r.free_area_after_m2},
      {"free_area_lost_fraction",
       r.free_area_before_m2 > 0 ? (r.free_area_before_m2 - r.free_area_after_m2) / r.free_area_before_m2 : 0.0},
      {"uncovered_area_m2", r.uncovered_area_m2},
      {"unreachable_area_m2", r.unreachable_area_m2},
      {"free_area_lost_to_cleaning_fraction",
       r.free_area_before_m2 > 0
           ? (r.free_area_before_m2 - r.free_area_after_m2 - r.unreachable_area_m2) / r.free_area_before_m2
           : 0.0},
      {"obstacles", r.obstacles_out},
      {"vertices", r.vertices_out}};
  if (r.prepared_for_height_m) j["prepared_for_height_m"] = *r.prepared_for_height_m;
  j["construction_refusal"] = r.construction_refusal;
  return j;
}

void run_prepare(PrepareCommand& c) {
  auto& o = c.options;
  if (!c.units.empty()) o.planar_units = c.units == "km" ? formats::Units::km : formats::Units::m;
  if (!c.bbox.empty()) o.bbox = std::array<double, 4>{c.bbox[0], c.bbox[1], c.bbox[2], c.bbox[3]};
  if (!c.keep.empty()) o.keep = std::array<double, 2>{c.keep[0], c.keep[1]};
  o.simplify_m = c.simplify;
  o.height.unknown = c.unknown_height == "drop" ? mapcompiler::UnknownHeight::drop : mapcompiler::UnknownHeight::keep;
  o.unknown_cells = c.unknown_cells == "free" ? mapcompiler::UnknownCells::free : mapcompiler::UnknownCells::obstacle;
  const mapcompiler::PreparedEnvironment prepared = mapcompiler::prepare_environment(c.input, o);
  if (!prepared.report.construction_refusal.empty())
    std::cerr << "warning: " << c.output << ": compile will refuse it: " << prepared.report.construction_refusal
              << "\n";
  write_file_atomically(c.output, formats::to_geojson(prepared.environment));
  if (c.json) {
    nlohmann::json j = report_json(prepared.report, prepared.environment);
    j["output"] = c.output;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << mapcompiler::format_report(prepared.report, prepared.environment) << "  output:    " << c.output
              << " (mapcompiler compile " << c.output << " -o MAP.dmap)\n";
  }
}

}  // namespace

void register_prepare(CLI::App& app) {
  auto c = std::make_shared<PrepareCommand>();
  auto& o = c->options;
  CLI::App* sub = app.add_subcommand(
      "prepare",
      "Turn real data into an environment that compile accepts, with no hand edits: any vector\n"
      "file GDAL reads (GeoJSON, Shapefile, GeoPackage, KML, OSM XML/PBF, CSV with WKT; any CRS,\n"
      "reprojected to WGS84 lon/lat) or a ROS map_server occupancy grid (MAP.yaml + its image).\n"
      "Every polygon is an obstacle. The cleaning only ever grows obstacles, so no point of an\n"
      "original obstacle ends up in the free space: it makes polygons valid, unites overlapping and\n"
      "touching ones, fills holes and courtyards, simplifies outward, closes gaps, slivers and point\n"
      "touches narrower than --gap (round closing; corners it would only round are left alone),\n"
      "and keeps one connected free space (the largest, or the one holding --keep). The summary has\n"
      "one line per kind of change with its largest place in lon/lat. See docs/real-places.md.");
  sub->add_option("INPUT", c->input, "vector file, or a ROS map_server .yaml")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--output", c->output, "environment to write (GeoJSON form 1, lon/lat for geographic input)")
      ->required();
  sub->add_option("--layer", o.layer, "read only this layer (OSM files: multipolygons holds the areas)");
  sub->add_option("--where", o.where, "attribute filter as for ogr2ogr -where, e.g. \"building IS NOT NULL\"");
  sub->add_option("--units", c->units, "the coordinates are planar, in this unit (no reprojection)")
      ->check(CLI::IsMember({"m", "km"}));
  auto* region = sub->add_option("--region", o.region_file, "file whose region feature (or first polygon) is the region")
                     ->check(CLI::ExistingFile);
  sub->add_option("--bbox", c->bbox, "region W,S,E,N (lon/lat, or planar units)")
      ->delimiter(',')
      ->expected(4)
      ->excludes(region);
  sub->add_option("--region-margin", o.region_margin_m,
                  "with no region given: the obstacles' bounding box grown by this, m")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--gap", o.gap_m, "close gaps, necks and point touches narrower than this, m")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--simplify", c->simplify,
                  "outward simplification tolerance, m (default 0.1 m; 1 cell for occupancy grids, whose\n"
                  "staircase corners lie 0.71 cells off the diagonal)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--min-area", o.min_area_m2, "drop obstacles smaller than this, m^2 (0: keep all; dropping\n"
                                                "breaks the covering guarantee for them)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--keep", c->keep, "keep the free component holding this point (lon,lat or x,y)")
      ->delimiter(',')
      ->expected(2);
  sub->add_option("--above", o.height.above_m,
                  "flight altitude H, m: keep only parts at least H - --vertical-margin tall (and those with no\n"
                  "height, see --unknown-height); the output records prepared_for_height_m")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--vertical-margin", o.height.vertical_margin_m, "with --above: parts this close below H still count, m")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--height-field", o.height.height_field,
                  "read the height from this field (default: height, height_m, building:height, then\n"
                  "building:levels x --level-height); values like \"12\", \"12 m\", \"40'\", \"40 ft\"");
  sub->add_option("--level-height", o.height.level_height_m, "metres per building:levels")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--unknown-height", c->unknown_height, "with --above: parts with no height are kept (unsafe to drop) or dropped")
      ->capture_default_str()
      ->check(CLI::IsMember({"keep", "drop"}));
  sub->add_option("--no-fly", o.no_fly_file, "polygons that are obstacles at any height, united in after the height filter")
      ->check(CLI::ExistingFile);
  sub->add_option("--unknown", c->unknown_cells, "occupancy grids: unknown cells are obstacles or free")
      ->capture_default_str()
      ->check(CLI::IsMember({"obstacle", "free"}));
  sub->add_flag("--no-construction-check", [c](std::int64_t) { c->options.construction_check = false; },
                "skip building compile's convex pieces and phi (no tables) on the result; by default an\n"
                "obstacle the construction refuses gets a simpler cover (grown more each round, at last its\n"
                "convex hull) until it is accepted, and what is still refused is reported");
  sub->add_flag("--json", c->json, "print the report as JSON");
  sub->callback([c]() { run_prepare(*c); });
}

}  // namespace diffeomap::app
