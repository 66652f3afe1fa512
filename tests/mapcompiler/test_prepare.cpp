// `mapcompiler prepare` (issue 31, heights issue 38): real, messy data to an environment that
// `compile` accepts. The library (prepare_environment) is held to its guarantees on generated
// messy scenes (fixed seeds): it succeeds, its output normalises without further unions, no point
// of an original obstacle ends up in the free space, little free area is lost to cleaning, and a
// prepared file prepares to itself; a few compile. Named regressions pin the cases that broke
// real files (shared walls 1.8 cm apart, point touches, courtyards, holes, parts outside the
// region, non-UTF-8 GeoJSON, ROS maps with negate, overpass exports), and the height filter.
// Every input is written at test time into a folder of its own (scratch()).
#include <unistd.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../common/cli_run.hpp"
#include "../common/error_checks.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/environment.hpp"
#include "diffeomap/formats/geo.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/prepare.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using nlohmann::json;
namespace fs = std::filesystem;
namespace mc = diffeomap::mapcompiler;

namespace {

// ---------------------------------------------------------------------------------------------
// Scratch folders, files, the CLI

/// A fresh folder for one test: below the test output, named by the test, this process and a
/// counter, so that no two tests (nor two runs of one) ever share a folder.
fs::path scratch(const std::string& name) {
  static std::atomic<int> counter{0};
  std::string safe;
  for (char c : name) safe += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  const fs::path dir = diffeomap::test::output_dir() / "prepare" /
                       (safe + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

test::Run mapcompiler_cli(const std::string& args, const fs::path& dir) {
  return test::run_captured(DIFFEOMAP_MAPCOMPILER, args, dir);
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream s(text);
  for (std::string l; std::getline(s, l);) v.push_back(l);
  return v;
}

// ---------------------------------------------------------------------------------------------
// Scenes: features in local metres, written as planar GeoJSON or as lon/lat

/// One input feature. Polygons: `polygons` (each outer ring then holes); Point / LineString:
/// `points`. Coordinates are local metres.
struct Feature {
  std::string type = "Polygon";  ///< Polygon, MultiPolygon, Point, LineString
  std::vector<std::vector<Ring>> polygons;
  std::vector<Point2> points;
  json props = json::object();
};

Feature polygon(std::vector<Ring> rings, json props = json::object()) {
  Feature f;
  f.polygons.push_back(std::move(rings));
  f.props = std::move(props);
  return f;
}

Ring rect(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

/// Where the scene's metres go: planar metres as they are, or lon/lat about this origin.
const formats::LonLat kOrigin{14.0, 46.0};

struct Writer {
  std::optional<formats::GeoFrame> frame;  ///< lon/lat output about kOrigin; empty: planar metres
  json position(const Point2& p) const {
    if (!frame) return json::array({p.x(), p.y()});
    const formats::LonLat g = frame->to_lonlat(p);
    return json::array({g.lon_deg, g.lat_deg});
  }
  json ring(const Ring& r) const {
    json a = json::array();
    for (const auto& p : r) a.push_back(position(p));
    a.push_back(position(r.front()));
    return a;
  }
  json polygon(const std::vector<Ring>& rings) const {
    json a = json::array();
    for (const auto& r : rings) a.push_back(ring(r));
    return a;
  }
  std::string geojson(const std::vector<Feature>& features) const {
    json fs_ = json::array();
    for (const auto& f : features) {
      json g;
      if (f.type == "Polygon") {
        g = {{"type", "Polygon"}, {"coordinates", polygon(f.polygons.at(0))}};
      } else if (f.type == "MultiPolygon") {
        json parts = json::array();
        for (const auto& p : f.polygons) parts.push_back(polygon(p));
        g = {{"type", "MultiPolygon"}, {"coordinates", parts}};
      } else if (f.type == "Point") {
        g = {{"type", "Point"}, {"coordinates", position(f.points.at(0))}};
      } else {
        json line = json::array();
        for (const auto& p : f.points) line.push_back(position(p));
        g = {{"type", "LineString"}, {"coordinates", line}};
      }
      fs_.push_back({{"type", "Feature"}, {"properties", f.props}, {"geometry", g}});
    }
    json doc = {{"type", "FeatureCollection"}, {"features", fs_}};
    if (!frame) doc["units"] = "m";  // documentation only: GDAL ignores it (options.planar_units)
    return doc.dump();
  }
  /// A scene point (local metres) in the prepared environment's frame.
  Point2 to_prepared(const Point2& p, const formats::Environment& env) const {
    if (!frame) return p;
    REQUIRE(env.geo);
    return env.geo->to_local(frame->to_lonlat(p));
  }
};

Writer planar() { return Writer{}; }
Writer lonlat() { return Writer{formats::GeoFrame(kOrigin)}; }

/// Options for an input written by `w`: planar metres need planar_units (GDAL ignores "units").
mc::PrepareOptions options_for(const Writer& w) {
  mc::PrepareOptions o;
  if (!w.frame) o.planar_units = formats::Units::m;
  return o;
}

// ---------------------------------------------------------------------------------------------
// Geometry of the prepared environment

double segment_distance(const Point2& p, const Point2& a, const Point2& b) {
  const Vector2 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

double ring_distance(const Ring& r, const Point2& p) {
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < r.size(); ++i) d = std::min(d, segment_distance(p, r[i], r[(i + 1) % r.size()]));
  return d;
}

/// Distance from p to the nearest boundary (region or obstacle) of the environment.
double boundary_distance(const formats::Environment& env, const Point2& p) {
  double d = ring_distance(env.region, p);
  for (const auto& o : env.obstacles) d = std::min(d, ring_distance(o.ring, p));
  return d;
}

/// True when p is in the free space: inside the region, outside every obstacle.
bool is_free(const formats::Environment& env, const Point2& p) {
  if (!point_in_ring(p, env.region)) return false;
  for (const auto& o : env.obstacles)
    if (point_in_ring(p, o.ring)) return false;
  return true;
}

/// Free, and clearly so (more than `margin` from every boundary).
bool clearly_free(const formats::Environment& env, const Point2& p, double margin = 1e-3) {
  return is_free(env, p) && boundary_distance(env, p) > margin;
}

/// Clearly not free: inside an obstacle or outside the region, more than `margin` from a boundary.
bool clearly_blocked(const formats::Environment& env, const Point2& p, double margin = 1e-3) {
  return !is_free(env, p) && boundary_distance(env, p) > margin;
}

int total_vertices(const formats::Environment& env) {
  int n = static_cast<int>(env.region.size());
  for (const auto& o : env.obstacles) n += static_cast<int>(o.ring.size());
  return n;
}

double total_perimeter(const formats::Environment& env) {
  auto length = [](const Ring& r) {
    double l = 0.0;
    for (size_t i = 0; i < r.size(); ++i) l += (r[(i + 1) % r.size()] - r[i]).norm();
    return l;
  };
  double l = length(env.region);
  for (const auto& o : env.obstacles) l += length(o.ring);
  return l;
}

double total_obstacle_area(const formats::Environment& env) {
  double a = 0.0;
  for (const auto& o : env.obstacles) a += std::abs(signed_area(o.ring));
  return a;
}

const mc::PrepareChange* change_of(const mc::PrepareReport& r, const std::string& fragment) {
  for (const auto& c : r.changes)
    if (c.kind.find(fragment) != std::string::npos) return &c;
  return nullptr;
}

std::string kinds(const mc::PrepareReport& r) {
  std::string s;
  for (const auto& c : r.changes) s += "[" + c.kind + ": " + std::to_string(c.count) + "] ";
  return s;
}

/// The prepared environment as `compile` reads it: written, parsed, normalised.
formats::Environment renormalised(const formats::Environment& env) {
  return mc::normalize_environment(formats::parse_environment(formats::to_geojson(env), env.path));
}

/// Writes a prepared environment and prepares it again with the same options.
mc::PreparedEnvironment prepare_again(const mc::PreparedEnvironment& first, const fs::path& dir,
                                      const mc::PrepareOptions& options) {
  const fs::path path = dir / "prepared.geojson";
  write_text(path, formats::to_geojson(first.environment));
  return mc::prepare_environment(path.string(), options);
}

mc::CompileOptions small_compile() {
  mc::CompileOptions o;
  o.tabulate.grid_n = 64;
  o.tabulate.threads = 1;
  return o;  // verify stays on, as in `mapcompiler compile`
}

// ---------------------------------------------------------------------------------------------
// The generator of messy scenes

/// Placement of one component: rotation by `angle` about the origin, then a shift to `centre`.
struct Place {
  Point2 centre;
  double angle;
  Point2 operator()(const Point2& p) const {
    const double c = std::cos(angle), s = std::sin(angle);
    return centre + Point2(c * p.x() - s * p.y(), s * p.x() + c * p.y());
  }
  Ring operator()(const Ring& r) const {
    Ring out;
    for (const auto& p : r) out.push_back((*this)(p));
    return out;
  }
};

/// A scene: the region (a role=region feature) and the obstacle features.
struct Scene {
  Ring region;
  std::vector<Feature> obstacles;
  std::vector<std::string> components;  ///< what was generated, for messages
};

enum Component { kSharedWalls, kCornerTouch, kCourtyard, kOverlapping, kSliver, kHole, kComponentKinds };
const char* const kComponentNames[] = {"shared walls", "corner touch", "courtyard", "overlapping parts", "sliver",
                                       "hole"};

/// Generates one component centred on the origin (before placement), at most 40 m x 40 m.
std::vector<Feature> component(Component kind, std::mt19937_64& rng) {
  auto U = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  auto offset = [&](double magnitude) {  // a node offset of the given length in a random direction
    const double t = U(0.0, 2.0 * kPi);
    return Point2(magnitude * std::cos(t), magnitude * std::sin(t));
  };
  std::vector<Feature> out;
  json building = {{"building", "yes"}};
  switch (kind) {
    case kSharedWalls: {  // a row of terraced houses; each shared wall drawn twice, 1.8 cm apart
      const int n = std::uniform_int_distribution<int>(3, 5)(rng);
      const double depth = U(8.0, 12.0);
      std::vector<double> x{-18.0};
      for (int i = 0; i < n; ++i) x.push_back(x.back() + U(5.0, 36.0 / n));
      for (int i = 0; i < n; ++i) {
        Ring r = rect(x[i], -0.5 * depth, x[i + 1], 0.5 * depth);
        if (i > 0) {  // the left wall's nodes: the neighbour's right wall, 1.8 cm off
          r[0] += offset(0.018);
          r[3] += offset(0.018);
        }
        out.push_back(polygon({r}, building));
      }
      break;
    }
    case kCornerTouch: {  // two squares sharing exactly one corner
      const double s = U(8.0, 12.0), t = U(6.0, 12.0);
      out.push_back(polygon({rect(-s, -s, 0.0, 0.0)}, building));
      out.push_back(polygon({rect(0.0, 0.0, t, t)}, building));
      break;
    }
    case kCourtyard: {  // a yard enclosed by four buildings; shared corners sometimes 1 cm off
      const double h = U(14.0, 18.0), w = U(4.0, 7.0);
      const bool jitter = U(0.0, 1.0) < 0.5;
      auto j = [&](Point2 p) { return jitter ? Point2(p + offset(0.01)) : p; };
      out.push_back(polygon({rect(-h, -h, h, -h + w)}, building));  // south
      out.push_back(polygon({rect(-h, h - w, h, h)}, building));    // north
      Ring west = rect(-h, -h + w, -h + w, h - w), east = rect(h - w, -h + w, h, h - w);
      for (auto* r : {&west, &east})
        for (auto& p : *r) p = j(p);
      out.push_back(polygon({west}, building));
      out.push_back(polygon({east}, building));
      break;
    }
    case kOverlapping: {  // building:part polygons overlapping each other
      out.push_back(polygon({rect(-10.0, -8.0, U(2.0, 10.0), U(0.0, 8.0))}, building));
      const int n = std::uniform_int_distribution<int>(1, 3)(rng);
      for (int i = 0; i < n; ++i) {
        const double x = U(-12.0, 4.0), y = U(-10.0, 2.0);
        Ring r = rect(x, y, x + U(4.0, 12.0), y + U(4.0, 12.0));
        out.push_back(polygon({r}, {{"building:part", "yes"}}));
      }
      break;
    }
    case kSliver: {  // two buildings 1-2 cm apart
      const double gap = U(0.01, 0.02), y0 = U(-4.0, 0.0);
      out.push_back(polygon({rect(-12.0, -6.0, 0.0, 6.0)}, building));
      out.push_back(polygon({rect(gap, y0 - 5.0, gap + U(6.0, 12.0), y0 + 7.0)}, building));
      break;
    }
    case kHole: {  // a building with an inner courtyard drawn as a hole
      const double h = U(8.0, 12.0), k = U(2.0, 4.0), cx = U(-2.0, 2.0), cy = U(-2.0, 2.0);
      Ring hole = rect(cx - k, cy - k, cx + k, cy + k);
      std::reverse(hole.begin(), hole.end());
      out.push_back(polygon({rect(-h, -h, h, h), hole}, building));
      break;
    }
    default:
      break;
  }
  return out;
}

/// A messy scene of nine components in a 3 x 3 grid of 65 m cells, each rotated at random.
/// Every kind of component is in every scene.
Scene generate(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto U = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  Scene s;
  const double cell = 65.0;
  s.region = rect(0.0, 0.0, 3 * cell, 3 * cell);
  for (int k = 0; k < 9; ++k) {
    const Component kind = k < kComponentKinds ? static_cast<Component>((k + seed) % kComponentKinds)
                                               : static_cast<Component>(rng() % kComponentKinds);
    const Place place{{cell * (k % 3 + 0.5) + U(-3.0, 3.0), cell * (k / 3 + 0.5) + U(-3.0, 3.0)}, U(0.0, 2.0 * kPi)};
    s.components.push_back(kComponentNames[kind]);
    for (auto& f : component(kind, rng)) {
      for (auto& poly : f.polygons)
        for (auto& r : poly) r = place(r);
      s.obstacles.push_back(std::move(f));
    }
  }
  return s;
}

std::vector<Feature> features_of(const Scene& s) {
  std::vector<Feature> f{polygon({s.region}, {{"role", "region"}})};
  f.insert(f.end(), s.obstacles.begin(), s.obstacles.end());
  return f;
}

/// Points that must not be free after prepare: every vertex of every original polygon and
/// `per_polygon` random points of its interior (inside its outer ring, outside its holes).
std::vector<Point2> covered_samples(const Scene& s, std::uint64_t seed, int per_polygon = 20) {
  std::mt19937_64 rng(seed);
  std::vector<Point2> out;
  for (const auto& f : s.obstacles)
    for (const auto& poly : f.polygons) {
      for (const auto& r : poly) out.insert(out.end(), r.begin(), r.end());
      const Box2 b = bounding_box(poly[0]);
      std::uniform_real_distribution<double> ux(b.min.x(), b.max.x()), uy(b.min.y(), b.max.y());
      for (int got = 0, tries = 0; got < per_polygon && tries < 100 * per_polygon; ++tries) {
        const Point2 p(ux(rng), uy(rng));
        if (!point_in_ring(p, poly[0])) continue;
        bool in_hole = false;
        for (size_t h = 1; h < poly.size(); ++h) in_hole = in_hole || point_in_ring(p, poly[h]);
        if (in_hole) continue;
        out.push_back(p);
        ++got;
      }
    }
  return out;
}

/// Properties (a)-(e) of one generated scene; returns the prepared environment, normalised.
formats::Environment check_scene(std::uint64_t seed, const Writer& w) {
  const Scene scene = generate(seed);
  std::string what;
  for (const auto& c : scene.components) what += c + "; ";
  INFO("seed " << seed << (w.frame ? " (lon/lat)" : " (planar m)") << ": " << what);
  const fs::path dir = scratch("property-" + std::to_string(seed) + (w.frame ? "-lonlat" : "-planar"));
  const fs::path input = dir / "input.geojson";
  write_text(input, w.geojson(features_of(scene)));
  INFO("input: " << input.string());
  mc::PrepareOptions options = options_for(w);
  // The construction check (compile's pieces and φ) is exercised by the compile property below
  // and the named cases; here it would only add seconds per scene.
  options.construction_check = false;

  // (a) prepare succeeds.
  mc::PreparedEnvironment p;
  REQUIRE_NOTHROW(p = mc::prepare_environment(input.string(), options));
  const auto& env = p.environment;
  const auto& r = p.report;
  INFO("changes: " << kinds(r));
  CHECK(r.polygons_read == static_cast<int>(scene.obstacles.size()));
  CHECK(r.obstacles_out == static_cast<int>(env.obstacles.size()));
  CHECK(r.vertices_out == total_vertices(env));
  // The area of the originals left in the free space: at most a band 1e-6 m wide along the
  // prepared boundaries (the rounding (c) allows too).
  CHECK(r.uncovered_area_m2 <= 1e-6 * total_perimeter(env));

  // (b) it normalises as compile reads it, with nothing left to unite.
  formats::Environment normalised;
  REQUIRE_NOTHROW(normalised = renormalised(env));
  for (const auto& warning : normalised.warnings) {
    INFO("warning: " << warning);
    CHECK(warning.find("united") == std::string::npos);
  }
  CHECK(normalised.obstacles.size() == env.obstacles.size());

  // (c) coverage: no vertex or interior point of an original polygon is in the free space.
  const Ring region = [&] {
    Ring q;
    for (const auto& v : scene.region) q.push_back(w.to_prepared(v, env));
    return q;
  }();
  int uncovered = 0, checked = 0;
  for (const Point2& s : covered_samples(scene, seed + 1000)) {
    const Point2 q = w.to_prepared(s, env);
    if (!point_in_ring(q, region)) continue;
    ++checked;
    if (is_free(env, q) && boundary_distance(env, q) > 1e-6) {
      if (uncovered++ < 5) {
        UNSCOPED_INFO("original point (" << s.x() << ", " << s.y() << ") m of the scene is free, "
                                         << boundary_distance(env, q) << " m from the nearest boundary");
      }
    }
  }
  CHECK(checked > 0);
  CHECK(uncovered == 0);

  // (d) at most 5 % of the free area lost to cleaning (courtyards and pockets aside).
  INFO("free before " << r.free_area_before_m2 << " m^2, after " << r.free_area_after_m2 << " m^2, unreachable "
                      << r.unreachable_area_m2 << " m^2");
  CHECK(r.free_area_before_m2 > 0.0);
  CHECK(r.free_area_after_m2 > 0.0);
  CHECK(r.free_area_before_m2 - r.free_area_after_m2 - r.unreachable_area_m2 <= 0.05 * r.free_area_before_m2);
  // Every scene has a courtyard: it is filled, and counted as unreachable.
  CHECK(r.unreachable_area_m2 > 0.0);

  // (e) idempotence: the written prepared file prepares to itself (no change of any repairing
  // kind, the same vertices).
  mc::PreparedEnvironment again;
  REQUIRE_NOTHROW(again = prepare_again(p, dir, options));
  INFO("second run's changes: " << kinds(again.report));
  CHECK(again.environment.obstacles.size() == env.obstacles.size());
  CHECK(total_vertices(again.environment) == total_vertices(env));
  for (const auto& c : again.report.changes) {
    INFO("second run changed: " << c.kind << " (" << c.count << ")");
    CHECK(c.kind.find("gaps") == std::string::npos);
    CHECK(c.kind.find("simplified") == std::string::npos);
    CHECK(c.kind.find("touch") == std::string::npos);
  }
  return normalised;
}

// ---------------------------------------------------------------------------------------------
// Occupancy grids

/// A binary PGM (P5), rows from the top.
std::string pgm(int w, int h, const std::vector<unsigned char>& pixels) {
  std::string s = "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  s.append(reinterpret_cast<const char*>(pixels.data()), pixels.size());
  return s;
}

}  // namespace

// =============================================================================================
// 1. Properties over generated messy scenes

#ifdef DIFFEOMAP_TEST_SANITIZED
constexpr std::uint64_t kScenes = 3;  // under the sanitizer: the same properties, fewer scenes
#else
constexpr std::uint64_t kScenes = 10;
#endif

TEST_CASE("prepare property: messy planar scenes (shared walls, touches, courtyards, slivers, holes)",
          "[prepare][property]") {
  // One section per seed: a seed whose prepare throws does not hide the others.
  for (std::uint64_t seed = 1; seed <= kScenes; ++seed)
    DYNAMIC_SECTION("seed " << seed) { (void)check_scene(seed, planar()); }
}

TEST_CASE("prepare property: messy lon/lat scenes near (14, 46)", "[prepare][property]") {
  for (std::uint64_t seed = 101; seed < 101 + kScenes; ++seed)
    DYNAMIC_SECTION("seed " << seed) { (void)check_scene(seed, lonlat()); }
}

TEST_CASE("prepare property: three prepared scenes compile at grid 64", "[prepare][property][compile]") {
  struct One {
    std::uint64_t seed;
    bool geographic;
  };
  for (const One c : {One{1, false}, One{2, false}, One{101, true}}) {
    INFO("seed " << c.seed << (c.geographic ? " (lon/lat)" : " (planar m)"));
    // Only prepare and normalise here: the other properties are the two tests above.
    const Writer w = c.geographic ? lonlat() : planar();
    const fs::path dir = scratch("compile-" + std::to_string(c.seed));
    write_text(dir / "input.geojson", w.geojson(features_of(generate(c.seed))));
    mc::PreparedEnvironment p;
    REQUIRE_NOTHROW(p = mc::prepare_environment((dir / "input.geojson").string(), options_for(w)));
    formats::Environment env;
    REQUIRE_NOTHROW(env = renormalised(p.environment));
    std::vector<std::string> notes;
    formats::DmapFile map;
    REQUIRE_NOTHROW(map = mc::compile_environment(env, small_compile(), &notes));
    CHECK(map.obstacles.size() == env.obstacles.size());
  }
}

// =============================================================================================
// 2. Named regressions

TEST_CASE("prepare: a shared wall drawn twice 1.8 cm apart is closed into one obstacle", "[prepare][regression]") {
  const fs::path dir = scratch("shared wall");
  // Two houses: the second's left wall 1.8 cm right of the first's right wall (a sliver gap).
  const Ring a = rect(10.0, 10.0, 20.0, 20.0), b = rect(20.018, 10.0, 30.0, 20.0);
  const std::vector<Feature> f{polygon({rect(0, 0, 40, 30)}, {{"role", "region"}}), polygon({a}), polygon({b})};
  write_text(dir / "in.geojson", planar().geojson(f));
  const auto p = mc::prepare_environment((dir / "in.geojson").string(), options_for(planar()));
  INFO(kinds(p.report));
  REQUIRE(p.environment.obstacles.size() == 1);
  CHECK(change_of(p.report, "gaps") != nullptr);
  // The sliver is not free; neither house is; the surroundings are.
  CHECK_FALSE(is_free(p.environment, {20.009, 15.0}));
  CHECK_FALSE(is_free(p.environment, {15.0, 15.0}));
  CHECK_FALSE(is_free(p.environment, {25.0, 15.0}));
  CHECK(clearly_free(p.environment, {5.0, 5.0}));
  CHECK(clearly_free(p.environment, {20.0, 25.0}));
  // The united obstacle is the two houses and the sliver, grown outward by at most the
  // simplification tolerance (0.1 m) on every side: 20.018 m x 10 m to 20.218 m x 10.2 m.
  CHECK(total_obstacle_area(p.environment) >= 200.18 - 1e-6);
  CHECK(total_obstacle_area(p.environment) <= 20.218 * 10.2 + 0.1);
  REQUIRE_NOTHROW(renormalised(p.environment));
}

TEST_CASE("prepare: two squares touching at one corner end with no pinch, and normalise", "[prepare][regression]") {
  for (const Writer& w : {planar(), lonlat()}) {
    INFO((w.frame ? "lon/lat" : "planar"));
    const fs::path dir = scratch("point touch");
    const Ring a = rect(10.0, 10.0, 20.0, 20.0), b = rect(20.0, 20.0, 30.0, 30.0);
    const std::vector<Feature> f{polygon({rect(0, 0, 40, 40)}, {{"role", "region"}}), polygon({a}), polygon({b})};
    write_text(dir / "in.geojson", w.geojson(f));
    mc::PreparedEnvironment p;
    REQUIRE_NOTHROW(p = mc::prepare_environment((dir / "in.geojson").string(), options_for(w)));
    INFO(kinds(p.report));
    const auto& env = p.environment;
    REQUIRE_FALSE(env.obstacles.empty());
    // Compile's normalisation rejects pinches; it must accept this, with nothing to unite.
    formats::Environment n;
    REQUIRE_NOTHROW(n = renormalised(env));
    for (const auto& warning : n.warnings) CHECK(warning.find("united") == std::string::npos);
    // No pinch: two obstacles never touch, and no obstacle's ring passes twice through a point.
    for (size_t i = 0; i < env.obstacles.size(); ++i) {
      const Ring& r = env.obstacles[i].ring;
      for (size_t j = 0; j < r.size(); ++j)
        for (size_t k = j + 1; k < r.size(); ++k) CHECK((r[j] - r[k]).norm() > 1e-6);
      for (size_t k = i + 1; k < env.obstacles.size(); ++k)
        for (const auto& v : env.obstacles[k].ring) CHECK(ring_distance(r, v) > 1e-3);
    }
    // The touching corner and both squares are covered; the free space around is kept.
    for (const Point2& s : {Point2(20.0, 20.0), Point2(15.0, 15.0), Point2(25.0, 25.0), Point2(19.99, 19.99),
                            Point2(20.01, 20.01)})
      CHECK_FALSE(clearly_free(env, w.to_prepared(s, env), 1e-6));
    CHECK(clearly_free(env, w.to_prepared({15.0, 25.0}, env)));
    CHECK(clearly_free(env, w.to_prepared({25.0, 15.0}, env)));
    // Little free area lost: at most each square grown by the 0.1 m simplification and a disc of
    // radius gap/2 at the corner.
    CHECK(p.report.free_area_before_m2 - p.report.free_area_after_m2 <= 2 * (10.2 * 10.2 - 100.0) + kPi * 0.0625);
  }
}

TEST_CASE("prepare: a courtyard enclosed by four buildings is filled and reported", "[prepare][regression]") {
  const fs::path dir = scratch("courtyard");
  // Four buildings around an 18 m x 18 m yard (corners shared exactly).
  const std::vector<Feature> f{polygon({rect(0, 0, 100, 100)}, {{"role", "region"}}),
                               polygon({rect(30, 30, 70, 41)}),   // south
                               polygon({rect(30, 59, 70, 70)}),   // north
                               polygon({rect(30, 41, 41, 59)}),   // west
                               polygon({rect(59, 41, 70, 59)})};  // east
  write_text(dir / "in.geojson", planar().geojson(f));
  const auto p = mc::prepare_environment((dir / "in.geojson").string(), options_for(planar()));
  INFO(kinds(p.report));
  REQUIRE(p.environment.obstacles.size() == 1);
  CHECK(clearly_blocked(p.environment, {50.0, 50.0}));  // the yard
  const mc::PrepareChange* yard = change_of(p.report, "courtyards");
  REQUIRE(yard != nullptr);
  CHECK(yard->count == 1);
  CHECK(yard->unreachable);
  // The yard, 18 m x 18 m, less at most the 0.1 m outward simplification on each side; the
  // obstacle is the 40 m x 40 m block, grown by at most as much.
  CHECK(yard->area_m2 <= 18.0 * 18.0 + 1e-6);
  CHECK(yard->area_m2 >= 17.8 * 17.8 - 0.1);
  CHECK(p.report.unreachable_area_m2 == Approx(yard->area_m2));
  CHECK(total_obstacle_area(p.environment) >= 40.0 * 40.0 - 1e-6);
  CHECK(total_obstacle_area(p.environment) <= 40.2 * 40.2 + 0.1);
  // Through the CLI, the prepared file compiles.
  const auto prep = mapcompiler_cli("prepare " + test::quoted(dir / "in.geojson") + " --units m -o " +
                                        test::quoted(dir / "env.geojson"),
                                    dir);
  INFO(prep.err);
  REQUIRE(prep.code == 0);
  const auto comp = mapcompiler_cli(
      "compile " + test::quoted(dir / "env.geojson") + " -o " + test::quoted(dir / "env.dmap") + " --grid 64 -q", dir);
  INFO(comp.err);
  CHECK(comp.code == 0);
  CHECK(fs::exists(dir / "env.dmap"));
}

TEST_CASE("prepare: an obstacle with a hole becomes one solid obstacle", "[prepare][regression]") {
  for (const Writer& w : {planar(), lonlat()}) {
    INFO((w.frame ? "lon/lat" : "planar"));
    const fs::path dir = scratch("hole");
    Ring hole = rect(44, 44, 56, 56);
    std::reverse(hole.begin(), hole.end());
    const std::vector<Feature> f{polygon({rect(0, 0, 100, 100)}, {{"role", "region"}}),
                                 polygon({rect(35, 35, 65, 65), hole})};
    write_text(dir / "in.geojson", w.geojson(f));
    mc::PreparedEnvironment p;
    REQUIRE_NOTHROW(p = mc::prepare_environment((dir / "in.geojson").string(), options_for(w)));
    INFO(kinds(p.report));
    const auto& env = p.environment;
    REQUIRE(env.obstacles.size() == 1);
    CHECK(clearly_blocked(env, w.to_prepared({50.0, 50.0}, env)));  // the hole
    CHECK(clearly_blocked(env, w.to_prepared({40.0, 40.0}, env)));  // the building
    CHECK(clearly_free(env, w.to_prepared({20.0, 20.0}, env)));
    CHECK(std::abs(signed_area(env.obstacles[0].ring)) == Approx(900.0).margin(2.0));
    const mc::PrepareChange* filled = change_of(p.report, "courtyards");
    REQUIRE(filled != nullptr);
    CHECK(filled->area_m2 == Approx(144.0).margin(1.0));
    REQUIRE_NOTHROW(renormalised(env));
  }
}

TEST_CASE("prepare: a MultiPolygon part outside the region is dropped and reported", "[prepare][regression]") {
  const fs::path dir = scratch("outside part");
  Feature multi;
  multi.type = "MultiPolygon";
  multi.polygons = {{rect(40, 40, 60, 60)}, {rect(150, 40, 170, 60)}};
  multi.props = {{"name", "two parts"}};
  const std::vector<Feature> f{polygon({rect(0, 0, 100, 100)}, {{"role", "region"}}), multi};
  write_text(dir / "in.geojson", planar().geojson(f));
  const auto p = mc::prepare_environment((dir / "in.geojson").string(), options_for(planar()));
  INFO(kinds(p.report));
  CHECK(p.report.polygons_read == 2);
  const mc::PrepareChange* dropped = change_of(p.report, "outside");
  REQUIRE(dropped != nullptr);
  CHECK(dropped->count == 1);
  CHECK(std::abs(dropped->area_m2) == Approx(400.0).margin(1.0));
  CHECK(dropped->largest_at.x() > 100.0);
  REQUIRE(p.environment.obstacles.size() == 1);
  CHECK(p.environment.obstacles[0].name == "two parts");
  CHECK(clearly_blocked(p.environment, {50.0, 50.0}));
  for (const auto& v : p.environment.region) CHECK(v.x() <= 100.0 + 1e-9);
  for (const auto& v : p.environment.obstacles[0].ring) CHECK(v.x() < 100.0);
}

TEST_CASE("prepare cli: a GeoJSON file that is not UTF-8 exits non-zero with one line naming it",
          "[prepare][regression][cli]") {
  const fs::path dir = scratch("non utf8");
  const fs::path input = dir / "latin1.geojson";
  const fs::path output = dir / "out.geojson";
  const std::string text =
      "{\"type\":\"FeatureCollection\",\"features\":[{\"type\":\"Feature\",\"properties\":{\"name\":\"Caf\xE9\"},"
      "\"geometry\":{\"type\":\"Polygon\",\"coordinates\":[[[14.0,46.0],[14.001,46.0],[14.001,46.001],[14.0,46.001],"
      "[14.0,46.0]]]}}]}";
  write_text(input, text);
  const auto r = mapcompiler_cli("prepare " + test::quoted(input) + " -o " + test::quoted(output), dir);
  INFO("stderr: " << r.err);
  CHECK(r.code != 0);
  const auto lines = lines_of(r.err);
  REQUIRE(lines.size() == 1);
  CHECK(r.err.back() == '\n');
  CHECK_THAT(lines[0], Contains(input.string()));
  CHECK_THAT(lines[0], Contains("UTF-8"));
  CHECK_FALSE(fs::exists(output));
  // The library says the same, in one line.
  const std::string m = test::error_of([&] { mc::prepare_environment(input.string(), {}); });
  test::check_message(m, input.string(), {"UTF-8"});
}

TEST_CASE("prepare: a ROS map with negate 1 puts the obstacle on the white cells, negate 0 inverts it",
          "[prepare][regression][occupancy]") {
  const fs::path dir = scratch("ros negate");
  // 40 x 40 cells of 0.1 m: black (0) everywhere, a white (255) block in image rows 10..19 (from
  // the top) and columns 15..24, i.e. x in [1.5, 2.5] m, y in [2.0, 3.0] m (origin lower left),
  // 1 m from the map's edge (more than --gap, so it stays an obstacle, not a bay).
  const int n = 40;
  std::vector<unsigned char> px(n * n, 0);
  for (int row = 10; row < 20; ++row)
    for (int col = 15; col < 25; ++col) px[row * n + col] = 255;
  write_text(dir / "map.pgm", pgm(n, n, px));
  auto yaml = [&](int negate) {
    const fs::path path = dir / ("map" + std::to_string(negate) + ".yaml");
    write_text(path, "image: map.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: " + std::to_string(negate) +
                         "\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
    return path.string();
  };
  const Point2 block_centre(2.0, 2.5), mirrored(2.0, 1.5), far(3.5, 0.5);

  mc::PreparedEnvironment neg1;
  REQUIRE_NOTHROW(neg1 = mc::prepare_environment(yaml(1), {}));
  INFO("negate 1: " << kinds(neg1.report));
  CHECK_THAT(neg1.report.source_kind, Contains("occupancy grid"));
  CHECK_FALSE(neg1.environment.geo);
  REQUIRE(neg1.environment.obstacles.size() == 1);
  CHECK(clearly_blocked(neg1.environment, block_centre));
  CHECK(clearly_free(neg1.environment, mirrored));  // not flipped upside down
  CHECK(clearly_free(neg1.environment, far));
  // The 1 m x 1 m block, grown by at most the grid's default simplification (one 0.1 m cell).
  CHECK(std::abs(signed_area(neg1.environment.obstacles[0].ring)) >= 1.0 - 1e-9);
  CHECK(std::abs(signed_area(neg1.environment.obstacles[0].ring)) <= 1.2 * 1.2 + 1e-6);
  REQUIRE_NOTHROW(renormalised(neg1.environment));

  mc::PreparedEnvironment neg0;
  REQUIRE_NOTHROW(neg0 = mc::prepare_environment(yaml(0), {}));
  INFO("negate 0: " << kinds(neg0.report));
  // The inverse: the block is the only free space.
  CHECK(clearly_free(neg0.environment, block_centre));
  CHECK_FALSE(is_free(neg0.environment, mirrored));
  CHECK_FALSE(is_free(neg0.environment, far));
  CHECK(neg0.report.free_area_after_m2 <= 1.0 + 1e-9);
  CHECK(neg0.report.free_area_after_m2 >= 0.8 * 0.8 - 1e-6);
  REQUIRE_NOTHROW(renormalised(neg0.environment));
}

TEST_CASE("prepare: an overpass-like export with --where keeps only the buildings and counts what it skipped",
          "[prepare][regression]") {
  const fs::path dir = scratch("overpass");
  const Writer w = lonlat();
  std::vector<Feature> f;
  f.push_back(polygon({rect(0, 0, 10, 10)}, {{"building", "yes"}, {"name", "Hall"}}));
  f.push_back(polygon({rect(30, 0, 40, 12)}, {{"building", "house"}}));
  f.push_back(polygon({rect(0, 30, 12, 40)}, {{"building", "yes"}}));
  f.push_back(polygon({rect(15, 15, 25, 25)}, {{"landuse", "grass"}}));
  f.push_back(polygon({rect(30, 30, 40, 40)}, {{"landuse", "grass"}, {"name", "Park"}}));
  Feature pt;
  pt.type = "Point";
  pt.points = {{20.0, 5.0}};
  pt.props = {{"amenity", "bench"}};
  f.push_back(pt);
  pt.points = {{5.0, 20.0}};
  pt.props = {{"building", "yes"}};  // a building mapped as a node
  f.push_back(pt);
  Feature line;
  line.type = "LineString";
  line.points = {{-5.0, 27.0}, {45.0, 27.0}};
  line.props = {{"highway", "footway"}};
  f.push_back(line);
  line.points = {{50.0, 0.0}, {55.0, 0.0}, {55.0, 5.0}};
  line.props = {{"building", "yes"}};  // an unclosed building way
  f.push_back(line);
  line.points = {{-5.0, 15.0}, {-5.0, 25.0}};
  line.props = {{"barrier", "fence"}};
  f.push_back(line);
  write_text(dir / "export.geojson", w.geojson(f));

  mc::PrepareOptions o;
  o.where = "building IS NOT NULL";
  mc::PreparedEnvironment p;
  REQUIRE_NOTHROW(p = mc::prepare_environment((dir / "export.geojson").string(), o));
  INFO(kinds(p.report));
  const auto& env = p.environment;
  REQUIRE(env.geo);
  CHECK(p.report.features_read == 5);  // three building polygons, the node, the unclosed way
  CHECK(p.report.polygons_read == 3);
  CHECK(p.report.points_skipped == 1);
  CHECK(p.report.lines_skipped == 1);
  CHECK(env.obstacles.size() == 3);
  for (const Point2& b : {Point2(5, 5), Point2(35, 6), Point2(6, 35)}) CHECK(clearly_blocked(env, w.to_prepared(b, env)));
  for (const Point2& g : {Point2(20, 20), Point2(35, 35)}) CHECK(clearly_free(env, w.to_prepared(g, env)));
  bool named = false;
  for (const auto& ob : env.obstacles) named = named || ob.name == "Hall";
  CHECK(named);

  // Without the filter every feature is read: the grass is an obstacle too, and every point and
  // line is counted as skipped.
  mc::PreparedEnvironment all;
  REQUIRE_NOTHROW(all = mc::prepare_environment((dir / "export.geojson").string(), {}));
  CHECK(all.report.features_read == 10);
  CHECK(all.report.polygons_read == 5);
  CHECK(all.report.points_skipped == 2);
  CHECK(all.report.lines_skipped == 3);
  CHECK(all.environment.obstacles.size() == 5);
  CHECK(clearly_blocked(all.environment, w.to_prepared({20, 20}, all.environment)));
}

// =============================================================================================
// 3. Heights (issue 38)

TEST_CASE("prepare heights: parse_height reads every form, and reports bad values instead of zero",
          "[prepare][heights]") {
  struct Ok {
    const char* text;
    double metres;
  };
  for (const Ok c : {Ok{"12", 12.0}, Ok{"12 m", 12.0}, Ok{"12m", 12.0}, Ok{"12.5 m", 12.5}, Ok{" 12 ", 12.0},
                     Ok{"40'", 12.192}, Ok{"40 ft", 12.192}, Ok{"40ft", 12.192}, Ok{"12'6\"", 3.81},
                     Ok{"12,5", 12.5}, Ok{"12;15", 15.0}, Ok{"15;12", 15.0}, Ok{"0", 0.0}}) {
    INFO("\"" << c.text << "\"");
    const mc::ParsedHeight h = mc::parse_height(c.text);
    REQUIRE(h.metres.has_value());
    CHECK(*h.metres == Approx(c.metres).margin(1e-9));
    CHECK(h.problem.empty());
  }
  for (const char* bad : {"tall", "-3", "", "  ", "12 parsecs", "12;tall", "m"}) {
    INFO("\"" << bad << "\"");
    const mc::ParsedHeight h = mc::parse_height(bad);
    CHECK_FALSE(h.metres.has_value());
    CHECK_FALSE(h.problem.empty());
  }
  CHECK_THAT(mc::parse_height("-3").problem, Contains("negative"));
}

TEST_CASE("prepare heights: --above 100 keeps a tower's footprint and frees the podium around it",
          "[prepare][heights]") {
  for (const Writer& w : {planar(), lonlat()}) {
    INFO((w.frame ? "lon/lat" : "planar"));
    const fs::path dir = scratch("tower on podium");
    const std::vector<Feature> f{polygon({rect(0, 0, 120, 100)}, {{"role", "region"}}),
                                 polygon({rect(30, 30, 90, 70)}, {{"building", "yes"}, {"height", "8"}}),
                                 polygon({rect(50, 40, 65, 55)}, {{"building:part", "yes"}, {"height", "150 m"}})};
    write_text(dir / "in.geojson", w.geojson(f));
    mc::PrepareOptions o = options_for(w);
    o.height.above_m = 100.0;
    mc::PreparedEnvironment p;
    REQUIRE_NOTHROW(p = mc::prepare_environment((dir / "in.geojson").string(), o));
    INFO(kinds(p.report));
    const auto& env = p.environment;
    CHECK(p.report.height_known == 2);
    CHECK(p.report.height_low_dropped == 1);
    CHECK(p.report.height_bad_values == 0);
    REQUIRE(env.obstacles.size() == 1);
    CHECK(std::abs(signed_area(env.obstacles[0].ring)) == Approx(225.0).margin(2.0));
    CHECK(clearly_blocked(env, w.to_prepared({57.5, 47.5}, env)));  // the tower
    CHECK(clearly_free(env, w.to_prepared({35.0, 35.0}, env)));    // podium only
    CHECK(clearly_free(env, w.to_prepared({85.0, 65.0}, env)));
    REQUIRE(p.report.prepared_for_height_m);
    CHECK(*p.report.prepared_for_height_m == 100.0);
    // Without --above, the podium is an obstacle too (united with the tower).
    mc::PreparedEnvironment low;
    REQUIRE_NOTHROW(low = mc::prepare_environment((dir / "in.geojson").string(), options_for(w)));
    REQUIRE(low.environment.obstacles.size() == 1);
    CHECK(clearly_blocked(low.environment, w.to_prepared({35.0, 35.0}, low.environment)));
    CHECK_FALSE(low.environment.prepared_for_height_m);
  }
}

TEST_CASE("prepare heights: unknown heights are kept by default, dropped on request, and counted",
          "[prepare][heights]") {
  const fs::path dir = scratch("unknown heights");
  const std::vector<Feature> f{polygon({rect(0, 0, 200, 100)}, {{"role", "region"}}),
                               polygon({rect(10, 10, 30, 30)}, {{"building", "yes"}, {"height", "120"}}),
                               polygon({rect(50, 10, 70, 30)}, {{"building", "yes"}}),
                               polygon({rect(90, 10, 110, 30)}, {{"building", "yes"}, {"height", "tall"}}),
                               polygon({rect(130, 10, 150, 30)}, {{"building", "yes"}, {"height", "20"}}),
                               polygon({rect(170, 10, 190, 30)}, {{"building", "yes"}, {"height", "-3"}})};
  write_text(dir / "in.geojson", planar().geojson(f));
  mc::PrepareOptions o = options_for(planar());
  o.height.above_m = 100.0;

  mc::PreparedEnvironment kept;
  REQUIRE_NOTHROW(kept = mc::prepare_environment((dir / "in.geojson").string(), o));
  CHECK(kept.report.height_known == 2);
  CHECK(kept.report.height_unknown_kept == 3);  // none, "tall", "-3": unknown, never zero
  CHECK(kept.report.height_unknown_dropped == 0);
  CHECK(kept.report.height_low_dropped == 1);
  CHECK(kept.report.height_bad_values == 2);
  REQUIRE(kept.report.height_bad_examples.size() == 2);
  CHECK_THAT(kept.report.height_bad_examples[0], Contains("tall"));
  CHECK_THAT(kept.report.height_bad_examples[1], Contains("-3"));
  CHECK(kept.environment.obstacles.size() == 4);
  CHECK(clearly_blocked(kept.environment, {100, 20}));  // "tall" is kept
  CHECK(clearly_blocked(kept.environment, {180, 20}));  // "-3" is kept, not taken as 0 m
  CHECK(clearly_free(kept.environment, {140, 20}));     // 20 m < 100 - 10

  o.height.unknown = mc::UnknownHeight::drop;
  mc::PreparedEnvironment dropped;
  REQUIRE_NOTHROW(dropped = mc::prepare_environment((dir / "in.geojson").string(), o));
  CHECK(dropped.report.height_unknown_kept == 0);
  CHECK(dropped.report.height_unknown_dropped == 3);
  CHECK(dropped.report.height_low_dropped == 1);
  CHECK(dropped.report.height_bad_values == 2);
  REQUIRE(dropped.environment.obstacles.size() == 1);
  CHECK(clearly_blocked(dropped.environment, {20, 20}));
  CHECK(clearly_free(dropped.environment, {60, 20}));

  // The CLI's --json report says the same, and names the bad value.
  const auto r = mapcompiler_cli("prepare " + test::quoted(dir / "in.geojson") + " --units m --above 100 --json -o " +
                                     test::quoted(dir / "out.geojson"),
                                 dir);
  INFO(r.err);
  REQUIRE(r.code == 0);
  const json j = json::parse(r.out);
  CHECK(j.at("heights").at("unknown_kept") == 3);
  CHECK(j.at("heights").at("bad_values") == 2);
  CHECK(j.at("heights").at("low_dropped") == 1);
  CHECK_THAT(j.at("heights").at("bad_examples").dump(), Contains("tall"));
  CHECK(j.at("prepared_for_height_m") == 100.0);
}

TEST_CASE("prepare heights: building:levels times the level height", "[prepare][heights]") {
  const fs::path dir = scratch("levels");
  const std::vector<Feature> f{polygon({rect(0, 0, 120, 60)}, {{"role", "region"}}),
                               polygon({rect(10, 10, 30, 30)}, {{"building", "yes"}, {"building:levels", "40"}}),
                               polygon({rect(50, 10, 70, 30)}, {{"building", "yes"}, {"building:levels", "5"}}),
                               // an explicit height wins over the levels
                               polygon({rect(90, 10, 110, 30)},
                                       {{"building", "yes"}, {"building:levels", "50"}, {"height", "12"}})};
  write_text(dir / "in.geojson", planar().geojson(f));
  mc::PrepareOptions o = options_for(planar());
  o.height.above_m = 100.0;
  mc::PreparedEnvironment p;
  REQUIRE_NOTHROW(p = mc::prepare_environment((dir / "in.geojson").string(), o));
  CHECK(p.report.height_known == 3);
  CHECK(p.report.height_low_dropped == 2);  // 5 x 3 m = 15 m; 12 m
  REQUIRE(p.environment.obstacles.size() == 1);
  CHECK(clearly_blocked(p.environment, {20, 20}));  // 40 x 3 m = 120 m
  CHECK(clearly_free(p.environment, {60, 20}));
  CHECK(clearly_free(p.environment, {100, 20}));

  o.height.level_height_m = 20.0;  // 5 x 20 m = 100 m now reaches H
  mc::PreparedEnvironment tall;
  REQUIRE_NOTHROW(tall = mc::prepare_environment((dir / "in.geojson").string(), o));
  CHECK(tall.report.height_low_dropped == 1);
  CHECK(tall.environment.obstacles.size() == 2);
  CHECK(clearly_blocked(tall.environment, {60, 20}));
  CHECK(clearly_free(tall.environment, {100, 20}));
}

TEST_CASE("prepare heights: a no-fly zone across the region's edge becomes a bay at any height",
          "[prepare][heights]") {
  for (const Writer& w : {planar(), lonlat()}) {
    INFO((w.frame ? "lon/lat" : "planar"));
    const fs::path dir = scratch("no fly");
    const std::vector<Feature> f{polygon({rect(0, 0, 100, 100)}, {{"role", "region"}}),
                                 polygon({rect(20, 20, 40, 40)}, {{"building", "yes"}, {"height", "150"}}),
                                 polygon({rect(20, 60, 40, 80)}, {{"building", "yes"}, {"height", "10"}})};
    write_text(dir / "in.geojson", w.geojson(f));
    write_text(dir / "nofly.geojson",
               w.geojson({polygon({rect(80, 40, 130, 60)}, {{"name", "helipad zone"}, {"height", "1"}})}));
    mc::PrepareOptions o = options_for(w);
    o.height.above_m = 100.0;
    o.no_fly_file = (dir / "nofly.geojson").string();
    mc::PreparedEnvironment p;
    REQUIRE_NOTHROW(p = mc::prepare_environment((dir / "in.geojson").string(), o));
    INFO(kinds(p.report));
    const auto& env = p.environment;
    CHECK(p.report.no_fly_polygons == 1);
    CHECK(p.report.height_low_dropped == 1);
    // Only the tall building is an obstacle; the zone is a bay cut into the region.
    REQUIRE(env.obstacles.size() == 1);
    CHECK(clearly_blocked(env, w.to_prepared({30, 30}, env)));
    CHECK(env.region.size() > 4);
    CHECK_FALSE(point_in_ring(w.to_prepared({90, 50}, env), env.region));
    CHECK(clearly_blocked(env, w.to_prepared({90, 50}, env)));
    CHECK(clearly_free(env, w.to_prepared({90, 20}, env)));
    CHECK(clearly_free(env, w.to_prepared({30, 70}, env)));  // 10 m: dropped
    formats::Environment n;
    REQUIRE_NOTHROW(n = renormalised(env));
    CHECK(n.obstacles.size() == 1);
  }
}

TEST_CASE("prepare heights: prepared_for_height_m is written on the region and read back", "[prepare][heights]") {
  for (const Writer& w : {planar(), lonlat()}) {
    INFO((w.frame ? "lon/lat" : "planar"));
    const fs::path dir = scratch("prepared for height");
    const std::vector<Feature> f{polygon({rect(0, 0, 100, 100)}, {{"role", "region"}}),
                                 polygon({rect(20, 20, 40, 40)}, {{"height", "150"}})};
    write_text(dir / "in.geojson", w.geojson(f));
    mc::PrepareOptions o = options_for(w);
    o.height.above_m = 120.0;
    const auto p = mc::prepare_environment((dir / "in.geojson").string(), o);
    REQUIRE(p.environment.prepared_for_height_m);
    CHECK(*p.environment.prepared_for_height_m == 120.0);
    const std::string text = formats::to_geojson(p.environment);
    const json doc = json::parse(text);
    CHECK(doc.at("features").at(0).at("properties").at("role") == "region");
    CHECK(doc.at("features").at(0).at("properties").at("prepared_for_height_m") == 120.0);
    write_text(dir / "out.geojson", text);
    const formats::RawEnvironment raw = formats::read_environment((dir / "out.geojson").string());
    REQUIRE(raw.prepared_for_height_m);
    CHECK(*raw.prepared_for_height_m == 120.0);
    const formats::Environment env = mc::load_environment((dir / "out.geojson").string());
    REQUIRE(env.prepared_for_height_m);
    CHECK(*env.prepared_for_height_m == 120.0);
    // Without --above nothing is recorded.
    const auto q = mc::prepare_environment((dir / "in.geojson").string(), options_for(w));
    write_text(dir / "plain.geojson", formats::to_geojson(q.environment));
    CHECK_FALSE(formats::read_environment((dir / "plain.geojson").string()).prepared_for_height_m);
  }
}

TEST_CASE("validate cli: every sliver compile would refuse is listed, and prepare's output has none",
          "[prepare][regression][cli]") {
  const fs::path dir = scratch("validate slivers");
  const fs::path input = dir / "slivers.geojson";
  // Two pairs of buildings 0.5 mm and 0.3 mm apart: closer than compile's clearance (1e-5 of the
  // 141 m diagonal, 1.4 mm), so compile would refuse both; an unprepared file shows them at once.
  write_text(input, R"({"type": "FeatureCollection", "units": "m", "features": [
    {"type": "Feature", "properties": {"role": "region"}, "geometry": {"type": "Polygon",
      "coordinates": [[[0, 0], [100, 0], [100, 100], [0, 100], [0, 0]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
      "coordinates": [[[10, 10], [20, 10], [20, 20], [10, 20], [10, 10]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
      "coordinates": [[[20.0005, 10], [30, 10], [30, 20], [20.0005, 20], [20.0005, 10]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
      "coordinates": [[[50, 50], [60, 50], [60, 60], [50, 60], [50, 50]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
      "coordinates": [[[60.0003, 50], [70, 50], [70, 60], [60.0003, 60], [60.0003, 50]]]}}]})");
  const auto r = mapcompiler_cli("validate " + test::quoted(input), dir);
  INFO("stderr: " << r.err);
  CHECK(r.code == 0);
  const auto lines = lines_of(r.err);
  REQUIRE(lines.size() == 3);
  CHECK_THAT(lines[0], Contains("0.0003 apart") && Contains("mapcompiler prepare") && Contains("2 places in all"));
  CHECK_THAT(lines[1], StartsWith("  1. 0.0003 apart at (60.000, "));
  CHECK_THAT(lines[2], StartsWith("  2. 0.0005 apart at (20.000, "));
  // The same file prepared: the pairs are closed into two obstacles, no sliver is left.
  mc::PrepareOptions o;
  o.planar_units = formats::Units::m;
  const mc::PreparedEnvironment p = mc::prepare_environment(input.string(), o);
  CHECK(p.environment.obstacles.size() == 2);
  CHECK(mc::close_features(p.environment, mc::compile_clearance(p.environment), 1e-5).empty());
}

TEST_CASE("geographic messages: compile names each obstacle with its lon/lat, slivers too", "[prepare][geo][messages]") {
  // Two buildings 0.3 m apart in lon/lat (about 0.000004° at 51° N), one far away.
  const fs::path dir = scratch("geo_messages");
  const fs::path input = dir / "town.geojson";
  write_text(input, R"({"type": "FeatureCollection", "features": [
    {"type": "Feature", "properties": {"role": "region"}, "geometry": {"type": "Polygon",
      "coordinates": [[[14.2400, 51.4300], [14.2460, 51.4300], [14.2460, 51.4340], [14.2400, 51.4340], [14.2400, 51.4300]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
      "coordinates": [[[14.2410, 51.4310], [14.2420, 51.4310], [14.2420, 51.4316], [14.2410, 51.4316], [14.2410, 51.4310]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
      "coordinates": [[[14.242004, 51.4310], [14.2430, 51.4310], [14.2430, 51.4316], [14.242004, 51.4316], [14.242004, 51.4310]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
      "coordinates": [[[14.2440, 51.4325], [14.2450, 51.4325], [14.2450, 51.4332], [14.2440, 51.4332], [14.2440, 51.4325]]]}}]})");
  const formats::Environment env = mc::load_environment(input.string());
  REQUIRE(env.geo);
  const auto close = mc::close_features(env, 0.5, 1e-5);
  REQUIRE(close.size() == 1);
  const std::string at = formats::format_lonlat(env.geo->to_lonlat(close.front().at));
  CHECK_THAT(close.front().description, Contains("lon/lat " + at));

  // The far building alone compiles; its label locates it.
  formats::Environment far = env;
  far.obstacles = {env.obstacles.back()};
  const mc::CompilePlan plan = mc::compile_plan(far, mc::DecompositionMethod::automatic);
  REQUIRE(plan.polygons.size() >= 1);
  Point2 mean(0.0, 0.0);
  for (const auto& q : far.obstacles[0].ring) mean += q;
  mean /= static_cast<double>(far.obstacles[0].ring.size());
  CHECK(plan.polygons[0].label ==
        "obstacle (feature 3 near lon/lat " + formats::format_lonlat(env.geo->to_lonlat(mean)) + ")");
}
