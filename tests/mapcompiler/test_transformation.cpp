// Construction of φ along piece trees, tabulation and the §6 contract (check_map), on hand-made
// decompositions of the two samples and on random environments.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/mapcompiler/transformation.hpp"

using namespace diffeomap;
using namespace diffeomap::mapcompiler;

namespace {

Ring rect(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

const Ring kSquare = rect(0, 0, 10, 10);

/// The polygons of make_map: obstacle i with pieces[i].
std::vector<CollapsePolygon> polygons_of(const std::vector<std::vector<Ring>>& pieces) {
  std::vector<CollapsePolygon> polys;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    CollapsePolygon cp;
    cp.obstacle = static_cast<int>(i);
    cp.pieces = pieces[i];
    polys.push_back(cp);
  }
  return polys;
}

/// Tabulates a built transformation into a map.
formats::DmapFile map_of(const Ring& region, const std::vector<Ring>& obstacles, const Transformation& T,
                         int grid) {
  formats::DmapFile m;
  m.region = region;
  m.hull = region;
  m.obstacles = obstacles;
  m.steps = T.steps;
  m.collapse_points = T.collapse_points;
  double diam = 0;
  for (const auto& p : region)
    for (const auto& q : region) diam = std::max(diam, (p - q).norm());
  m.stats.diameter = diam;
  m.stats.area_region = signed_area(region);
  m.stats.area_free = signed_area(region);
  for (const auto& o : obstacles) m.stats.area_free -= signed_area(o);
  m.stats.area_hull = signed_area(region);
  TabulateOptions to;
  to.grid_n = grid;
  to.density_n = 200;
  tabulate(m, to);
  return m;
}

/// Builds, tabulates and returns a map from obstacles given with their pieces.
formats::DmapFile make_map(const Ring& region, const std::vector<Ring>& obstacles,
                           const std::vector<std::vector<Ring>>& pieces, int grid = 97,
                           const TransformOptions& options = {}) {
  const std::vector<CollapsePolygon> polys = polygons_of(pieces);
  return map_of(region, obstacles, build_transformation(region, polys, options), grid);
}

void require_contract(const formats::DmapFile& m) {
  CheckOptions co;
  co.samples_per_side = 90;
  co.quadrature_n = 300;
  const CheckReport r = check_map(m, co);
  for (const auto& x : r.metrics) {
    INFO(x.id << " " << x.name << ": " << x.value << " (limit " << x.limit << ") " << x.detail);
    if (!x.informational) CHECK(x.pass);
  }
  CHECK(r.free_samples > 1000);
}

const Ring kU = {{3, 3}, {7, 3}, {7, 7}, {6, 7}, {6, 4.5}, {4, 4.5}, {4, 7}, {3, 7}};
const Ring kPentagon = {{1.5, 6.5}, {3, 6}, {3.5, 7.5}, {2.5, 8.5}, {1.2, 8}};
const Ring kComb = {{4.5, 2}, {5.3, 2}, {5.3, 5}, {6.5, 5}, {6.5, 2.5}, {7.3, 2.5}, {7.3, 5},
                    {8.2, 5}, {8.2, 3}, {9, 3}, {9, 6}, {4.5, 6}};

}  // namespace

TEST_CASE("scenario1 U as base + two teeth meets the contract", "[transformation][scenario1]") {
  const std::vector<Ring> pieces = {rect(3, 3, 7, 4.5), rect(3, 4.5, 4, 7), rect(6, 4.5, 7, 7)};
  // the base must carry the teeth's corners as (straight-angle) vertices: shared whole edges
  const formats::DmapFile m = make_map(kSquare, {kU}, {pieces});
  REQUIRE(m.steps.size() == 3);
  CHECK(formats::is_point_collapse(m.steps.back().kind));
  CHECK(m.collapse_points.size() == 1);
  require_contract(m);
}

TEST_CASE("scenario1 U as three columns (T-junctions) is split and meets the contract",
          "[transformation][scenario1]") {
  // The brief's decomposition: [3,4]x[3,7], [4,6]x[3,4.5], [6,7]x[3,7]. The columns' flat corners
  // at the shared edges force splits.
  const std::vector<Ring> pieces = {rect(3, 3, 4, 7), rect(4, 3, 6, 4.5), rect(6, 3, 7, 7)};
  // build_transformation has no verification: with the default concentrations (up to 256) this
  // chain misses 2.backward (6.5e-10·diam), which compile's next stages mend. The splits are
  // under test here, so the linear profiles.
  TransformOptions options;
  options.max_concentration = 0.0;
  const formats::DmapFile m = make_map(kSquare, {kU}, {pieces}, 97, options);
  CHECK(m.steps.size() >= 3);
  require_contract(m);
}

TEST_CASE("scenario2 pentagon + comb meets the contract", "[transformation][scenario2]") {
  const std::vector<Ring> comb = {rect(4.5, 5, 9, 6), rect(4.5, 2, 5.3, 5), rect(6.5, 2.5, 7.3, 5),
                                  rect(8.2, 3, 9, 5)};
  const formats::DmapFile m = make_map(kSquare, {kPentagon, kComb}, {{kPentagon}, comb});
  CHECK(m.steps.size() == 5);
  CHECK(m.collapse_points.size() == 2);
  require_contract(m);
}

namespace {
/// The steps of one obstacle, in order.
std::vector<formats::MapStep> steps_of(const Transformation& T, int obstacle) {
  std::vector<formats::MapStep> out;
  for (const auto& s : T.steps)
    if (s.obstacle == obstacle) out.push_back(s);
  return out;
}

bool same_step(const formats::MapStep& a, const formats::MapStep& b) {
  return a.kind == b.kind && a.centre == b.centre && a.cell == b.cell && a.piece == b.piece &&
         a.concentration == b.concentration;
}

bool same_steps(const std::vector<formats::MapStep>& a, const std::vector<formats::MapStep>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), same_step);
}

// Scenario 2 with a triangle beside it: three obstacles, the comb in the middle of the order.
const Ring kTriangle = {{1, 1}, {3, 1.2}, {2, 3}};
std::vector<std::vector<Ring>> three_obstacles() {
  return {{kPentagon},
          {rect(4.5, 5, 9, 6), rect(4.5, 2, 5.3, 5), rect(6.5, 2.5, 7.3, 5), rect(8.2, 3, 9, 5)},
          {kTriangle}};
}
}  // namespace

TEST_CASE("rebuilding one polygon with nothing to avoid reproduces the whole build", "[transformation][rebuild]") {
  // The replayed polygons leave the construction as a full build does (footprints, probes), so
  // the rebuilt one makes the same choices.
  const std::vector<CollapsePolygon> polys = polygons_of(three_obstacles());
  const Transformation T = build_transformation(kSquare, polys);
  for (int k = 0; k < 3; ++k) {
    INFO("rebuilt obstacle " << k);
    const Transformation R = rebuild_transformation(kSquare, polys, {}, T, {k});
    CHECK(same_steps(R.steps, T.steps));
    CHECK(R.collapse_points == T.collapse_points);
    CHECK(R.notes == T.notes);
    CHECK(R.note_polygons == T.note_polygons);
    CHECK(R.chosen == T.chosen);
    CHECK(R.worst_cond == T.worst_cond);
  }
}

TEST_CASE("a polygon rebuilt another way changes its own maps only, and the map meets the contract",
          "[transformation][rebuild]") {
  const std::vector<std::vector<Ring>> pieces = three_obstacles();
  const std::vector<CollapsePolygon> polys = polygons_of(pieces);
  const Transformation T = build_transformation(kSquare, polys);
  TransformOptions avoid_comb;
  avoid_comb.avoid.resize(polys.size());
  avoid_comb.avoid[1].push_back(T.chosen[1]);
  const Transformation R = rebuild_transformation(kSquare, polys, avoid_comb, T, {1});
  CHECK_FALSE(R.chosen[1] == T.chosen[1]);
  CHECK_FALSE(same_steps(steps_of(R, 1), steps_of(T, 1)));
  CHECK(same_steps(steps_of(R, 0), steps_of(T, 0)));
  CHECK(same_steps(steps_of(R, 2), steps_of(T, 2)));
  CHECK(R.chosen[0] == T.chosen[0]);
  CHECK(R.chosen[2] == T.chosen[2]);
  CHECK(R.collapse_points.size() == 3);
  require_contract(map_of(kSquare, {kPentagon, kComb, kTriangle}, R, 97));
}

TEST_CASE("edge collapses scored on the piece's side band meet the contract",
          "[transformation][edge_score]") {
  // The teeth of scenario 1's U and scenario 2's comb are where a wedge's rays run nearly
  // parallel to a piece's side; the side band moves their cells (issue 20), the contract stays.
  TransformOptions band;
  band.edge_score = EdgeScore::side_band;
  band.point_profile = PointProfile::root;
  const std::vector<Ring> u = {rect(3, 3, 7, 4.5), rect(3, 4.5, 4, 7), rect(6, 4.5, 7, 7)};
  const std::vector<Ring> comb = {rect(4.5, 5, 9, 6), rect(4.5, 2, 5.3, 5), rect(6.5, 2.5, 7.3, 5),
                                  rect(8.2, 3, 9, 5)};
  for (const auto& [obstacle, pieces] : {std::pair{kU, u}, std::pair{kComb, comb}}) {
    const formats::DmapFile m = make_map(kSquare, {obstacle}, {pieces}, 97, band);
    int edge_steps = 0;
    for (const auto& s : m.steps) edge_steps += formats::is_point_collapse(s.kind) ? 0 : 1;
    CHECK(edge_steps == static_cast<int>(pieces.size()) - 1);
    require_contract(m);
  }
  CHECK(parse_edge_score(to_string(EdgeScore::side_band)) == EdgeScore::side_band);
  CHECK(parse_edge_score(to_string(EdgeScore::cell_box)) == EdgeScore::cell_box);
  CHECK(parse_edge_score(to_string(EdgeScore::composed)) == EdgeScore::composed);
  CHECK_THROWS_AS(parse_edge_score("harmonic"), Error);
}

TEST_CASE("edge collapses chosen by the composed p99 meet the contract and are no steeper than the band's",
          "[transformation][edge_score]") {
  // EdgeScore::composed builds each polygon every way (roots × composed and band choices) and
  // keeps the lowest p99 over its probes; with one obstacle the band's own map is among those
  // attempts, so the composed map's p99 over its probes is at most the band map's. Check's samples
  // are not the probes, and a p99 of a heavy tail moves by 10-15 % between two sample sets of this
  // size: 25 % slack. (A blind probe set, a grid whose columns missed the steep bands, gave 3.2
  // times the band's p99 on samples/comb5; whether this test's comb would show that was not
  // measured.) The U and the comb alone gain nothing; the gain is where maps stack (scenario 2,
  // below, and docs/transformation.md).
  const std::vector<Ring> u = {rect(3, 3, 7, 4.5), rect(3, 4.5, 4, 7), rect(6, 4.5, 7, 7)};
  const std::vector<Ring> comb = {rect(4.5, 5, 9, 6), rect(4.5, 2, 5.3, 5), rect(6.5, 2.5, 7.3, 5),
                                  rect(8.2, 3, 9, 5)};
  TransformOptions band, composed;
  band.point_profile = composed.point_profile = PointProfile::root;
  band.edge_score = EdgeScore::side_band;
  composed.edge_score = EdgeScore::composed;
  // The choice of cells, not the profile: build_transformation has no verification, and a
  // concentrated profile's steep layer next to a tooth can cost φ⁻¹ its round trip at the base's
  // root-profile collapse point (2.backward; compile then rebuilds with linear profiles).
  // test_acceptance compiles composed maps with concentrated profiles through compile.
  composed.max_concentration = 0.0;
  CheckOptions co;
  co.samples_per_side = 90;
  for (const auto& [obstacle, pieces] : {std::pair{kU, u}, std::pair{kComb, comb}}) {
    const formats::DmapFile by_band = make_map(kSquare, {obstacle}, {pieces}, 97, band);
    const formats::DmapFile by_composed = make_map(kSquare, {obstacle}, {pieces}, 97, composed);
    require_contract(by_composed);
    const double p99_band = check_map(by_band, co).condition.measured.p99;
    const double p99_composed = check_map(by_composed, co).condition.measured.p99;
    INFO("cond p99: band " << p99_band << ", composed " << p99_composed);
    CHECK(p99_composed <= 1.25 * p99_band);
  }
  // Scenario 2's obstacles, where the comb's cells are chosen after the pentagon's point collapse:
  // the attempts are no longer a superset of the band's map, and the composed one is still no
  // steeper (compile's own pieces of samples/scenario2: 1.9 times flatter, docs/transformation.md).
  const std::vector<Ring> comb2 = {rect(4.5, 5, 9, 6), rect(4.5, 2, 5.3, 5), rect(6.5, 2.5, 7.3, 5),
                                   rect(8.2, 3, 9, 5)};
  const formats::DmapFile by_band = make_map(kSquare, {kPentagon, kComb}, {{kPentagon}, comb2}, 97, band);
  const formats::DmapFile by_composed = make_map(kSquare, {kPentagon, kComb}, {{kPentagon}, comb2}, 97, composed);
  require_contract(by_composed);
  const double p99_band = check_map(by_band, co).condition.measured.p99;
  const double p99_composed = check_map(by_composed, co).condition.measured.p99;
  INFO("scenario 2 cond p99: band " << p99_band << ", composed " << p99_composed);
  CHECK(p99_composed <= 1.25 * p99_band);
}

TEST_CASE("triangle leaves collapse onto the body", "[transformation]") {
  // a star-like obstacle: a square with triangular spikes on two sides
  const Ring body = rect(4, 4, 6, 6);
  const Ring spike1 = {{6, 4}, {8, 5}, {6, 6}};
  const Ring spike_top = {{4, 6}, {6, 6}, {5, 8}};
  const Ring obstacle = {{4, 4}, {6, 4}, {8, 5}, {6, 6}, {5, 8}, {4, 6}};
  const formats::DmapFile m = make_map(kSquare, {obstacle}, {{body, spike1, spike_top}});
  // two edge collapses (the chooser picks front or back by the sampled cond) and the root
  CHECK(m.steps.size() == 3);
  CHECK(!formats::is_point_collapse(m.steps[0].kind));
  CHECK(!formats::is_point_collapse(m.steps[1].kind));
  CHECK(formats::is_point_collapse(m.steps[2].kind));
  require_contract(m);
}

TEST_CASE("an environment without room is rejected with a reason", "[transformation]") {
  // two obstacles touching the boundary-free margin at 1e-9: no cell with clearance
  const Ring a = rect(1, 1, 5, 9);
  const Ring b = rect(5 + 1e-9, 1, 9, 9);
  std::vector<CollapsePolygon> polys(2);
  polys[0].obstacle = 0;
  polys[0].pieces = {a};
  polys[1].obstacle = 1;
  polys[1].pieces = {b};
  try {
    build_transformation(kSquare, polys);
    FAIL("expected a rejection");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("obstacle 0") != std::string::npos);
  }
}

TEST_CASE("random convex obstacles meet the contract", "[transformation][random]") {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int env = 0; env < 4; ++env) {
    // 3-5 random convex polygons in disjoint slots of a 3x3 layout
    std::vector<Ring> obs;
    std::vector<std::vector<Ring>> pcs;
    std::vector<int> slots = {0, 1, 2, 3, 4, 5, 6, 7, 8};
    std::shuffle(slots.begin(), slots.end(), rng);
    const int k = 3 + env % 3;
    for (int s = 0; s < k; ++s) {
      const double cx = 1.7 + 3.3 * (slots[static_cast<std::size_t>(s)] % 3);
      const double cy = 1.7 + 3.3 * (slots[static_cast<std::size_t>(s)] / 3);
      const int nv = 3 + static_cast<int>(U(rng) * 5);
      Ring r;
      for (int v = 0; v < nv; ++v) {
        const double t = 2 * kPi * (v + 0.3 * U(rng)) / nv;
        const double rad = 0.6 + 0.6 * U(rng);
        r.emplace_back(cx + rad * std::cos(t), cy + rad * std::sin(t));
      }
      // convex hull of r (gift wrapping; r is star-shaped around the centre, keep convex ones)
      bool convex = true;
      for (std::size_t i = 0; i < r.size(); ++i) {
        const auto a = r[i], b = r[(i + 1) % r.size()], c = r[(i + 2) % r.size()];
        if ((b - a).x() * (c - b).y() - (b - a).y() * (c - b).x() <= 0) convex = false;
      }
      if (!convex) r = {{cx - 0.5, cy - 0.4}, {cx + 0.6, cy - 0.5}, {cx + 0.3, cy + 0.7}};
      obs.push_back(r);
      pcs.push_back({r});
    }
    INFO("environment " << env);
    const formats::DmapFile m = make_map(kSquare, obs, pcs, 81);
    require_contract(m);
  }
}

TEST_CASE("dmap round trip of a compiled map keeps it evaluable", "[transformation][dmap]") {
  const std::vector<Ring> pieces = {rect(3, 3, 7, 4.5), rect(3, 4.5, 4, 7), rect(6, 4.5, 7, 7)};
  const formats::DmapFile m = make_map(kSquare, {kU}, {pieces}, 33);
  const formats::DmapFile r = formats::parse_dmap(formats::serialize_dmap(m), "mem.dmap");
  const MapEvaluator a(m), b(r);
  for (double x = 0.25; x < 10; x += 0.5) {
    const Point2 p(x, 8.3);
    REQUIRE(a.phi(p, false).has_value());
    CHECK((*a.phi(p, false) - *b.phi(p, false)).norm() == 0.0);
    CHECK((*a.phi_inv(p, true) - *b.phi_inv(p, true)).norm() == 0.0);
  }
  CHECK(!a.phi(Point2(3.5, 5), false).has_value());  // inside the U: outside the domain
  CHECK(!a.phi_inv(Point2(11, 5), false).has_value());
}

/// Contract item `id` of a report.
const CheckMetric& item(const CheckReport& r, const std::string& id) {
  for (const auto& x : r.metrics)
    if (x.id == id) return x;
  FAIL("no item " << id);
  throw;
}

TEST_CASE("check measures item 3 on the runtime's lookup", "[transformation][lookup]") {
  // Issue 32: check read flagged cells exactly, where runtime::Map re-qualifies them and reads
  // the table. Flag every free node: a lookup that kept them all exact would measure 0.
  const std::vector<Ring> pieces = {rect(3, 3, 7, 4.5), rect(3, 4.5, 4, 7), rect(6, 4.5, 7, 7)};
  formats::DmapFile m = make_map(kSquare, {kU}, {pieces}, 65);
  for (auto& f : m.phi.flags)
    if (f & formats::node_flags::kFree) f |= formats::node_flags::kStraddle;
  const MapEvaluator ev(m);
  REQUIRE(ev.lookup() != nullptr);
  CHECK(ev.lookup()->exact_cell_fraction() < 0.5);  // most flagged cells are re-qualified
  // the evaluator's table path is the runtime's, value for value
  const runtime::Map rt(m);
  for (double x = 0.13; x < 10; x += 0.31)
    for (double y = 0.07; y < 10; y += 0.37) {
      const auto a = ev.phi(Point2(x, y), false), b = rt.phi(Point2(x, y));
      REQUIRE(a.has_value() == b.has_value());
      if (a) CHECK((*a - *b).norm() == 0.0);
      const auto ja = ev.jacobian(Point2(x, y), false), jb = rt.jacobian(Point2(x, y));
      REQUIRE(ja.has_value() == jb.has_value());
      if (ja) CHECK((*ja - *jb).norm() == 0.0);
    }
  CheckOptions co;
  co.samples_per_side = 60;
  co.scope = CheckScope::tables;
  const CheckReport r = check_map(m, co);
  const CheckMetric& phi_max = item(r, "3.phi.max");
  CHECK(phi_max.value > 0.0);  // re-qualified cells read the table
  CHECK(phi_max.pass);
  // tables the runtime refuses fail item 3 instead of passing on the exact maps
  formats::DmapFile broken = m;
  broken.phi.jacobian.pop_back();
  const MapEvaluator bad(broken);
  CHECK(bad.lookup() == nullptr);
  CHECK(!bad.table_error().empty());
  CHECK_FALSE(item(check_map(broken, co), "3.phi.max").pass);
}

/// check_map at 60 samples per side: every non-informational metric that `which` selects passes.
template <class Which>
void check_metrics(const formats::DmapFile& m, int quadrature, Which which) {
  CheckOptions co;
  co.samples_per_side = 60;
  co.quadrature_n = quadrature;
  for (const auto& x : check_map(m, co).metrics) {
    INFO(x.id << " " << x.name << ": " << x.value << " " << x.detail);
    if (!x.informational && which(x)) CHECK(x.pass);
  }
}

TEST_CASE("float tables: smaller file, the rounded tables round-trip and still meet the contract",
          "[transformation][dmap][precision]") {
  const std::vector<Ring> pieces = {rect(3, 3, 7, 4.5), rect(3, 4.5, 4, 7), rect(6, 4.5, 7, 7)};
  const formats::DmapFile exact = make_map(kSquare, {kU}, {pieces}, 97);
  formats::DmapFile m = exact;
  m.precision = formats::TablePrecision::float32;
  formats::round_tables_to_precision(m);
  const std::string bytes = formats::serialize_dmap(m);
  const formats::DmapFile r = formats::parse_dmap(bytes, "mem.dmap");
  CHECK(r.precision == formats::TablePrecision::float32);
  CHECK(bytes.size() < 0.75 * formats::serialize_dmap(exact).size());
  // Readers load exactly what the verification saw, up to the double rounding of node + float.
  const double diam = std::hypot(10.0, 10.0);
  double worst_read = 0.0, worst_rounding = 0.0;
  for (std::size_t k = 0; k < m.phi.u.size(); ++k) {
    worst_read = std::max({worst_read, std::abs(r.phi.u[k] - m.phi.u[k]), std::abs(r.phi.v[k] - m.phi.v[k])});
    worst_rounding = std::max({worst_rounding, std::abs(m.phi.u[k] - exact.phi.u[k]), std::abs(m.phi.v[k] - exact.phi.v[k])});
  }
  for (std::size_t k = 0; k < m.phi_inv.x.size(); ++k)
    worst_read = std::max({worst_read, std::abs(r.phi_inv.x[k] - m.phi_inv.x[k]), std::abs(r.phi_inv.y[k] - m.phi_inv.y[k])});
  CHECK(worst_read <= 1e-14 * diam);
  CHECK(worst_rounding > 0.0);             // the option does round
  CHECK(worst_rounding <= 1e-7 * diam);    // a float's rounding of a displacement ≤ diam
  check_metrics(r, 120, [](const CheckMetric& x) { return x.id.rfind("3.", 0) == 0 || x.id == "6.table"; });
}

TEST_CASE("golden scenario1 v1 .dmap loads and still meets the contract", "[transformation][golden]") {
  const std::string path = std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap";
  const formats::DmapFile m = formats::read_dmap(path);
  CHECK(m.version == 1);
  CHECK(m.steps.size() >= 3);
  check_metrics(m, 200, [](const CheckMetric&) { return true; });
}

TEST_CASE("warped grid and cond field for rendering", "[transformation][render]") {
  const std::vector<Ring> pieces = {rect(3, 3, 7, 4.5), rect(3, 4.5, 4, 7), rect(6, 4.5, 7, 7)};
  const formats::DmapFile m = make_map(kSquare, {kU}, {pieces}, 33);
  const MapEvaluator ev(m);
  const WarpedGrid g = warped_grid(ev, 11, 101);
  REQUIRE(g.original.size() == g.image.size());
  CHECK(g.original.size() > 22);  // lines through the U are broken into pieces
  for (std::size_t k = 0; k < g.original.size(); ++k) REQUIRE(g.original[k].size() == g.image[k].size());
  formats::GridSpec gs;
  gs.origin = {0.05, 0.05};
  gs.spacing = {0.5, 0.5};
  gs.size = Size2(20, 20);
  const std::vector<double> c = cond_field(ev, gs);
  REQUIRE(c.size() == 400);
  CHECK(std::isnan(c[gs.index(7, 8)]));  // (3.55, 4.05) lies in the obstacle
  CHECK(c[gs.index(0, 0)] >= 1.0);
}
