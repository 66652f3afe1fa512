// `mapcompiler validate ENV [--json] [-o OUT.geojson]`: read, validate, normalise, report.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/text.hpp"

namespace diffeomap::app {
namespace {

struct ValidateOptions {
  std::string input;
  std::string output;
  bool json = false;
};

/// The bounding box of a ring in the local frame (metres) and in lon/lat: `validate` shows both.
void print_both_frames(const Ring& ring, const formats::GeoFrame& frame) {
  const Box2 local = bounding_box(ring);
  const Point2 &lo = local.min, &hi = local.max;
  double lon_lo = 180.0, lon_hi = -180.0, lat_lo = 90.0, lat_hi = -90.0;
  for (const auto& p : ring) {
    const formats::LonLat g = frame.to_lonlat(p);
    lon_lo = std::min(lon_lo, g.lon_deg);
    lon_hi = std::max(lon_hi, g.lon_deg);
    lat_lo = std::min(lat_lo, g.lat_deg);
    lat_hi = std::max(lat_hi, g.lat_deg);
  }
  std::printf("    local:   x %.3f .. %.3f m, y %.3f .. %.3f m (%.1f m x %.1f m)\n", lo.x(), hi.x(), lo.y(), hi.y(),
              hi.x() - lo.x(), hi.y() - lo.y());
  std::printf("    lon/lat: lon %.8f .. %.8f, lat %.8f .. %.8f\n", lon_lo, lon_hi, lat_lo, lat_hi);
  std::fflush(stdout);
}

/// Slivers, necks and narrow bays closer than compile's clearance, which compile would refuse:
/// one warning with their count and the first ten (lon/lat for a geographic environment).
std::string sliver_warning(const formats::Environment& env) {
  const double fraction = mapcompiler::TransformOptions{}.min_clearance;
  const auto close = mapcompiler::close_features(env, mapcompiler::compile_clearance(env), fraction);
  if (close.empty()) return "";
  std::vector<std::string> places;
  for (const auto& c : close) {
    places.push_back(printf_string("%.3g apart at (%.3f, %.3f)", c.distance, c.at.x(), c.at.y()));
    if (env.geo) places.back() += " = lon/lat " + formats::format_lonlat(env.geo->to_lonlat(c.at));
  }
  return with_listing(env.path + ": " + close.front().description +
                          "; compile will refuse it, and mapcompiler prepare closes such slivers (--gap)",
                      places, "places");
}

void run_validate(const ValidateOptions& o) {
  const formats::Environment env = mapcompiler::load_environment(o.input);
  for (const auto& w : env.warnings) std::cerr << "warning: " << w << "\n";
  if (const std::string w = sliver_warning(env); !w.empty()) std::cerr << "warning: " << w << "\n";
  const double region_area = signed_area(env.region);
  double obstacle_area = 0.0;
  for (const auto& ob : env.obstacles) obstacle_area += signed_area(ob.ring);
  const char* u = formats::to_string(env.units);
  if (!o.output.empty()) write_file_atomically(o.output, formats::to_geojson(env));
  if (o.json) {
    nlohmann::json j;
    auto ring = [](const Ring& r) {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& p : r) a.push_back({p.x(), p.y()});
      return a;
    };
    // A geographic environment: rings in the local frame (metres), and again in lon/lat.
    auto ring_lonlat = [&env](const Ring& r) {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& p : r) {
        const formats::LonLat g = env.geo->to_lonlat(p);
        a.push_back({g.lon_deg, g.lat_deg});
      }
      return a;
    };
    j["file"] = o.input;
    j["units"] = u;
    if (env.geo) j["crs"] = crs_json(*env.geo);
    j["region"] = {{"ring", ring(env.region)}};
    if (env.geo) j["region"]["ring_lonlat"] = ring_lonlat(env.region);
    j["obstacles"] = nlohmann::json::array();
    for (const auto& ob : env.obstacles) {
      j["obstacles"].push_back({{"ring", ring(ob.ring)}, {"features", ob.features}, {"name", ob.name}});
      if (env.geo) j["obstacles"].back()["ring_lonlat"] = ring_lonlat(ob.ring);
    }
    j["warnings"] = env.warnings;
    j["stats"] = {{"region_vertices", env.region.size()},
                  {"obstacles", env.obstacles.size()},
                  {"region_area", region_area},
                  {"obstacle_area", obstacle_area},
                  {"free_area", region_area - obstacle_area}};
    std::cout << j.dump(2) << "\n";
    return;
  }
  if (env.geo) {
    std::cout << o.input << ": valid environment (WGS84 lon/lat; local frame "
              << formats::to_string(env.geo->projection()) << " centred on "
              << formats::format_lonlat(env.geo->origin()) << ", units m)\n";
  } else {
    std::cout << o.input << ": valid environment (units " << u << ")\n";
  }
  std::cout << "  region:    " << env.region.size() << " vertices, area " << region_area << " "
            << u << "^2\n";
  if (env.geo) print_both_frames(env.region, *env.geo);
  for (size_t i = 0; i < env.obstacles.size(); ++i) {
    const auto& ob = env.obstacles[i];
    std::cout << "  obstacle " << i << ": " << ob.ring.size() << " vertices, area "
              << signed_area(ob.ring) << " " << u << "^2"
              << (ob.name.empty() ? "" : ", \"" + ob.name + "\"") << "\n";
    if (env.geo) print_both_frames(ob.ring, *env.geo);
  }
  std::cout << "  free space: area " << region_area - obstacle_area << " " << u << "^2 ("
            << std::round(1000.0 * (region_area - obstacle_area) / region_area) / 10.0
            << "% of the region)\n";
  if (!o.output.empty()) std::cout << "  wrote normalised environment to " << o.output << "\n";
}

}  // namespace

void register_validate(CLI::App& app) {
  auto opts = std::make_shared<ValidateOptions>();
  CLI::App* sub = app.add_subcommand(
      "validate",
      "Read an environment (GeoJSON or WKT), validate it with exact predicates and print the\n"
      "normalised form: counter-clockwise rings, repeated and collinear vertices removed,\n"
      "overlapping obstacles united, obstacles touching the boundary cut out as bays.\n"
      "Warnings go to stderr; a bad file gives one line naming feature, ring and vertex.");
  sub->add_option("ENV", opts->input, "environment file (.geojson, .json or .wkt)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_flag("--json", opts->json, "print the normalised environment and stats as JSON");
  sub->add_option("-o,--output", opts->output,
                  "also write the normalised environment as GeoJSON to this file");
  sub->callback([opts]() { run_validate(*opts); });
}

}  // namespace diffeomap::app
