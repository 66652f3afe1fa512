// `prepare`: read → height filter → region → local frame → clean → check → normalise.
#include "diffeomap/mapcompiler/prepare.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/mapcompiler/transformation.hpp"
#include "diffeomap/text.hpp"
#include "prepare_internal.hpp"

namespace diffeomap::mapcompiler {
namespace {

using detail::SourceData;
using detail::SourcePolygon;

/// Default outward simplification of vector input, metres.
constexpr double kDefaultSimplifyM = 0.1;
/// Default outward simplification of occupancy grids, in cells: the inner corner of a one-cell
/// staircase lies 0.71 cells off its diagonal, so half a cell would leave every staircase.
constexpr double kDefaultSimplifyCells = 1.0;
/// The simplification tolerance and the gap are at least this many compile clearances.
constexpr double kClearancesPerTolerance = 4.0;

/// The input's length unit per metre: 1e-3 for planar km, 1 otherwise (geographic input is
/// projected to metres).
double unit_per_metre(const SourceData& data) {
  return !data.geographic && data.units == formats::Units::km ? 1e-3 : 1.0;
}

bool is_occupancy_yaml(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".yaml" || ext == ".yml";
}

/// Step: the height filter, judged per part before anything is united (taller parts win).
/// @param dropped_heights_m the heights of the parts left out, metres
void filter_by_height(std::vector<SourcePolygon>& parts, const HeightFilter& filter, PrepareReport& report,
                      std::vector<double>& dropped_heights_m) {
  std::vector<SourcePolygon> kept;
  for (auto& p : parts) {
    if (p.height_m) ++report.height_known;
    if (!filter.above_m) {
      kept.push_back(std::move(p));
      continue;
    }
    if (!p.height_m) {
      if (filter.unknown == UnknownHeight::keep) {
        ++report.height_unknown_kept;
        kept.push_back(std::move(p));
      } else {
        ++report.height_unknown_dropped;
      }
      continue;
    }
    if (*p.height_m >= *filter.above_m - filter.vertical_margin_m) {
      kept.push_back(std::move(p));
    } else {
      ++report.height_low_dropped;
      dropped_heights_m.push_back(std::round(*p.height_m * 10.0) / 10.0);  // 0.1 m: a short file
    }
  }
  parts = std::move(kept);
}

Box2 lonlat_box(const std::vector<SourcePolygon>& polys, bool outer_only) {
  Box2 box{{std::numeric_limits<double>::max(), std::numeric_limits<double>::max()},
           {-std::numeric_limits<double>::max(), -std::numeric_limits<double>::max()}};
  for (const auto& p : polys)
    for (size_t r = 0; r < (outer_only ? 1 : p.rings.size()); ++r)
      for (const auto& v : p.rings[r]) {
        box.min = box.min.cwiseMin(v);
        box.max = box.max.cwiseMax(v);
      }
  return box;
}

Ring rectangle(const Box2& b) { return {b.min, {b.max.x(), b.min.y()}, b.max, {b.min.x(), b.max.y()}}; }

/// The region in the input's coordinates, and a sentence saying where it came from; nullopt for
/// the default (the obstacles' box grown by the margin, which is built in the local frame).
std::optional<Ring> region_in_input(const SourceData& data, const PrepareOptions& o, PrepareReport& report,
                                    const std::string& path) {
  if (data.region) {
    report.region_source = "the feature with role = region (feature " + std::to_string(data.region->feature) + ")";
    return data.region->rings.front();
  }
  if (!o.region_file.empty()) {
    PrepareOptions ro;
    ro.planar_units = o.planar_units;
    PrepareReport unused;
    const SourceData r = detail::read_vector(o.region_file, ro, unused);
    if (r.region) {
      report.region_source = "--region " + o.region_file + " (its role = region feature)";
      return r.region->rings.front();
    }
    if (r.obstacles.empty()) throw Error(o.region_file + ": --region: the file has no polygon");
    report.region_source = "--region " + o.region_file + " (its first polygon)";
    return r.obstacles.front().rings.front();
  }
  if (o.bbox) {
    const auto& b = *o.bbox;
    if (!(b[0] < b[2] && b[1] < b[3])) throw Error(path + ": --bbox W,S,E,N needs W < E and S < N");
    report.region_source = "--bbox";
    return rectangle(Box2{{b[0], b[1]}, {b[2], b[3]}});
  }
  return std::nullopt;
}

void check_lonlat_range(const SourceData& data, const std::string& path) {
  if (!data.geographic) return;
  const Box2 b = lonlat_box(data.obstacles, false);
  if (data.obstacles.empty()) return;
  if (b.min.x() < -180.0 || b.max.x() > 180.0 || b.min.y() < -90.0 || b.max.y() > 90.0)
    throw Error(path + ": coordinates " + printf_string("(%g .. %g, %g .. %g)", b.min.x(), b.max.x(), b.min.y(), b.max.y()) +
                " are not lon/lat and the file names no coordinate reference system; give --units m or --units km "
                "for planar data");
}

std::vector<Ring> to_local(const std::vector<Ring>& rings, const std::optional<formats::GeoFrame>& frame) {
  if (!frame) return rings;
  std::vector<Ring> out;
  for (const auto& r : rings) {
    Ring q;
    for (const auto& p : r) q.push_back(frame->to_local({p.x(), p.y()}));
    out.push_back(std::move(q));
  }
  return out;
}

/// The environment as `compile` will read it: written and read back through the GeoJSON
/// writer and reader, then normalised with the exact predicates. Its rings replace env's (the
/// exact test drops the collinear vertices a staircase's simplification leaves); env keeps its
/// source features and names.
void normalise_in_place(formats::Environment& env, const std::string& path) {
  const std::string text = formats::to_geojson(env);
  try {
    formats::Environment exact = normalize_environment(formats::parse_environment(text, path));
    if (exact.obstacles.size() != env.obstacles.size())
      throw Error(path + ": " + std::to_string(env.obstacles.size()) + " obstacles normalised to " +
                  std::to_string(exact.obstacles.size()));
    env.region = exact.region;
    for (size_t i = 0; i < env.obstacles.size(); ++i) env.obstacles[i].ring = exact.obstacles[i].ring;
    env.warnings = exact.warnings;
  } catch (const Error& e) {
    throw Error(std::string("prepare could not clean every problem (please report this file): ") + e.what());
  }
}

/// Rounds of growing refused obstacles before prepare gives up (and says what is refused).
constexpr int kMaxConstructionRepairs = 24;
/// Simpler covers grow the tolerance by this factor per level; after kCoverLevels levels the
/// cover is the convex hull, which the construction always collapses (one piece).
constexpr double kCoverGrowth = 8.0;
constexpr int kCoverLevels = 2;

/// What compile's construction refused: the obstacle (its ring and a source feature), or a bay.
struct Refusal {
  std::string message;
  std::optional<Ring> ring;  ///< the refused obstacle, or the bay's cover; empty: unknown
  int feature = 0;
};

/// Runs compile's construction of the convex pieces and φ (compile_plan: no tables) and names
/// the polygon it refuses. For the name to say which obstacle, each obstacle is labelled by its
/// index here; a bay is located by the point its message gives.
std::optional<Refusal> construction_refusal(const formats::Environment& env) {
  formats::Environment labelled = env;
  for (size_t i = 0; i < labelled.obstacles.size(); ++i) labelled.obstacles[i].features = {static_cast<int>(i)};
  try {
    TransformOptions transform;
    transform.threads = default_threads();
    (void)compile_plan(labelled, DecompositionMethod::automatic, transform);
    return std::nullopt;
  } catch (const Error& e) {
    Refusal r;
    r.message = e.what();
    const std::string obstacle = "obstacle (feature ";
    if (const size_t at = r.message.find(obstacle); at != std::string::npos) {
      const size_t i = std::stoul(r.message.substr(at + obstacle.size()));
      if (i < env.obstacles.size()) {
        r.ring = env.obstacles[i].ring;
        r.feature = env.obstacles[i].features.empty() ? 0 : env.obstacles[i].features.front();
      }
    } else if (const size_t near = r.message.find("(near ("); near != std::string::npos &&
                                                              r.message.find("bay ") != std::string::npos) {
      // A bay: its convex hull (the hull of the region's outline around the named point) is
      // added as an obstacle across the region's edge, so the bay becomes convex.
      double x = 0, y = 0;
      if (std::sscanf(r.message.c_str() + near + 7, "%lf, %lf", &x, &y) == 2) r.ring = detail::bay_polygon(env.region, {x, y}, env.path);
    }
    return r;
  }
}

/// The environment one cleaning makes, normalised, with its report filled in.
struct Built {
  formats::Environment env;
};

Built build_environment(const std::string& input, const SourceData& data, const PrepareOptions& options,
                        const Ring& region, const std::optional<formats::GeoFrame>& frame,
                        const std::vector<detail::LocalPolygon>& local, const std::vector<detail::LocalPolygon>& covers,
                        const detail::CleanParams& params, const std::vector<double>& dropped_heights_m,
                        PrepareReport& report) {
  const double unit_per_m = unit_per_metre(data);
  detail::CleanResult cleaned = detail::clean(region, local, params, input, covers);

  // Back to metres for the report.
  const double m2_per_unit2 = 1.0 / (unit_per_m * unit_per_m);
  for (auto& c : cleaned.changes) {
    c.area_m2 *= m2_per_unit2;
    c.largest_area_m2 *= m2_per_unit2;
  }
  report.changes = cleaned.changes;
  report.unreachable_area_m2 = 0.0;
  for (const auto& c : report.changes)
    if (c.unreachable) report.unreachable_area_m2 += c.area_m2;
  report.free_area_before_m2 = cleaned.free_area_before * m2_per_unit2;
  report.free_area_after_m2 = cleaned.free_area_after * m2_per_unit2;
  report.uncovered_area_m2 = cleaned.uncovered_area * m2_per_unit2;

  formats::Environment env;
  env.path = input;
  env.units = data.geographic ? formats::Units::m : data.units;
  env.geo = frame;
  env.region = cleaned.region;
  env.prepared_for_height_m = options.height.above_m;
  env.prepared = {options.height.vertical_margin_m, dropped_heights_m};
  std::map<int, std::string> names;
  std::map<int, std::optional<double>> heights;  // per source feature: its tallest part, if all known
  for (const auto& p : data.obstacles) {
    if (!p.name.empty()) names.emplace(p.feature, p.name);
    auto [it, fresh] = heights.emplace(p.feature, p.height_m);
    if (!fresh) it->second = it->second && p.height_m ? std::optional<double>(std::max(*it->second, *p.height_m))
                                                      : std::nullopt;
  }
  for (size_t i = 0; i < cleaned.obstacles.size(); ++i) {
    formats::Obstacle ob;
    ob.ring = cleaned.obstacles[i];
    ob.features = cleaned.features[i];
    for (int f : ob.features)
      if (auto it = names.find(f); it != names.end()) {
        ob.name = it->second;
        break;
      }
    // The tallest source part, when every source's height is known (no-fly zones have none).
    ob.height_m = ob.features.empty() ? std::nullopt : std::optional<double>(0.0);
    for (int f : ob.features) {
      const auto it = heights.find(f);
      const std::optional<double> h = it == heights.end() ? std::nullopt : it->second;
      ob.height_m = h && ob.height_m ? std::optional<double>(std::max(*h, *ob.height_m)) : std::nullopt;
    }
    env.obstacles.push_back(std::move(ob));
  }
  normalise_in_place(env, input);
  report.obstacles_out = static_cast<int>(env.obstacles.size());
  report.vertices_out = static_cast<int>(env.region.size());
  for (const auto& o : env.obstacles) report.vertices_out += static_cast<int>(o.ring.size());
  if (report.uncovered_area_m2 > cleaned.coverage_tolerance * m2_per_unit2)
    throw Error(input + ": internal error: the prepared obstacles leave " +
                printf_string("%.3g m^2", report.uncovered_area_m2) + " of the original ones in the free space");
  return {std::move(env)};
}

}  // namespace

PreparedEnvironment prepare_environment(const std::string& input, const PrepareOptions& options) {
  PrepareReport report;
  report.input = input;
  report.prepared_for_height_m = options.height.above_m;
  SourceData data = is_occupancy_yaml(input) ? detail::read_occupancy_grid(input, options, report)
                                             : detail::read_vector(input, options, report);
  report.source_kind = data.kind;
  check_lonlat_range(data, input);
  std::vector<double> dropped_heights_m;
  filter_by_height(data.obstacles, options.height, report, dropped_heights_m);
  std::sort(dropped_heights_m.rbegin(), dropped_heights_m.rend());
  if (!options.no_fly_file.empty()) {
    PrepareOptions nf;
    nf.planar_units = data.geographic ? std::nullopt : std::optional<formats::Units>(data.units);
    PrepareReport unused;
    SourceData zones = detail::read_vector(options.no_fly_file, nf, unused);
    if (zones.region) zones.obstacles.push_back(*zones.region);
    report.no_fly_polygons = static_cast<int>(zones.obstacles.size());
    for (auto& z : zones.obstacles) {
      z.feature = -1 - z.feature;  // no-fly features are named by negative indices: -1 - index
      data.obstacles.push_back(std::move(z));
    }
  }

  // The region and the local frame: a geographic input is projected about the region's centre.
  std::optional<Ring> region_input = region_in_input(data, options, report, input);
  std::optional<formats::GeoFrame> frame;
  const double unit_per_m = unit_per_metre(data);
  if (data.geographic) {
    Box2 b;
    if (region_input) {
      b = bounding_box(*region_input);
    } else {
      if (data.obstacles.empty()) throw Error(input + ": no polygon to prepare and no region given");
      b = lonlat_box(data.obstacles, true);
    }
    frame.emplace(data.projection_origin ? *data.projection_origin
                                         : formats::LonLat{0.5 * (b.min.x() + b.max.x()), 0.5 * (b.min.y() + b.max.y())});
  }
  std::vector<detail::LocalPolygon> local;
  for (const auto& p : data.obstacles) local.push_back({to_local(p.rings, frame), p.feature});
  Ring region;
  if (region_input) {
    region = to_local({*region_input}, frame).front();
  } else {
    if (local.empty()) throw Error(input + ": no polygon to prepare and no region given");
    Box2 b{local[0].rings[0][0], local[0].rings[0][0]};
    for (const auto& p : local)
      for (const auto& v : p.rings[0]) b = {b.min.cwiseMin(v), b.max.cwiseMax(v)};
    region = rectangle(inflated(b, options.region_margin_m * unit_per_m));
    report.region_source = "the obstacles' bounding box grown by " + printf_string("%g", options.region_margin_m) + " m";
  }

  detail::CleanParams params;
  params.gap = options.gap_m * unit_per_m;
  const double simplify_m = options.simplify_m ? *options.simplify_m
                            : data.pixel_m     ? kDefaultSimplifyCells * *data.pixel_m
                                               : kDefaultSimplifyM;
  params.simplify = simplify_m * unit_per_m;
  // compile refuses pieces thinner than its clearance; vertices closer than a few clearances to
  // their neighbours' line make such pieces, so the simplification removes at least those.
  params.clearance = TransformOptions{}.min_clearance * bounding_box(region).extent().norm();
  params.simplify = std::max(params.simplify, kClearancesPerTolerance * params.clearance);
  params.gap = std::max(params.gap, kClearancesPerTolerance * params.clearance);
  params.min_area = options.min_area_m2 * unit_per_m * unit_per_m;
  if (options.keep) {
    const Point2 k{(*options.keep)[0], (*options.keep)[1]};
    params.keep = frame ? frame->to_local({k.x(), k.y()}) : k;
  }
  // Clean, then ask compile's construction (pieces and φ, no tables) whether it accepts the
  // result; an obstacle it refuses gets a simpler cover (grown more each time, at last its
  // convex hull) and everything is cleaned again.
  std::vector<detail::LocalPolygon> covers;
  std::vector<std::pair<Point2, int>> repaired;  // a point of each refused obstacle, its level
  PrepareChange grown{"obstacles compile's construction refused, covered by a simpler shape", 0, 0.0, 0.0, {0, 0}};
  for (int attempt = 0;; ++attempt) {
    Built built = build_environment(input, data, options, region, frame, local, covers, params, dropped_heights_m,
                                    report);
    if (!options.construction_check) return {std::move(built.env), std::move(report)};
    const std::optional<Refusal> refused = construction_refusal(built.env);
    if (!refused) {
      if (grown.count) report.changes.push_back(grown);
      return {std::move(built.env), std::move(report)};
    }
    if (attempt == kMaxConstructionRepairs || !refused->ring) {
      report.construction_refusal = refused->message;
      if (grown.count) report.changes.push_back(grown);
      return {std::move(built.env), std::move(report)};
    }
    int level = 0;
    for (const auto& [at, l] : repaired)
      if (point_in_ring(at, *refused->ring)) level = std::max(level, l + 1);
    const double tolerance = level < kCoverLevels ? params.simplify * std::pow(kCoverGrowth, level + 1)
                                                  : std::numeric_limits<double>::infinity();
    double added = 0.0;
    for (const Ring& cover : detail::simpler_cover(*refused->ring, tolerance, input)) {
      covers.push_back({{cover}, refused->feature});
      added += std::abs(signed_area(cover));
    }
    added = (added - std::abs(signed_area(*refused->ring))) / (unit_per_m * unit_per_m);
    ++grown.count;
    grown.area_m2 += added;
    if (added >= grown.largest_area_m2) {
      grown.largest_area_m2 = added;
      grown.largest_at = point_inside(*refused->ring);
    }
    repaired.emplace_back(grown.largest_at, level);
  }
}


std::string format_report(const PrepareReport& r, const formats::Environment& env) {
  std::ostringstream s;
  auto where = [&](const Point2& p) {
    std::string at = printf_string("(%.2f, %.2f) %s", p.x(), p.y(), formats::to_string(env.units));
    if (env.geo) at += " = lon/lat " + formats::format_lonlat(env.geo->to_lonlat(p));
    return at;
  };
  s << r.input << ": " << r.source_kind << "\n";
  s << "  read:      " << r.features_read << " features, " << r.polygons_read << " polygons";
  if (r.lines_skipped || r.points_skipped || r.empty_skipped)
    s << " (skipped: " << r.lines_skipped << " lines, " << r.points_skipped << " points, " << r.empty_skipped
      << " without geometry)";
  s << "\n";
  if (r.no_fly_polygons) s << "  no-fly:    " << r.no_fly_polygons << " polygons, obstacles at any height\n";
  if (r.prepared_for_height_m) {
    s << "  heights:   for flight at " << printf_string("%g", *r.prepared_for_height_m) << " m: " << r.height_low_dropped
      << " lower parts dropped, " << r.height_known << " with a height, " << r.height_unknown_kept
      << " without one kept, " << r.height_unknown_dropped << " without one dropped\n";
  }
  if (r.height_bad_values) {
    s << "  heights:   " << r.height_bad_values << " values did not parse (taken as unknown):";
    for (const auto& e : r.height_bad_examples) s << " " << e << ";";
    s << "\n";
  }
  s << "  region:    " << r.region_source << "\n";
  for (const auto& c : r.changes) {
    s << "  changed:   " << c.kind << ": " << c.count;
    if (c.area_m2 != 0.0) s << printf_string(", %.2f m^2", c.area_m2);
    if (c.count > 0) s << printf_string("; largest %.2f m^2 at ", c.largest_area_m2) << where(c.largest_at);
    s << "\n";
  }
  const double lost = r.free_area_before_m2 - r.free_area_after_m2;
  const double cleaning = lost - r.unreachable_area_m2;
  s << printf_string("  free area: %.1f m^2 of %.1f m^2 kept; lost %.1f m^2 (%.2f %%) to cleaning and %.1f m^2 "
                     "(%.2f %%) unreachable (courtyards, pockets); originals covered: %s\n",
                     r.free_area_after_m2, r.free_area_before_m2, cleaning,
                     r.free_area_before_m2 > 0 ? 100.0 * cleaning / r.free_area_before_m2 : 0.0, r.unreachable_area_m2,
                     r.free_area_before_m2 > 0 ? 100.0 * r.unreachable_area_m2 / r.free_area_before_m2 : 0.0,
                     r.uncovered_area_m2 <= 0.0 ? "yes" : printf_string("yes (to %.2g m^2)", r.uncovered_area_m2).c_str());
  s << "  wrote:     " << r.obstacles_out << " obstacles, " << r.vertices_out << " vertices\n";
  return s.str();
}

}  // namespace diffeomap::mapcompiler
