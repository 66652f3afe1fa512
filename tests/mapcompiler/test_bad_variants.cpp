// The bad polygon geometries of tests/data/bad/env/ are rejected whatever the winding and the
// start vertex of each ring. Every such file is read, and variants are generated from its rings:
// each ring alone in both windings from every start vertex, and all rings at once in both
// windings from three start vertices. Each variant goes through mapcompiler::normalize_environment
// and must be rejected with the same class of message (the same problem words, the same feature
// and the same contact point as the file itself). Two variants per file are also written to a file
// (the file's own format) and given to `mapcompiler validate -o`: exit 1, one line on stderr,
// nothing written.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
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

const std::string kBad = std::string(DIFFEOMAP_BAD_DATA) + "/env/";

/// A bad geometry file and the fragments every variant's message must contain: the problem
/// words, and the feature or point that does not depend on the ring's order.
struct Case {
  const char* file;
  std::vector<const char*> fragments;
};

const std::vector<Case> kCases = {
    {"bowtie_region.geojson", {"feature 0 ring 0 edge ", "self-intersection (edges cross)"}},
    {"bowtie_obstacle.geojson", {"feature 1 ring 0 edge ", "self-intersection (edges cross)"}},
    {"wkt_bowtie_hole.wkt", {"feature 0 ring 1 edge ", "self-intersection (edges cross)"}},
    {"pinch_region.geojson", {"feature 0 ring 0 edge ", "self-intersection (pinch: vertex ", "at (5, 0) touches another edge"}},
    {"pinch_obstacle.geojson", {"feature 1 ring 0 edge ", "self-intersection (pinch: vertex ", "at (4, 2) touches another edge"}},
    {"spike.geojson", {"feature 1 ring 0 vertex ", "the ring doubles back on itself at (4, 6) (zero-width spike)"}},
    {"collinear_ring.geojson", {"feature 1 ring 0: fewer than three distinct, non-collinear vertices (zero area)"}},
    {"obstacle_outside.geojson", {"feature 2 ring 0: obstacle lies wholly outside the region"}},
    {"obstacle_outside_touching.geojson", {"feature 1 ring 0: obstacle lies wholly outside the region"}},
    {"hole_outside_region.geojson", {"feature 0 ring 1: obstacle lies wholly outside the region"}},
    {"no_free_space.geojson", {"feature 0 ring 0: the obstacles (feature 1 ring 0) cover the whole region; no free space is left"}},
    {"no_free_space_exact.geojson", {"feature 0 ring 0: the obstacles (feature 1 ring 0) cover the whole region; no free space is left"}},
    {"split_free_space.geojson", {"split the free space into 2 disconnected parts", "(obstacles reaching the region boundary: feature 1 ring 0)"}},
    {"pocket_enclosed.wkt", {"split the free space into 2 disconnected parts", "enclose a pocket"}},
    {"obstacles_touch_at_point.geojson", {"obstacle (feature 1) edge ", "obstacle (feature 2) edge ", "touch at a single point", " at (4, 4))"}},
    {"obstacle_touches_region_at_point.geojson", {"region boundary edge ", "obstacle (feature 1) edge ", "touch at a single point", " at (0, 5))"}},
    {"hole_touches_region_at_vertex.wkt", {"region boundary edge ", "obstacle (feature 0) edge ", "touch at a single point", " at (0, 0))"}},
    {"bay_pinches_region.wkt", {"region boundary with the bays of feature 0 polygon 1 ring 0 edge ", "touches itself at a single point", " at (5, 10))"}},
};

/// The ring in the other winding (reversed) and/or started at vertex `start` (modulo its size).
std::vector<Point2> variant(std::vector<Point2> r, bool reverse, size_t start) {
  if (reverse) std::reverse(r.begin(), r.end());
  std::rotate(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(start % r.size()), r.end());
  return r;
}

/// Ring k of an environment: 0 is the region, k > 0 obstacle k - 1.
SourceRing& ring_of(RawEnvironment& e, size_t k) { return k == 0 ? e.region : e.obstacles[k - 1]; }
const SourceRing& ring_of(const RawEnvironment& e, size_t k) {
  return k == 0 ? e.region : e.obstacles[k - 1];
}
size_t ring_count(const RawEnvironment& e) { return 1 + e.obstacles.size(); }

/// One variant of an environment and a description of it for failure messages.
struct Variant {
  RawEnvironment env;
  std::string what;
};

/// Every ring alone, both windings, every start vertex; then all rings together, both windings,
/// start vertices 0, 1 and 2.
std::vector<Variant> variants_of(const RawEnvironment& raw) {
  std::vector<Variant> out;
  for (size_t k = 0; k < ring_count(raw); ++k) {
    const size_t n = ring_of(raw, k).points.size();
    for (bool rev : {false, true}) {
      for (size_t s = 0; s < n; ++s) {
        Variant v{raw, ""};
        ring_of(v.env, k).points = variant(ring_of(raw, k).points, rev, s);
        v.what = "ring " + std::to_string(k) + (rev ? " reversed" : "") + " from vertex " + std::to_string(s);
        out.push_back(std::move(v));
      }
    }
  }
  for (bool rev : {false, true}) {
    for (size_t s = 0; s < 3; ++s) {
      Variant v{raw, std::string("every ring") + (rev ? " reversed" : "") + " from vertex " + std::to_string(s)};
      for (size_t k = 0; k < ring_count(v.env); ++k) {
        ring_of(v.env, k).points = variant(ring_of(v.env, k).points, rev, s);
      }
      out.push_back(std::move(v));
    }
  }
  return out;
}

// ------------------------------------------------------------------------ writing a variant

/// The rings of `env` grouped as the reader numbered them: feature -> polygon -> ring -> points.
using Layout = std::map<int, std::map<int, std::map<int, const SourceRing*>>>;

Layout layout_of(const RawEnvironment& env) {
  Layout l;
  for (size_t k = 0; k < ring_count(env); ++k) {
    const SourceRing& r = ring_of(env, k);
    l[r.feature][r.polygon][r.ring] = &r;
  }
  return l;
}

nlohmann::json ring_json(const SourceRing& r) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : r.points) a.push_back({p.x(), p.y()});
  a.push_back({r.points.front().x(), r.points.front().y()});  // closed
  return a;
}

/// A GeoJSON FeatureCollection that the reader numbers exactly as `env` (features, polygons,
/// rings, names, units).
std::string to_geojson_raw(const RawEnvironment& env) {
  nlohmann::json features = nlohmann::json::array();
  for (const auto& [feature, polys] : layout_of(env)) {
    REQUIRE(feature == static_cast<int>(features.size()));  // features are numbered densely
    nlohmann::json coords = nlohmann::json::array();
    for (const auto& [p, rings] : polys) {
      nlohmann::json poly = nlohmann::json::array();
      for (const auto& [ri, r] : rings) poly.push_back(ring_json(*r));
      coords.push_back(poly);
    }
    const SourceRing& first = *polys.begin()->second.begin()->second;
    nlohmann::json props = {{"role", feature == env.region.feature ? "region" : "obstacle"}};
    if (!first.name.empty()) props["name"] = first.name;
    const bool multi = polys.size() > 1;
    features.push_back({{"type", "Feature"},
                        {"properties", props},
                        {"geometry", {{"type", multi ? "MultiPolygon" : "Polygon"},
                                      {"coordinates", multi ? coords : coords[0]}}}});
  }
  const nlohmann::json doc = {{"type", "FeatureCollection"},
                              {"units", to_string(env.units)},
                              {"features", features}};
  return doc.dump();
}

/// WKT (POLYGON, or MULTIPOLYGON when there are several polygons) numbered exactly as `env`.
std::string to_wkt_raw(const RawEnvironment& env) {
  const Layout l = layout_of(env);
  REQUIRE(l.size() == 1);  // WKT has one feature
  const auto& polys = l.begin()->second;
  std::ostringstream s;
  s.precision(17);
  auto ring = [&](const SourceRing& r) {
    s << "(";
    for (size_t i = 0; i <= r.points.size(); ++i) {
      const Point2& p = r.points[i % r.points.size()];
      s << (i ? ", " : "") << p.x() << " " << p.y();
    }
    s << ")";
  };
  auto polygon = [&](const std::map<int, const SourceRing*>& rings) {
    s << "(";
    bool first = true;
    for (const auto& [ri, r] : rings) {
      if (!first) s << ", ";
      first = false;
      ring(*r);
    }
    s << ")";
  };
  if (polys.size() == 1) {
    s << "POLYGON ";
    polygon(polys.begin()->second);
  } else {
    s << "MULTIPOLYGON (";
    bool first = true;
    for (const auto& [p, rings] : polys) {
      if (!first) s << ", ";
      first = false;
      polygon(rings);
    }
    s << ")";
  }
  return s.str();
}

bool same_points(const std::vector<Point2>& a, const std::vector<Point2>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (!(a[i].x() == b[i].x() && a[i].y() == b[i].y())) return false;
  }
  return true;
}

// ------------------------------------------------------------------------------ the CLI runner

using test::quoted;
using test::Run;
Run run_mapcompiler(const std::string& args, const fs::path& scratch) {
  return test::run_captured(DIFFEOMAP_MAPCOMPILER, args, scratch);
}

size_t line_count(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST_CASE("bad geometry: every winding and start vertex of every ring gets the same rejection",
          "[normalize][reject][variants]") {
  size_t total = 0;
  for (const Case& c : kCases) {
    const std::string path = kBad + c.file;
    const RawEnvironment raw = read_environment(path);
    // The file itself, then every variant.
    const auto vs = variants_of(raw);
    REQUIRE(vs.size() >= 2 * 3 * ring_count(raw));
    for (const Variant& v : vs) {
      INFO(c.file << ", " << v.what);
      const std::string m =
          diffeomap::test::error_of([&] { mapcompiler::normalize_environment(v.env); });
      diffeomap::test::check_message(m, path + ": ", {});
      for (const char* f : c.fragments) CHECK_THAT(m, Contains(f));
      ++total;
    }
  }
  CHECK(total > 400);
}

TEST_CASE("bad geometry: reordered files through `mapcompiler validate`: exit 1, one line, nothing written",
          "[normalize][reject][variants][cli]") {
  const fs::path root = diffeomap::test::output_dir() / "bad_variants";
  fs::remove_all(root);
  for (const Case& c : kCases) {
    const RawEnvironment raw = read_environment(kBad + c.file);
    const bool wkt = fs::path(c.file).extension() == ".wkt";
    for (int k = 0; k < 2; ++k) {
      // every ring reversed from vertex 1; every ring in its own winding from vertex 2
      RawEnvironment v = raw;
      for (size_t r = 0; r < ring_count(v); ++r) {
        ring_of(v, r).points = variant(ring_of(v, r).points, k == 0, k == 0 ? 1 : 2);
      }
      const fs::path dir = root / (fs::path(c.file).stem().string() + "_" + std::to_string(k));
      fs::create_directories(dir / "out");
      const fs::path file = dir / (std::string("variant") + (wkt ? ".wkt" : ".geojson"));
      {
        std::ofstream(file, std::ios::binary) << (wkt ? to_wkt_raw(v) : to_geojson_raw(v));
      }
      // The file reads back to exactly the variant's rings, numbered as in the original.
      const RawEnvironment back = read_environment(file.string());
      REQUIRE(ring_count(back) == ring_count(v));
      for (size_t r = 0; r < ring_count(v); ++r) {
        const SourceRing& a = ring_of(back, r);
        const SourceRing& b = ring_of(v, r);
        CHECK(a.where() == b.where());
        CHECK(same_points(a.points, b.points));
      }
      const Run run = run_mapcompiler(
          "validate " + quoted(file) + " -o " + quoted(dir / "out" / "env.geojson"), dir);
      INFO(c.file << " variant " << k << ": stderr: " << run.err);
      CHECK(run.code == 1);
      CHECK(run.out.empty());
      REQUIRE(line_count(run.err) == 1);
      CHECK_THAT(run.err, StartsWith("mapcompiler: " + file.string() + ": "));
      for (const char* f : c.fragments) CHECK_THAT(run.err, Contains(f));
      CHECK(fs::is_empty(dir / "out"));
    }
  }
}
