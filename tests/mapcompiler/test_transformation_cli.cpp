// End-to-end: `mapcompiler compile / inspect / check / query` on the samples and on random
// environments, plus an independent checker that uses nothing but `query`.
#include <unistd.h>
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "../common/cli_run.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/elementary.hpp"
#include "diffeomap/runtime/map.hpp"
#include "diffeomap/text.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;

namespace {

using test::quoted;
using test::Run;

/// Runs the mapcompiler with arguments (paths quoted()); stdin from a file if given.
Run run(const std::string& args, const std::string& stdin_text = "") {
  static int counter = 0;
  // the pid keeps test cases that ctest runs in parallel apart
  const std::string base = diffeomap::test::output_dir().string() + "/cli_phi_" + std::to_string(::getpid()) + "_" +
                           std::to_string(counter++);
  const std::string in = base + ".in";
  {
    std::ofstream f(in);
    f << stdin_text;
  }
  return test::run_captured(DIFFEOMAP_MAPCOMPILER, args + " <" + quoted(in), base + ".out",
                            base + ".err");
}

std::string out_path(const std::string& name) { return diffeomap::test::output_dir().string() + "/" + name; }
std::string sample(const std::string& name) { return std::string(DIFFEOMAP_SAMPLES_DIR) + "/" + name; }

std::vector<std::array<double, 4>> parse_rows(const std::string& text) {
  std::vector<std::array<double, 4>> rows;
  std::istringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) {
    std::istringstream ls(line);
    std::array<double, 4> r{NAN, NAN, NAN, NAN};
    std::string tok;
    int k = 0;
    while (ls >> tok && k < 4) r[static_cast<std::size_t>(k++)] = std::stod(tok);
    rows.push_back(r);
  }
  return rows;
}

const Ring kU = {{3, 3}, {7, 3}, {7, 7}, {6, 7}, {6, 4.5}, {4, 4.5}, {4, 7}, {3, 7}};

/// The independent checker: φ⁻¹ of a grid over Q must land in F, φ of it must come back, and φ
/// along fine lines must not tear. Only `query` is used.
void independent_check(const std::string& dmap, const std::vector<Ring>& obstacles) {
  std::string pts;
  std::vector<Point2> qs;
  for (int j = 0; j < 60; ++j)
    for (int i = 0; i < 60; ++i) {
      const Point2 q(0.05 + 9.9 * (i + 0.37) / 60, 0.05 + 9.9 * (j + 0.61) / 60);
      qs.push_back(q);
      pts += std::to_string(q.x()) + " " + std::to_string(q.y()) + "\n";
    }
  const Run inv = run("query " + quoted(dmap) + " --fn phi-inv", pts);
  REQUIRE(inv.code == 0);
  const auto pre = parse_rows(inv.out);
  REQUIRE(pre.size() == qs.size());
  std::string back_in;
  int inside = 0, missing = 0;
  for (const auto& r : pre) {
    if (std::isnan(r[0])) {
      ++missing;
      back_in += "0 0\n";
      continue;
    }
    const Point2 p(r[0], r[1]);
    for (const auto& ob : obstacles)
      if (point_in_ring(p, ob) && runtime::distance_to_ring(ob, p) > 1e-3) ++inside;
    back_in += printf_string("%.17g %.17g\n", p.x(), p.y());
  }
  CHECK(missing == 0);
  CHECK(inside == 0);
  const Run fwd = run("query " + quoted(dmap) + " --fn phi", back_in);
  REQUIRE(fwd.code == 0);
  const auto img = parse_rows(fwd.out);
  REQUIRE(img.size() == qs.size());
  double worst = 0;
  for (std::size_t k = 0; k < qs.size(); ++k)
    if (!std::isnan(img[k][0])) worst = std::max(worst, std::hypot(img[k][0] - qs[k].x(), img[k][1] - qs[k].y()));
  CHECK(worst < 0.02);  // table φ ∘ table φ⁻¹, both ≤ 1e-3·diam
  // no tear: φ along horizontal lines, consecutive free points 1e-3 apart. Within kWallLayer of
  // an obstacle the jumps are the collapse's own steepness, not tears: a concentrated back
  // collapse keeps its shear in a layer next to the piece (points 2e-3 from scenario 1's U move
  // 0.24 apart), and a point on ∂O maps to K.
  constexpr double kWallLayer = 1e-2;
  std::vector<Point2> line;
  std::string line_pts;
  for (double y : {1.0, 3.2, 4.4, 5.0, 6.1, 7.3, 8.8})
    for (int i = 0; i <= 10000; ++i) {
      line.emplace_back(i * 1e-3, y);
      line_pts += std::to_string(i * 1e-3) + " " + std::to_string(y) + "\n";
    }
  const auto clear_of_walls = [&](const Point2& p) {
    for (const auto& ob : obstacles)
      if (runtime::distance_to_ring(ob, p) < kWallLayer) return false;
    return true;
  };
  const Run l = run("query " + quoted(dmap) + " --fn phi", line_pts);
  REQUIRE(l.code == 0);
  const auto lv = parse_rows(l.out);
  REQUIRE(lv.size() == line.size());
  double jump = 0;
  int pairs = 0;
  for (std::size_t k = 1; k < lv.size(); ++k) {
    if (k % 10001 == 0 || std::isnan(lv[k][0]) || std::isnan(lv[k - 1][0])) continue;
    if (!clear_of_walls(line[k]) || !clear_of_walls(line[k - 1])) continue;
    ++pairs;
    jump = std::max(jump, std::hypot(lv[k][0] - lv[k - 1][0], lv[k][1] - lv[k - 1][1]));
  }
  CHECK(pairs > 50000);
  CHECK(jump < 0.25);  // 1e-3 apart: a tear would show as a jump of the order of the obstacles
}

}  // namespace

#ifdef DIFFEOMAP_MAPCOMPILER
TEST_CASE("compile, inspect, check and query scenario1", "[cli][scenario1]") {
  const std::string dmap = out_path("phi_scenario1.dmap");
  const Run c = run("compile " + quoted(sample("scenario1.geojson")) + " -o " + quoted(dmap) +
                    " --grid 129 -q");
  INFO(c.err);
  REQUIRE(c.code == 0);
  const Run i = run("inspect " + quoted(dmap) + " --json");
  REQUIRE(i.code == 0);
  const auto j = nlohmann::json::parse(i.out);
  CHECK(j["format_version"] == formats::kDmapFormatVersion);
  CHECK_FALSE(j.contains("crs"));  // planar
  CHECK(j["steps"].size() >= 3);
  CHECK(j["collapse_points"].size() == 1);
  const Run k = run("check " + quoted(dmap) + " --json --samples 80");
  INFO(k.out);
  CHECK(k.code == 0);
  CHECK(nlohmann::json::parse(k.out)["passed"] == true);
  // obstacle point → nan, free point → finite, run goes on
  const Run q = run("query " + quoted(dmap) + " --fn phi", "3.5 5\n1 1\n# comment\n\n5 9\n");
  REQUIRE(q.code == 0);
  const auto rows = parse_rows(q.out);
  REQUIRE(rows.size() == 3);
  CHECK(std::isnan(rows[0][0]));
  CHECK(!std::isnan(rows[1][0]));
  CHECK(!std::isnan(rows[2][0]));
  const Run jq = run("query " + quoted(dmap) + " --fn jacobian --exact", "5 9\n3.5 5\n");
  const auto jr = parse_rows(jq.out);
  REQUIRE(jr.size() == 2);
  CHECK(jr[0][0] * jr[0][3] - jr[0][1] * jr[0][2] > 0.0);
  CHECK(std::isnan(jr[1][3]));
  const Run bad = run("query " + quoted(dmap) + " --fn phi", "1 2 3\n");
  CHECK(bad.code == 1);
  CHECK(bad.err.find("line 1") != std::string::npos);
  independent_check(dmap, {kU});
}

/// n points uniform in `box` grown by 5 %, then n within 10⁻⁹..10⁻² of `diam` of the rings'
/// edges (either side), edges drawn by length; fixed seed.
std::vector<Point2> uniform_and_near_walls(const Box2& box, const std::vector<Ring>& rings, double diam,
                                           int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<Point2> pts;
  const Vector2 pad = 0.05 * box.extent();
  for (int k = 0; k < n; ++k)
    pts.emplace_back(box.min.x() - pad.x() + u01(rng) * (box.extent().x() + 2 * pad.x()),
                     box.min.y() - pad.y() + u01(rng) * (box.extent().y() + 2 * pad.y()));
  std::vector<std::pair<Point2, Point2>> edges;
  std::vector<double> lengths;
  for (const Ring& r : rings)
    for (std::size_t i = 0; i < r.size(); ++i) {
      edges.emplace_back(r[i], r[(i + 1) % r.size()]);
      lengths.push_back((edges.back().second - edges.back().first).norm());
    }
  std::discrete_distribution<std::size_t> pick(lengths.begin(), lengths.end());
  for (int k = 0; k < n; ++k) {
    const auto& [a, b] = edges[pick(rng)];
    const Vector2 t = (b - a).normalized(), normal(-t.y(), t.x());
    const double d = diam * std::pow(10.0, -9.0 + 7.0 * u01(rng)) * (u01(rng) < 0.5 ? -1.0 : 1.0);
    pts.push_back(a + u01(rng) * (b - a) + d * normal);
  }
  return pts;
}

std::string as_lines(const std::vector<Point2>& pts) {
  std::string text;
  for (const Point2& p : pts) text += printf_string("%.17g %.17g\n", p.x(), p.y());
  return text;
}

/// |a − b| over every row, with NaN patterns required equal (NaN rows count 0).
double worst_difference(const std::vector<std::array<double, 4>>& a, const std::vector<std::array<double, 4>>& b,
                        int width) {
  REQUIRE(a.size() == b.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k)
    for (int e = 0; e < width; ++e) {
      const double x = a[k][static_cast<std::size_t>(e)], y = b[k][static_cast<std::size_t>(e)];
      INFO("row " << k << ", entry " << e << ": " << x << " vs " << y);
      REQUIRE(std::isnan(x) == std::isnan(y));
      if (!std::isnan(x)) worst = std::max(worst, std::abs(x - y));
    }
  return worst;
}

TEST_CASE("query is the runtime's lookup: phi, phi-inv and J agree with runtime::Map", "[cli][scenario1][lookup]") {
  // Issue 32: query went through the compiler's own table reader, which kept every flagged cell
  // exact where runtime::Map re-qualifies it; they differed by 2.5e-4·diam. One lookup now.
  const std::string dmap = out_path("lookup_scenario1.dmap");
  const Run c = run("compile " + quoted(sample("scenario1.geojson")) + " -o " + quoted(dmap) + " -q");
  INFO(c.err);
  REQUIRE(c.code == 0);
  const auto map = runtime::Map::load(dmap);
  const formats::DmapFile& f = map->file();
  const double diam = bounding_box(f.region).extent().norm();
  std::vector<Ring> walls = f.obstacles;
  walls.push_back(f.region);
  const std::vector<Point2> free_pts = uniform_and_near_walls(bounding_box(f.region), walls, diam, 3000, 32);
  // φ⁻¹'s points: uniform over the hull's box, and the images of the points near the walls
  std::vector<Point2> image_pts = uniform_and_near_walls(bounding_box(f.hull), {f.hull}, diam, 3000, 33);
  for (std::size_t k = 3000; k < free_pts.size(); ++k)
    if (const auto q = map->phi_exact(free_pts[k])) image_pts[k] = *q;
  std::vector<std::array<double, 4>> phi_rt, inv_rt, jac_rt;
  for (const Point2& p : free_pts) {
    const auto q = map->phi(p);
    phi_rt.push_back(q ? std::array<double, 4>{q->x(), q->y(), NAN, NAN} : std::array<double, 4>{NAN, NAN, NAN, NAN});
    const auto J = map->jacobian(p);
    jac_rt.push_back(J ? std::array<double, 4>{(*J)(0, 0), (*J)(0, 1), (*J)(1, 0), (*J)(1, 1)}
                       : std::array<double, 4>{NAN, NAN, NAN, NAN});
  }
  for (const Point2& q : image_pts) {
    const auto p = map->phi_inv(q);
    inv_rt.push_back(p ? std::array<double, 4>{p->x(), p->y(), NAN, NAN} : std::array<double, 4>{NAN, NAN, NAN, NAN});
  }
  int finite_phi = 0;
  for (const auto& r : phi_rt) finite_phi += std::isnan(r[0]) ? 0 : 1;
  CHECK(finite_phi > 3000);  // most points, near the walls too, are in F
  const Run qp = run("query " + quoted(dmap) + " --fn phi", as_lines(free_pts));
  const Run qi = run("query " + quoted(dmap) + " --fn phi-inv", as_lines(image_pts));
  const Run qj = run("query " + quoted(dmap) + " --fn jacobian", as_lines(free_pts));
  REQUIRE((qp.code == 0 && qi.code == 0 && qj.code == 0));
  CHECK(worst_difference(parse_rows(qp.out), phi_rt, 2) <= 1e-12 * diam);
  CHECK(worst_difference(parse_rows(qi.out), inv_rt, 2) <= 1e-12 * diam);
  CHECK(worst_difference(parse_rows(qj.out), jac_rt, 4) <= 1e-12);
  // and the lookup is not the exact chain: some re-qualified cells read the table
  double table_vs_exact = 0.0;
  for (std::size_t k = 0; k < free_pts.size(); ++k)
    if (const auto e = map->phi_exact(free_pts[k]); e && !std::isnan(phi_rt[k][0]))
      table_vs_exact = std::max(table_vs_exact, (Point2(phi_rt[k][0], phi_rt[k][1]) - *e).norm());
  CHECK(table_vs_exact > 0.0);
}

TEST_CASE("check's 4.fd measures the Jacobian, not the differences' step", "[cli][check][fd]") {
  // Issue 32, item 7: 4.fd read 9.9e-7 against its limit of 1e-6 on every real map, because the
  // step was shrunk only where the limit was passed. comb5's narrow slots read 9.56e-7; the
  // analytic Jacobian matches its differences to about 3e-9 there.
  const std::string dmap = out_path("fd_comb5.dmap");
  const Run c = run("compile " + quoted(sample("comb5.geojson")) + " -o " + quoted(dmap) + " --grid 129 -q");
  INFO(c.err);
  REQUIRE(c.code == 0);
  const Run k = run("check " + quoted(dmap) + " --json");
  const auto j = nlohmann::json::parse(k.out);
  const auto fd = std::find_if(j["metrics"].begin(), j["metrics"].end(), [](const auto& m) { return m["id"] == "4.fd"; });
  REQUIRE(fd != j["metrics"].end());
  INFO(fd->dump());
  CHECK((*fd)["status"] == "pass");
  CHECK((*fd)["value"].get<double>() < 0.05 * (*fd)["limit"].get<double>());
}

TEST_CASE("compile and check scenario2", "[cli][scenario2]") {
  const std::string dmap = out_path("phi_scenario2.dmap");
  const Run c = run("compile " + quoted(sample("scenario2.geojson")) + " -o " + quoted(dmap) +
                    " --grid 129 -q");
  INFO(c.err);
  REQUIRE(c.code == 0);
  const Run k = run("check " + quoted(dmap) + " --samples 80");
  INFO(k.out);
  CHECK(k.code == 0);
  const Ring pent = {{1.5, 6.5}, {3, 6}, {3.5, 7.5}, {2.5, 8.5}, {1.2, 8}};
  const Ring comb = {{4.5, 2}, {5.3, 2}, {5.3, 5}, {6.5, 5}, {6.5, 2.5}, {7.3, 2.5}, {7.3, 5},
                     {8.2, 5}, {8.2, 3}, {9, 3}, {9, 6}, {4.5, 6}};
  independent_check(dmap, {pent, comb});
}

TEST_CASE("a damaged .dmap is rejected with a byte offset and no crash", "[cli][dmap]") {
  const std::string dmap = out_path("phi_damaged.dmap");
  const Run c = run("compile " + quoted(sample("scenario1.geojson")) + " -o " + quoted(dmap) +
                    " --grid 17 -q");
  REQUIRE(c.code == 0);
  std::string bytes;
  {
    std::ifstream f(dmap, std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    bytes = s.str();
  }
  {
    std::ofstream f(dmap, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  for (const char* cmd : {"inspect ", "check ", "query "}) {
    const Run r =
        run(std::string(cmd) + quoted(dmap) + (std::string(cmd) == "query " ? " --fn phi" : ""),
            "1 1\n");
    CHECK(r.code == 1);
    CHECK(r.err.find("byte ") != std::string::npos);
  }
}

TEST_CASE("random concave environments compile and pass check, or are rejected cleanly",
          "[cli][random]") {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int compiled = 0;
  for (int e = 0; e < 6; ++e) {
    // an L, a comb or a U at random places, plus a convex polygon
    const double ox = 1.0 + 4.0 * U(rng), oy = 1.0 + 4.0 * U(rng), s = 0.8 + 0.6 * U(rng);
    std::vector<std::pair<double, double>> concave;
    switch (e % 3) {
      case 0: concave = {{0, 0}, {3, 0}, {3, 1}, {1, 1}, {1, 3}, {0, 3}}; break;                       // L
      case 1: concave = {{0, 0}, {1, 0}, {1, 2}, {2, 2}, {2, 0}, {3, 0}, {3, 3}, {0, 3}}; break;       // U
      case 2: concave = {{0, 0}, {0.6, 0}, {0.6, 2}, {1.4, 2}, {1.4, 0.5}, {2, 0.5}, {2, 2}, {2.6, 2},
                         {2.6, 0}, {3.2, 0}, {3.2, 3}, {0, 3}}; break;                                  // comb
    }
    std::ostringstream g;
    g << "{\"units\":\"km\",\"type\":\"FeatureCollection\",\"features\":[";
    g << "{\"type\":\"Feature\",\"properties\":{\"role\":\"region\"},\"geometry\":{\"type\":\"Polygon\","
         "\"coordinates\":[[[0,0],[10,0],[10,10],[0,10],[0,0]]]}},";
    g << "{\"type\":\"Feature\",\"properties\":{\"role\":\"obstacle\"},\"geometry\":{\"type\":\"Polygon\","
         "\"coordinates\":[[";
    for (std::size_t k = 0; k <= concave.size(); ++k) {
      const auto& p = concave[k % concave.size()];
      g << (k ? "," : "") << "[" << ox + s * p.first << "," << oy + s * p.second << "]";
    }
    g << "]]}},";
    const double cx = ox > 4.0 ? 1.6 : 8.4, cy = 1.5 + 7.0 * U(rng);
    g << "{\"type\":\"Feature\",\"properties\":{\"role\":\"obstacle\"},\"geometry\":{\"type\":\"Polygon\","
         "\"coordinates\":[[["
      << cx - 0.7 << "," << cy - 0.5 << "],[" << cx + 0.6 << "," << cy - 0.6 << "],[" << cx + 0.2 << "," << cy + 0.8
      << "],[" << cx - 0.7 << "," << cy - 0.5 << "]]]}}]}";
    const std::string env = out_path("phi_random_" + std::to_string(e) + ".geojson");
    {
      std::ofstream f(env);
      f << g.str();
    }
    const std::string dmap = out_path("phi_random_" + std::to_string(e) + ".dmap");
    std::filesystem::remove(dmap);
    const Run c = run("compile " + quoted(env) + " -o " + quoted(dmap) + " --grid 97 -q");
    INFO("environment " << e << ": " << g.str() << "\n" << c.err);
    if (c.code != 0) {
      // a rejection must be one clear line and leave no file behind
      CHECK(c.err.find('\n') == c.err.size() - 1);
      CHECK(!std::filesystem::exists(dmap));
      continue;
    }
    ++compiled;
    const Run k = run("check " + quoted(dmap) + " --samples 60");
    INFO(k.out);
    CHECK(k.code == 0);
  }
  CHECK(compiled >= 4);
}

TEST_CASE("bays: nonconvex regions and obstacles touching the boundary meet the contract",
          "[cli][bays]") {
  const std::vector<std::pair<std::string, std::string>> envs = {
      {"L_region", R"({"units":"km","type":"FeatureCollection","features":[
        {"type":"Feature","properties":{"role":"region"},"geometry":{"type":"Polygon","coordinates":
          [[[0,0],[10,0],[10,5],[5,5],[5,10],[0,10],[0,0]]]}},
        {"type":"Feature","properties":{"role":"obstacle"},"geometry":{"type":"Polygon","coordinates":
          [[[2,2],[3,2],[3,3],[2,3],[2,2]]]}}]})"},
      {"touching", R"({"units":"km","type":"FeatureCollection","features":[
        {"type":"Feature","properties":{"role":"region"},"geometry":{"type":"Polygon","coordinates":
          [[[0,0],[10,0],[10,10],[0,10],[0,0]]]}},
        {"type":"Feature","properties":{"role":"obstacle"},"geometry":{"type":"Polygon","coordinates":
          [[[0,4],[3,4],[3,6],[0,6],[0,4]]]}},
        {"type":"Feature","properties":{"role":"obstacle"},"geometry":{"type":"Polygon","coordinates":
          [[[6,6],[8,6],[7,8],[6,6]]]}}]})"},
      {"deep_notch", R"({"units":"km","type":"FeatureCollection","features":[
        {"type":"Feature","properties":{"role":"region"},"geometry":{"type":"Polygon","coordinates":
          [[[0,0],[10,0],[10,10],[7,10],[7,3],[6,3],[6,10],[0,10],[0,0]]]}}]})"},
      {"irregular_region", R"({"units":"km","type":"FeatureCollection","features":[
        {"type":"Feature","properties":{"role":"region"},"geometry":{"type":"Polygon","coordinates":
          [[[0,0],[4,1],[10,0],[9,5],[10,10],[5,9],[0,10],[1,5],[0,0]]]}},
        {"type":"Feature","properties":{"role":"obstacle"},"geometry":{"type":"Polygon","coordinates":
          [[[4,4],[6,4],[5,6],[4,4]]]}}]})"},
  };
  for (const auto& [name, text] : envs) {
    INFO(name);
    const std::string env = out_path("phi_bay_" + name + ".geojson");
    {
      std::ofstream f(env);
      f << text;
    }
    const std::string dmap = out_path("phi_bay_" + name + ".dmap");
    const Run c = run("compile " + quoted(env) + " -o " + quoted(dmap) + " --grid 129 -q");
    INFO(c.err);
    REQUIRE(c.code == 0);
    const Run k = run("check " + quoted(dmap) + " --samples 70");
    INFO(k.out);
    CHECK(k.code == 0);
  }
}
#endif

TEST_CASE("progress is drawn on a terminal or with --progress, and an error starts on its own line",
          "[cli][progress]") {
  const std::string dmap = out_path("phi_progress.dmap");
  // stderr is a file here: no progress unless asked for.
  const Run quiet =
      run("compile " + quoted(sample("scenario1.geojson")) + " -o " + quoted(dmap) + " --grid 17");
  REQUIRE(quiet.code == 0);
  CHECK(quiet.err.find("compile:") == std::string::npos);
  const Run drawn = run("compile " + quoted(sample("scenario1.geojson")) + " -o " + quoted(dmap) +
                        " --grid 17 --progress");
  REQUIRE(drawn.code == 0);
  CHECK(drawn.err.find("compile: transformation") != std::string::npos);
  CHECK(drawn.err.back() == '\n');  // the progress line is ended
  // Two obstacles closer than the clearance: refused while the progress line is open.
  const std::string env = out_path("phi_progress_close.geojson");
  std::ofstream(env) << R"({"units": "km", "type": "FeatureCollection", "features": [
    {"type": "Feature", "properties": {"role": "region"}, "geometry": {"type": "Polygon",
     "coordinates": [[[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
     "coordinates": [[[1, 1], [2, 1], [2, 2], [1, 2], [1, 1]]]}},
    {"type": "Feature", "properties": {"role": "obstacle"}, "geometry": {"type": "Polygon",
     "coordinates": [[[2.00001, 1], [3, 1], [3, 2], [2.00001, 2], [2.00001, 1]]]}}]})";
  const Run refused = run("compile " + quoted(env) + " -o " +
                          quoted(out_path("phi_progress_close.dmap")) + " --progress");
  CHECK(refused.code == 1);
  const std::size_t at = refused.err.find("mapcompiler: ");
  REQUIRE(at != std::string::npos);
  REQUIRE(at > 0);
  CHECK(refused.err[at - 1] == '\n');  // not glued to "compile: transformation   0%"
  CHECK_FALSE(std::filesystem::exists(out_path("phi_progress_close.dmap")));
}
