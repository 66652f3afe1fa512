// flag_missing_cells: where a verification found a table missing, its cells are pinned to exact
// evaluation and the runtime's lookup there is the exact map.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/runtime/map.hpp"

using namespace diffeomap;
namespace nf = formats::node_flags;

namespace {
/// True when every node within `margin` of cell (i, j) is free and none is flagged: a cell the
/// runtime reads from the table, away from the domain's edges.
bool clear_block(const formats::GridSpec& g, const std::vector<std::uint8_t>& flags, int i, int j, int margin) {
  if (i < margin || j < margin || i + margin + 1 >= g.size.x() || j + margin + 1 >= g.size.y()) return false;
  for (int dj = -margin; dj <= margin + 1; ++dj)
    for (int di = -margin; di <= margin + 1; ++di) {
      const std::uint8_t f = flags[g.index(i + di, j + dj)];
      if (!(f & nf::kFree) || (f & nf::kStraddle)) return false;
    }
  return true;
}

/// The first φ-table cell with a clear block of `margin` around it.
std::pair<int, int> trusted_cell(const formats::PhiTable& t, int margin) {
  for (int j = 0; j < t.grid.size.y(); ++j)
    for (int i = 0; i < t.grid.size.x(); ++i)
      if (clear_block(t.grid, t.flags, i, j, margin)) return {i, j};
  return {-1, -1};
}

/// Scenario 1's golden map tabulated at grid 129: most cells there are read from the table.
formats::DmapFile fine_map() {
  formats::DmapFile map = formats::read_dmap(std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap");
  mapcompiler::TabulateOptions o;
  o.grid_n = 129;
  mapcompiler::tabulate(map, o);
  return map;
}

/// The point at fractions (fx, fy) of grid cell (i, j).
Point2 in_cell(const formats::GridSpec& g, int i, int j, double fx, double fy) {
  return g.node(i, j) + Vector2(fx * g.spacing.x(), fy * g.spacing.y());
}
}  // namespace

TEST_CASE("flag_missing_cells pins the cells around a damaged node, and only those", "[tabulate]") {
  formats::DmapFile map = fine_map();
  const formats::GridSpec g = map.phi.grid;
  REQUIRE(g.nodes() > 0);
  const auto [i, j] = trusted_cell(map.phi, 2);
  REQUIRE(i >= 0);
  const double diam = bounding_box(map.hull).extent().norm();
  // Node (i + 1, j + 1) moved by 1e-3·diam: the four cells around it miss the exact φ by up to
  // that much, 20 times the runtime's re-qualification tolerance.
  map.phi.u[g.index(i + 1, j + 1)] += 1e-3 * diam;
  const Point2 near_node = in_cell(g, i, j, 0.9, 0.9);
  {
    const runtime::Map damaged(map);
    REQUIRE((*damaged.phi(near_node) - *damaged.phi_exact(near_node)).norm() > 1e-4 * diam);
  }

  const int pinned = mapcompiler::flag_missing_cells(map, {in_cell(g, i, j, 0.5, 0.5)}, false);
  CHECK(pinned >= 4);
  int pinned_cells = 0;
  for (int b = 0; b + 1 < g.size.y(); ++b)
    for (int a = 0; a + 1 < g.size.x(); ++a) {
      if (!(map.phi.flags[g.index(a, b)] & nf::kPinned)) continue;
      ++pinned_cells;
      CHECK((map.phi.flags[g.index(a, b)] & nf::kStraddle));
      // The spread stops where the table meets the tolerance again: next to the damage.
      CHECK(std::abs(a - i) <= 2);
      CHECK(std::abs(b - j) <= 2);
    }
  CHECK(pinned_cells == pinned);
  for (int dj = 0; dj <= 1; ++dj)
    for (int di = 0; di <= 1; ++di) CHECK((map.phi.flags[g.index(i + di, j + dj)] & nf::kPinned));

  // The runtime keeps pinned cells exact: no re-qualification, no refined patch.
  const runtime::Map repaired(map);
  for (const double f : {0.1, 0.5, 0.9}) {
    for (int dj = 0; dj <= 1; ++dj)
      for (int di = 0; di <= 1; ++di) {
        const Point2 p = in_cell(g, i + di, j + dj, f, 1.0 - f);
        CHECK((*repaired.phi(p) - *repaired.phi_exact(p)).norm() <= 1e-12 * diam);
      }
  }
  // Pinning twice pins nothing new.
  CHECK(mapcompiler::flag_missing_cells(map, {in_cell(g, i, j, 0.5, 0.5)}, false) == 0);
}

TEST_CASE("flag_missing_cells on the inverse table pins the cell of phi(p)", "[tabulate]") {
  formats::DmapFile map = fine_map();
  const runtime::Map before(map);
  const formats::GridSpec& g = map.phi_inv.grid;
  REQUIRE(g.nodes() > 0);
  // A cell read from the table whose bilinear value is close to, but not exactly, φ⁻¹: once a
  // kStraddle cell alone, the runtime would re-qualify it.
  const double diam = bounding_box(map.hull).extent().norm();
  int a = -1, b = -1;
  for (int jj = 0; a < 0 && jj + 1 < g.size.y(); ++jj)
    for (int ii = 0; a < 0 && ii + 1 < g.size.x(); ++ii) {
      if (!clear_block(g, map.phi_inv.flags, ii, jj, 2)) continue;
      const Point2 y = in_cell(g, ii, jj, 0.5, 0.5);
      const auto t = before.phi_inv(y), e = before.phi_inv_exact(y);
      if (!t || !e) continue;
      const double err = (*t - *e).norm();
      if (err > 1e-10 * diam && err < 1e-6 * diam) a = ii, b = jj;
    }
  REQUIRE(a >= 0);
  const Point2 p = *before.phi_inv_exact(in_cell(g, a, b, 0.5, 0.5));
  REQUIRE(mapcompiler::flag_missing_cells(map, {p}, true) >= 1);
  CHECK((map.phi_inv.flags[g.index(a, b)] & nf::kPinned));
  CHECK((map.phi_inv.flags[g.index(a, b)] & nf::kStraddle));
  // The table met the tolerance there, so a kStraddle cell alone would be re-qualified at load;
  // a pinned one stays exact.
  const runtime::Map after(map);
  for (const double f : {0.2, 0.5, 0.8}) {
    const Point2 y = in_cell(g, a, b, f, 1.0 - f);
    REQUIRE(after.phi_inv(y).has_value());
    CHECK((*after.phi_inv(y) - *after.phi_inv_exact(y)).norm() <= 1e-12 * diam);
  }
}
