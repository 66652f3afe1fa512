// Transformed Voronoi cells: gather mass and centroid (eq. 29).
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <random>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/coverage.hpp"
#include "diffeomap/runtime/map.hpp"
#include "map_fixture.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;
using Catch::Detail::Approx;

namespace {
// A uniform density on a 200 × 200 probability grid of [0,10]², table of 200 × 200 nodes.
struct Uniform {
  IdentityTransform id = IdentityTransform::square(10.0);
  CellGrid cells = CellGrid::over(Box2{{0, 0}, {10, 10}}, 200, 200);
  ResamplingTable table = id.resampling_table(cells, {}, 200);
  std::vector<float> gamma = std::vector<float>(static_cast<std::size_t>(cells.cells()), 1.0f);
};
}  // namespace

TEST_CASE("identity map: Jacobian-weighted mass equals the area", "[runtime][coverage]") {
  Uniform u;
  CHECK(u.table.total_weight() == Approx(100.0).epsilon(1e-12));
  const Ring all = voronoi_cell(u.id.image_box(), {5, 5}, std::vector<Point2>{});
  const CellMoments m = gather_moments(u.table, all, u.gamma.data());
  CHECK(m.mass == Approx(100.0).epsilon(1e-12));
  CHECK(m.centroid.x() == Approx(5.0).epsilon(1e-12));
  CHECK(m.nodes == 40000);
}

TEST_CASE("identity map, uniform density: centroid = geometric Voronoi centroid",
          "[runtime][coverage]") {
  Uniform u;
  SECTION("two generators: the halves of the square") {
    const std::vector<Point2> g{{2.0, 5.0}, {8.0, 5.0}};
    const CellMoments a = gather_moments(u.table, voronoi_cell(u.id.image_box(), g[0], std::vector<Point2>{g[1]}), u.gamma.data());
    const CellMoments b = gather_moments(u.table, voronoi_cell(u.id.image_box(), g[1], std::vector<Point2>{g[0]}), u.gamma.data());
    CHECK(a.mass == Approx(50.0).epsilon(1e-12));
    CHECK(a.centroid.x() == Approx(2.5).epsilon(1e-12));
    CHECK(a.centroid.y() == Approx(5.0).epsilon(1e-12));
    CHECK(b.centroid.x() == Approx(7.5).epsilon(1e-12));
    CHECK(a.nodes + b.nodes == 40000);  // the cells partition the grid
  }
  SECTION("random generators vs brute-force nearest-generator quadrature") {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> U(0.5, 9.5);
    std::vector<Point2> g(6);
    for (Point2& p : g) p = {U(rng), U(rng)};
    // Independent reference: a 1000 × 1000 sample, each point to its nearest generator.
    std::vector<double> m(6, 0.0), sx(6, 0.0), sy(6, 0.0);
    for (int j = 0; j < 1000; ++j)
      for (int i = 0; i < 1000; ++i) {
        const Point2 x((i + 0.5) * 0.01, (j + 0.5) * 0.01);
        int best = 0;
        for (int k = 1; k < 6; ++k)
          if ((x - g[k]).squaredNorm() < (x - g[best]).squaredNorm()) best = k;
        m[best] += 1e-4;
        sx[best] += 1e-4 * x.x();
        sy[best] += 1e-4 * x.y();
      }
    long total_nodes = 0;
    for (int k = 0; k < 6; ++k) {
      std::vector<Point2> others;
      for (int l = 0; l < 6; ++l)
        if (l != k) others.push_back(g[l]);
      const Ring cell = voronoi_cell(u.id.image_box(), g[k], others);
      const CellMoments c = gather_moments(u.table, cell, u.gamma.data());
      total_nodes += c.nodes;
      const Point2 geo = polygon_centroid(cell);
      INFO("generator " << k);
      CHECK(c.mass == Approx(m[k]).epsilon(0.01));
      CHECK((c.centroid - Point2(sx[k] / m[k], sy[k] / m[k])).norm() < 0.02);
      CHECK((c.centroid - geo).norm() < 0.02);  // grid step 0.05
    }
    CHECK(std::abs(total_nodes - 40000) <= 40);  // partition up to nodes on the bisectors
  }
}

TEST_CASE("centroid follows the density", "[runtime][coverage]") {
  Uniform u;
  // All mass in the single probability cell containing (7.0, 3.0).
  std::fill(u.gamma.begin(), u.gamma.end(), 0.0f);
  u.gamma[*u.cells.cell_of({7.0, 3.0})] = 1.0f;
  const CellMoments c = gather_moments(u.table, voronoi_cell(u.id.image_box(), {5, 5}, std::vector<Point2>{}), u.gamma.data());
  CHECK(c.mass == Approx(0.05 * 0.05));
  CHECK(c.centroid.x() == Approx(7.025));
  CHECK(c.centroid.y() == Approx(3.025));
}

TEST_CASE("clip and degenerate Voronoi inputs", "[runtime][coverage]") {
  const Box2 box{{0, 0}, {1, 1}};
  // Coincident generators are ignored (no empty cell from a zero half-plane).
  const Ring c = voronoi_cell(box, {0.5, 0.5}, std::vector<Point2>{{0.5, 0.5}});
  CHECK(c.size() == 4);
  const Ring half = clip_halfplane(c, {1, 0}, 0.25);
  CHECK(polygon_centroid(half).x() == Approx(0.125));
  CHECK(clip_halfplane(c, {1, 0}, -1.0).empty());
}

// ---- Push-forward quadrature (PushforwardTable) ----

namespace {
// Structural properties every push-forward table must have, whatever the map: `first` is a CSR
// offset array over the nodes, every entry lies in its node's box and is a distinct cell, and
// the weight is (entries) × ΔA_P.
void check_table_structure(const PushforwardTable& t, const CellGrid& cells) {
  REQUIRE(t.first.size() == static_cast<std::size_t>(t.nodes.cells()) + 1);
  REQUIRE(t.first.front() == 0);
  REQUIRE(t.first.back() == static_cast<std::int32_t>(t.cell.size()));
  REQUIRE(t.image.size() == t.cell.size());
  CHECK(t.cell_area == cells.cell_area());
  for (std::size_t n = 0; n + 1 < t.first.size(); ++n) REQUIRE(t.first[n] <= t.first[n + 1]);
  const CellGrid& g = t.nodes;
  const double tol = 1e-12 * (g.dx + g.dy);
  for (int n = 0; n < g.cells(); ++n) {
    const double x0 = g.origin.x() + g.col(n) * g.dx, y0 = g.origin.y() + g.row(n) * g.dy;
    for (std::int32_t e = t.first[n]; e < t.first[n + 1]; ++e) {
      const Point2& w = t.image[e];
      INFO("node " << n << ", entry " << e << " at (" << w.x() << ", " << w.y() << ")");
      REQUIRE(w.x() >= x0 - tol);
      REQUIRE(w.x() <= x0 + g.dx + tol);
      REQUIRE(w.y() >= y0 - tol);
      REQUIRE(w.y() <= y0 + g.dy + tol);
      REQUIRE(g.cell_of(w) == n);  // the bucket is the node that contains the image
      if (e > t.first[n]) REQUIRE(t.cell[e - 1] < t.cell[e]);  // increasing cell order in a node
    }
  }
  CHECK(t.total_weight() == Approx(static_cast<double>(t.cell.size()) * cells.cell_area()).epsilon(1e-15));
}
// How often each probability-map cell occurs in the table.
std::vector<int> occurrences(const PushforwardTable& t, const CellGrid& cells) {
  std::vector<int> count(static_cast<std::size_t>(cells.cells()), 0);
  for (std::int32_t c : t.cell) {
    REQUIRE(c >= 0);
    REQUIRE(c < cells.cells());
    ++count[c];
  }
  return count;
}
}  // namespace

/// pushforward_table on the identity: each unblocked cell is exactly one entry at its own centre,
/// a blocked cell (mask) or a centre where φ is undefined (obstacle) none; CSR offsets monotone
/// and closed by cell.size(); every image inside its node's box; Σ weight = free cells × ΔA_P.
TEST_CASE("push-forward table: every unblocked cell once, in its node", "[runtime][coverage]") {
  const int side = GENERATE(1, 37, 50, 80);  // coarser, unaligned, equal and finer than the cells
  INFO("side " << side);
  SECTION("blocked mask on the square") {
    const IdentityTransform id = IdentityTransform::square(10.0);
    const CellGrid cells = CellGrid::over(Box2{{0, 0}, {10, 10}}, 50, 50);
    // A 10 × 7 block of cells and a lone cell in a corner.
    std::vector<std::uint8_t> blocked(static_cast<std::size_t>(cells.cells()), 0);
    int n_blocked = 0;
    for (int j = 15; j < 22; ++j)
      for (int i = 10; i < 20; ++i) blocked[cells.index(i, j)] = 1, ++n_blocked;
    blocked[cells.index(49, 0)] = 1, ++n_blocked;
    const PushforwardTable t = pushforward_table(id, cells, blocked, side);
    check_table_structure(t, cells);
    const std::vector<int> count = occurrences(t, cells);
    for (int c = 0; c < cells.cells(); ++c) {
      INFO("cell " << c);
      REQUIRE(count[c] == (blocked[c] ? 0 : 1));
    }
    CHECK(static_cast<int>(t.cell.size()) == cells.cells() - n_blocked);
    CHECK(t.total_weight() == Approx((cells.cells() - n_blocked) * 0.04).epsilon(1e-12));
    for (std::size_t e = 0; e < t.cell.size(); ++e) REQUIRE(t.image[e] == cells.center(t.cell[e]));
  }
  SECTION("no mask: centres where φ is undefined are skipped") {
    const Ring hole{{3, 3}, {6, 3}, {6, 5}, {3, 5}};
    const IdentityTransform id(Ring{{0, 0}, {10, 0}, {10, 10}, {0, 10}}, {hole});
    const CellGrid cells = CellGrid::over(Box2{{0, 0}, {10, 10}}, 50, 50);
    const PushforwardTable t = pushforward_table(id, cells, {}, side);
    check_table_structure(t, cells);
    const std::vector<int> count = occurrences(t, cells);
    int inside = 0;
    for (int c = 0; c < cells.cells(); ++c) {
      const bool in_hole = point_in_ring(cells.center(c), hole);
      inside += in_hole;
      INFO("cell " << c);
      REQUIRE(count[c] == (in_hole ? 0 : 1));
    }
    CHECK(inside == 15 * 10);
  }
}

/// pushforward_table on the compiled fixture map (the square with the block [4,6]² collapsed to
/// its centre): the images are φ of the cell centres, every free cell is present once (so the
/// weight is area(F) = 96 exactly), and the blocked mask changes nothing (φ is undefined there).
TEST_CASE("push-forward table on a real map: images are φ(centre), no free cell missing",
          "[runtime][coverage][map_lookup]") {
  const auto map = std::make_shared<Map>(fixture::square_with_block());
  const CellGrid cells = CellGrid::with_cell_size(map->free_space().box(), 0.1);
  REQUIRE(cells.cells() == 10000);
  std::vector<std::uint8_t> blocked(static_cast<std::size_t>(cells.cells()), 0);
  for (int c = 0; c < cells.cells(); ++c) blocked[c] = map->free_space().contains(cells.center(c)) ? 0 : 1;
  const PushforwardTable t = pushforward_table(*map, cells, blocked, 100);
  check_table_structure(t, cells);
  const std::vector<int> count = occurrences(t, cells);
  int free_cells = 0;
  for (int c = 0; c < cells.cells(); ++c) {
    free_cells += !blocked[c];
    INFO("cell " << c);
    REQUIRE(count[c] == (blocked[c] ? 0 : 1));
  }
  CHECK(free_cells == 9600);
  CHECK(t.total_weight() == Approx(96.0).epsilon(1e-12));
  for (std::size_t e = 0; e < t.cell.size(); ++e) {
    const auto q = map->phi(cells.center(t.cell[e]));
    REQUIRE(q);
    REQUIRE(t.image[e] == *q);
  }
  // The collapse squeezes the ring around the block towards (5, 5): some nodes near it hold
  // several cells (the pull-back table sees one sample there), others none.
  int crowded = 0;
  for (std::size_t n = 0; n + 1 < t.first.size(); ++n) crowded += t.first[n + 1] - t.first[n] > 1;
  CHECK(crowded > 0);
  // Without the mask the same table: φ is undefined at every blocked centre.
  const PushforwardTable u = pushforward_table(*map, cells, {}, 100);
  CHECK(u.first == t.first);
  CHECK(u.cell == t.cell);
}

namespace {
// gather_moments over a push-forward table against a brute force over its entries: a Voronoi
// partition of Q̂ (random generators) sums to the whole mass Σ γ_c·ΔA_P, every cell's mass and
// peak are those of the entries of the nodes whose centre lies in it (its centroid their γ-weighted
// mean image to within half a node), and the box has it all.
void check_partition(const PushforwardTable& t, const Box2& qbox, const std::vector<float>& gamma,
                     std::uint64_t seed, int sets) {
  double total = 0.0;
  for (std::int32_t c : t.cell) total += gamma[c];
  total *= t.cell_area;
  REQUIRE(total > 0.0);
  const Ring box = voronoi_cell(qbox, Point2(0.5 * (qbox.min + qbox.max)), std::vector<Point2>{});
  const CellMoments all = gather_moments(t, box, gamma.data());
  CHECK(all.mass == Approx(total).epsilon(1e-12));
  CHECK(all.nodes == t.nodes.cells());

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(qbox.min.x(), qbox.max.x()), uy(qbox.min.y(), qbox.max.y());
  for (int s = 0; s < sets; ++s) {
    const int k = 2 + s * 3;
    std::vector<Point2> g(static_cast<std::size_t>(k));
    for (Point2& p : g) p = {ux(rng), uy(rng)};
    double sum = 0.0;
    long nodes = 0;
    for (int a = 0; a < k; ++a) {
      std::vector<Point2> others;
      for (int b = 0; b < k; ++b)
        if (b != a) others.push_back(g[b]);
      const Ring cell = voronoi_cell(qbox, g[a], others);
      const CellMoments m = gather_moments(t, cell, gamma.data());
      sum += m.mass;
      nodes += m.nodes;
      // Brute force: the entries of the nodes whose centre is in the cell.
      double mass = 0.0, sx = 0.0, sy = 0.0;
      float best = 0.0f;
      long best_e = -1;
      for (int n = 0; n < t.nodes.cells(); ++n) {
        if (!point_in_ring(t.nodes.center(n), cell)) continue;
        for (std::int32_t e = t.first[n]; e < t.first[n + 1]; ++e) {
          const float d = gamma[t.cell[e]];
          mass += d;
          sx += d * t.image[e].x();
          sy += d * t.image[e].y();
          if (d > best) best = d, best_e = e;
        }
      }
      INFO("set " << s << " (" << k << " generators), cell " << a);
      CHECK(m.mass == Approx(mass * t.cell_area).epsilon(1e-9));
      if (mass > 0.0) {
        // The γ-weighted mean of the images, to within half a node (every image lies in its
        // node's box, so weighing an entry at its image or at its node's centre both qualify).
        CHECK(std::abs(m.centroid.x() - sx / mass) <= 0.5 * t.nodes.dx * (1.0 + 1e-9));
        CHECK(std::abs(m.centroid.y() - sy / mass) <= 0.5 * t.nodes.dy * (1.0 + 1e-9));
      }
      // The peak: the entry with the largest γ, and its cell.
      REQUIRE(m.peak_node == best_e);
      if (best_e >= 0) {
        CHECK(m.peak_density == best);
        CHECK(m.peak_cell == t.cell[best_e]);
        CHECK(m.peak == t.image[best_e]);
        CHECK(gamma[m.peak_cell] == m.peak_density);
      } else {
        CHECK(m.peak_cell == -1);
      }
    }
    INFO("set " << s << " (" << k << " generators)");
    CHECK(sum == Approx(total).epsilon(1e-9));  // the cells partition the entries
    CHECK(nodes == t.nodes.cells());
  }
}
std::vector<float> random_density(int cells, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> g(static_cast<std::size_t>(cells));
  for (float& v : g) v = u(rng);
  return g;
}
}  // namespace

/// gather_moments over the push-forward table: the masses of random Voronoi partitions (five
/// generator sets, fixed seed) add up to Σ γ_c·ΔA_P over all entries, as does the whole box; each
/// cell's mass and peak (peak_node = entry, peak_cell = its cell) match a brute force over the
/// entries, its centroid to half a node; on the identity with a blocked mask and on the compiled
/// fixture map.
TEST_CASE("push-forward gather: a Voronoi partition shares out the whole mass",
          "[runtime][coverage]") {
  SECTION("identity, blocked cells") {
    const IdentityTransform id = IdentityTransform::square(10.0);
    const CellGrid cells = CellGrid::over(Box2{{0, 0}, {10, 10}}, 80, 80);
    std::vector<std::uint8_t> blocked(static_cast<std::size_t>(cells.cells()), 0);
    for (int j = 20; j < 50; ++j)
      for (int i = 30; i < 45; ++i) blocked[cells.index(i, j)] = 1;
    const PushforwardTable t = pushforward_table(id, cells, blocked, 57);
    std::vector<float> gamma = random_density(cells.cells(), 3);
    check_partition(t, id.image_box(), gamma, 11, 5);
  }
  SECTION("compiled fixture map") {
    const auto map = std::make_shared<Map>(fixture::square_with_block());
    const CellGrid cells = CellGrid::with_cell_size(map->free_space().box(), 0.1);
    std::vector<std::uint8_t> blocked(static_cast<std::size_t>(cells.cells()), 0);
    for (int c = 0; c < cells.cells(); ++c) blocked[c] = map->free_space().contains(cells.center(c)) ? 0 : 1;
    const PushforwardTable t = pushforward_table(*map, cells, blocked, 100);
    std::vector<float> gamma = random_density(cells.cells(), 4);
    check_partition(t, map->image_box(), gamma, 12, 5);
  }
}

/// On the identity with a uniform density the push-forward gather agrees with the pull-back one
/// and with the geometric centroid of the Voronoi cell to within one probability cell (0.05 km),
/// with masses within a band of one node around the perimeter; the pull-back peak_cell is the
/// source of its peak node.
TEST_CASE("push-forward gather vs pull-back and geometry on the identity", "[runtime][coverage]") {
  Uniform u;
  const PushforwardTable push = pushforward_table(u.id, u.cells, {}, 130);  // node 0.077 km
  CHECK(push.total_weight() == Approx(100.0).epsilon(1e-12));
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> U(0.5, 9.5);
  for (int set = 0; set < 3; ++set) {
    std::vector<Point2> g(static_cast<std::size_t>(3 + 2 * set));
    for (Point2& p : g) p = {U(rng), U(rng)};
    for (std::size_t k = 0; k < g.size(); ++k) {
      std::vector<Point2> others;
      for (std::size_t l = 0; l < g.size(); ++l)
        if (l != k) others.push_back(g[l]);
      const Ring cell = voronoi_cell(u.id.image_box(), g[k], others);
      const CellMoments a = gather_moments(push, cell, u.gamma.data());
      const CellMoments b = gather_moments(u.table, cell, u.gamma.data());
      const Point2 geo = polygon_centroid(cell);
      double area = 0.0, perimeter = 0.0;
      for (std::size_t v = 0; v < cell.size(); ++v) {
        const Point2& p = cell[v];
        const Point2& q = cell[(v + 1) % cell.size()];
        area += p.x() * q.y() - q.x() * p.y();
        perimeter += (q - p).norm();
      }
      area *= 0.5;
      INFO("set " << set << ", generator " << k);
      REQUIRE(a.mass > 0.0);
      CHECK((a.centroid - b.centroid).norm() < 0.05);
      CHECK((a.centroid - geo).norm() < 0.05);
      CHECK(std::abs(a.mass - area) < perimeter * push.nodes.dx);
      CHECK(std::abs(a.mass - b.mass) < perimeter * push.nodes.dx);
      // Uniform γ: the peak is the first entry visited, a cell whose node is in the polygon.
      REQUIRE(a.peak_node >= 0);
      CHECK(a.peak_cell == push.cell[static_cast<std::size_t>(a.peak_node)]);
      CHECK(point_in_ring(push.nodes.center(*push.nodes.cell_of(a.peak)), cell));
      REQUIRE(b.peak_node >= 0);
      CHECK(b.peak_cell == u.table.source[static_cast<std::size_t>(b.peak_node)]);
    }
  }
}
