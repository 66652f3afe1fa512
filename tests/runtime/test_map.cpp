// runtime::Map on a compiler-free fixture map: table vs exact, domain, edges, batches,
// concurrency, the Jacobian-weighted mass, loading and damage, and a swarm on a real transform.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "diffeomap/geometry.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/runtime/map.hpp"
#include "diffeomap/runtime/swarm.hpp"
#include "map_fixture.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;
using Catch::Detail::Approx;

namespace {
std::vector<Point2> free_points(const Map& m, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::vector<Point2> pts;
  while (static_cast<int>(pts.size()) < n) {
    const Point2 p(u(rng), u(rng));
    if (m.free_space().contains(p)) pts.push_back(p);
  }
  return pts;
}
std::string write_fixture(const std::string& name) {
  const std::string path = diffeomap::test::output_dir().string() + "/" + name;
  formats::write_dmap(path, fixture::square_with_block());
  return path;
}
}  // namespace

TEST_CASE("map: table lookups agree with the exact chain", "[runtime][map_lookup]") {
  const Map m(fixture::square_with_block());
  const auto pts = free_points(m, 5000, 1);
  double worst = 0.0, worst_inv = 0.0;
  int j_off = 0;
  for (const Point2& p : pts) {
    const auto t = m.phi(p);
    const auto e = m.phi_exact(p);
    REQUIRE(t);
    REQUIRE(e);
    worst = std::max(worst, (*t - *e).norm());
    const auto back = m.phi_inv(*e);
    REQUIRE(back);
    worst_inv = std::max(worst_inv, (*back - p).norm());
    if ((*m.jacobian(p) - *m.jacobian_exact(p)).norm() > 0.05 * m.jacobian_exact(p)->norm()) ++j_off;
    REQUIRE((*m.phi_inv_exact(*e) - p).norm() < 1e-9);
  }
  const double diam = std::sqrt(200.0);
  CHECK(worst <= 1e-3 * diam);  // contract 3 of transformation.md
  CHECK(worst_inv <= 1e-3 * diam);
  // Jφ jumps across the kink lines (rays through the corners); the bilinear blend is off only in
  // the grid cells those lines cross.
  CHECK(j_off < static_cast<int>(pts.size()) / 25);
  CHECK(m.exact_cell_fraction() > 0.0);
  CHECK(m.exact_cell_fraction() < 0.5);
}

TEST_CASE("map: domain, grid edges and outside points", "[runtime][map_lookup]") {
  const Map m(fixture::square_with_block());
  CHECK(!m.phi({5.0, 5.0}));        // inside the obstacle
  CHECK(!m.phi({10.5, 5.0}));       // outside Q
  CHECK(!m.phi({std::nan(""), 1.0}));
  CHECK(!m.jacobian({5.0, 5.2}));
  CHECK(!m.phi_inv({-0.1, 3.0}));
  CHECK(!m.phi_inv({5.0, 5.0}));    // the collapse point has no preimage
  // corners and edges of the grid are inside (identity on ∂Q)
  for (const Point2& p : {Point2(10, 10), Point2(0, 0), Point2(10, 3.3), Point2(2.7, 10)}) {
    REQUIRE(m.phi(p));
    CHECK((*m.phi(p) - p).norm() < 1e-9);
    REQUIRE(m.phi_inv(p));
    CHECK((*m.phi_inv(p) - p).norm() < 1e-9);
  }
  CHECK((*m.phi({1, 1}) - Point2(1, 1)).norm() < 1e-12);  // identity outside the cell
  CHECK(m.det_jacobian_inv({1, 1}).value() == Approx(1.0));
}

TEST_CASE("map: batches equal scalar calls, NaN outside", "[runtime][map_lookup]") {
  const Map m(fixture::square_with_block());
  std::vector<Point2> in = free_points(m, 300, 2);
  in.push_back({5, 5});
  std::vector<Point2> out(in.size()), inv(in.size());
  std::vector<Matrix2> jac(in.size());
  m.phi(in, out);
  m.phi_inv(in, inv);
  m.jacobian(in, jac);
  for (std::size_t k = 0; k + 1 < in.size(); ++k) {
    CHECK(out[k] == *m.phi(in[k]));
    CHECK(jac[k] == *m.jacobian(in[k]));
  }
  CHECK(std::isnan(out.back().x()));
  CHECK(std::isnan(jac.back()(1, 1)));
  CHECK(std::isnan(inv.back().x()));
}

TEST_CASE("map: concurrent reads give the sequential results", "[runtime][map_lookup]") {
  const Map m(fixture::square_with_block());
  const std::vector<Point2> in = free_points(m, 20000, 3);
  std::vector<Point2> ref(in.size());
  m.phi(in, ref);
  std::vector<std::vector<Point2>> outs(4, std::vector<Point2>(in.size()));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) threads.emplace_back([&, t] { m.phi(in, outs[t]); });
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) CHECK(outs[t] == ref);
}

TEST_CASE("map: Jacobian-weighted mass over Q equals area(F)", "[runtime][map_lookup][coverage]") {
  const Map m(fixture::square_with_block());
  const CellGrid cells = CellGrid::with_cell_size(m.free_space().box(), 0.1);
  std::vector<std::uint8_t> blocked(cells.cells());
  for (int c = 0; c < cells.cells(); ++c) blocked[c] = m.free_space().contains(cells.center(c)) ? 0 : 1;
  CHECK(m.free_space().area() == Approx(96.0));
  // the compiled table (side 50) and a table built from φ⁻¹ lookups (side 128)
  for (int side : {50, 128}) {
    const ResamplingTable t = m.resampling_table(cells, blocked, side);
    INFO("side " << side);
    CHECK(t.total_weight() == Approx(96.0).epsilon(0.005));
    for (std::size_t k = 0; k < t.source.size(); ++k)
      if (t.source[k] >= 0) REQUIRE(!blocked[t.source[k]]);
  }
}

TEST_CASE("map: load validates the file", "[runtime][map_load]") {
  const std::string path = write_fixture("runtime_fixture.dmap");
  const auto m = Map::load(path);
  CHECK(m->fingerprint().rfind("dmap:crc32=", 0) == 0);
  CHECK(Map::load(path)->fingerprint() == m->fingerprint());
  CHECK(m->phi({1, 1}).has_value());
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto write = [&](const std::string& name, const std::string& content) {
    const std::string p = diffeomap::test::output_dir().string() + "/" + name;
    std::ofstream(p, std::ios::binary) << content;
    return p;
  };
  SECTION("bit flip") {
    std::string bad = bytes;
    bad[bad.size() / 3] ^= 0x01;
    CHECK_THROWS_AS(Map::load(write("runtime_flip.dmap", bad)), Error);
  }
  SECTION("truncated") {
    CHECK_THROWS_AS(Map::load(write("runtime_trunc.dmap", bytes.substr(0, bytes.size() / 2))), Error);
  }
  SECTION("not a map") {
    CHECK_THROWS_AS(Map::load(write("runtime_text.dmap", "hello")), Error);
  }
  SECTION("missing") {
    CHECK_THROWS_WITH(Map::load(path + ".missing"), Catch::Contains("cannot open"));
  }
  SECTION("inconsistent tables") {
    formats::DmapFile f = fixture::square_with_block();
    f.phi.u.pop_back();
    CHECK_THROWS_WITH(Map(f, "x.dmap"), Catch::Contains("x.dmap: phi table"));
  }
}

TEST_CASE("map: a swarm on the real transform never enters the obstacle", "[runtime][map_lookup][swarm]") {
  auto m = std::make_shared<Map>(fixture::square_with_block());
  SwarmParams p;
  p.target_means = {{5, 6.5}, {3.5, 5}, {8, 8}};
  p.seed = 5;
  p.quadrature = GENERATE(Quadrature::pushforward, Quadrature::pullback);
  std::vector<UavState> u(5);
  const Point2 start[5] = {{1, 1}, {9, 1}, {1, 9}, {9, 9}, {5, 2}};
  for (int i = 0; i < 5; ++i) u[i].position = start[i];
  Swarm swarm(m, p, u);
  // Both tables weigh area(F) = 100 − 4: the push-forward one exactly (9600 free cells of 0.01).
  if (p.quadrature == Quadrature::pushforward)
    CHECK(swarm.pushforward_table().total_weight() == Approx(96.0).epsilon(1e-12));
  else
    CHECK(swarm.resampling_table().total_weight() == Approx(96.0).epsilon(0.005));
  const Ring block = fixture::square(4, 4, 6, 6);
  for (int k = 0; k < 300; ++k) {
    const StepReport r = swarm.step(swarm.cell_centre_sensor(p.target_means));
    for (const Segment2& s : r.moves) {
      REQUIRE(m->free_space().segment_clearance(s.a, s.b) > 0.0);
      REQUIRE(!point_in_ring(s.b, block));
    }
  }
}
