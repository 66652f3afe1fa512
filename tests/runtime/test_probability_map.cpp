// Probability-map update rules against hand-computed cases, declarations, eq. 7 and eq. 8.
#include <catch2/catch.hpp>
#include <cmath>

#include "diffeomap/runtime/probability_map.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;
using Catch::Detail::Approx;

namespace {
// Three 1 km cells in a row with priors 0.4, 0.2, 0.5.
SearchGrid three_cells() {
  SearchGrid g;
  g.grid = CellGrid::over(Box2{{0, 0}, {3, 1}}, 3, 1);
  g.blocked = {0, 0, 0};
  g.prior = {0.4, 0.2, 0.5};
  return g;
}
SensorParams sensor() {
  SensorParams s;
  s.false_alarm = 0.1;
  s.p_max = 0.9;
  return s;
}
}  // namespace

TEST_CASE("cell rule: Bayes on odds, hand-computed", "[runtime][map]") {
  const SearchGrid g = three_cells();
  MapParams mp;
  mp.rule = UpdateRule::cell;
  mp.confirm_looks = 0;
  ProbabilityMap m(g, mp);
  const std::vector<FovCell> cells{{0, 0.8}, {1, 0.5}};
  const std::vector<std::uint8_t> z{1, 0};
  const UpdateResult r = m.update(cells, z, sensor());
  // detection: 0.8·0.4 / (0.8·0.4 + 0.1·0.6) = 0.32 / 0.38
  CHECK(m.tp()[0] == Approx(0.32 / 0.38).epsilon(1e-12));
  // miss: 0.5·0.2 / (0.5·0.2 + 0.9·0.8) = 0.1 / 0.82
  CHECK(m.tp()[1] == Approx(0.1 / 0.82).epsilon(1e-12));
  CHECK(m.tp()[2] == 0.5);  // not in view: untouched
  CHECK(r.declared.empty());
  CHECK(r.change == Approx((0.32 / 0.38 - 0.4) + (0.2 - 0.1 / 0.82)).epsilon(1e-12));
  CHECK((m.flags()[0] & cell_flags::kObserved));
  CHECK(!(m.flags()[2] & cell_flags::kObserved));
  CHECK(m.touched().size() == 2);
  // second detection: odds 0.32/0.06 · 8 = 42.67 -> 0.9771 > P_max -> declared (paper rule)
  const std::vector<FovCell> c0{{0, 0.8}};
  const std::vector<std::uint8_t> one{1};
  const UpdateResult r2 = m.update(c0, one, sensor());
  REQUIRE(r2.declared.size() == 1);
  CHECK(r2.declared[0] == 0);
  CHECK(m.tp()[0] == 0.0);  // found target removed
  CHECK((m.flags()[0] & cell_flags::kFound));
  CHECK((m.flags()[0] & cell_flags::kCleared));
  CHECK(m.density()[0] == 0.0f);
  // a cleared cell takes no further update
  m.update(c0, one, sensor());
  CHECK(m.tp()[0] == 0.0);
}

TEST_CASE("cell rule: confirmation looks filter a false alarm", "[runtime][map]") {
  const SearchGrid g = three_cells();
  MapParams mp;
  mp.confirm_looks = 1;
  ProbabilityMap m(g, mp);
  const std::vector<FovCell> c0{{0, 0.85}};
  const std::vector<std::uint8_t> one{1}, zero{0};
  m.update(c0, one, sensor());
  const UpdateResult r = m.update(c0, one, sensor());  // crosses P_max
  const double t2 = m.tp()[0];
  CHECK(t2 > 0.9);
  CHECK(r.declared.empty());  // needs one more positive look
  // a negative look: 0.15·t / (0.15·t + 0.9·(1 − t)) < 0.9 -> no longer a candidate
  m.update(c0, zero, sensor());
  CHECK(m.tp()[0] == Approx(0.15 * t2 / (0.15 * t2 + 0.9 * (1 - t2))).epsilon(1e-12));
  CHECK(m.tp()[0] < 0.9);
  CHECK(m.confirmations()[0] == 0);
  // two positives again: crossing, then the confirming look declares
  m.update(c0, one, sensor());
  CHECK(m.tp()[0] > 0.9);
  const UpdateResult r3 = m.update(c0, one, sensor());
  REQUIRE(r3.declared.size() == 1);
  CHECK((m.flags()[0] & cell_flags::kFound));
}

TEST_CASE("fov rule: single-target posterior of eq. 18, hand-computed", "[runtime][map]") {
  const SearchGrid g = three_cells();
  MapParams mp;
  mp.rule = UpdateRule::fov;
  mp.confirm_looks = 0;
  SECTION("prior is normalised") {
    ProbabilityMap m(g, mp);
    CHECK(m.tp()[0] == Approx(0.4 / 1.1));
    CHECK(m.tp()[1] == Approx(0.2 / 1.1));
    CHECK(m.tp()[2] == Approx(0.5 / 1.1));
  }
  SECTION("s = 1") {
    ProbabilityMap m(g, mp);
    // M = 2, p̄a = 0.9: P(s=1 | c=0) = 1 − 0.2·0.9 = 0.82, P(s=1 | c=1) = 1 − 0.5·0.9 = 0.55,
    // P(s=1 | outside) = 1 − 0.81 = 0.19; posterior ∝ likelihood · prior.
    const std::vector<FovCell> cells{{0, 0.8}, {1, 0.5}};
    const std::vector<std::uint8_t> z{1, 0};
    m.update(cells, z, sensor());
    const double zsum = 0.82 * 0.4 + 0.55 * 0.2 + 0.19 * 0.5;  // 0.533
    CHECK(m.tp()[0] == Approx(0.328 / zsum).epsilon(1e-12));
    CHECK(m.tp()[1] == Approx(0.11 / zsum).epsilon(1e-12));
    CHECK(m.tp()[2] == Approx(0.095 / zsum).epsilon(1e-12));
    CHECK(m.tp()[0] + m.tp()[1] + m.tp()[2] == Approx(1.0).epsilon(1e-14));
  }
  SECTION("s = 0") {
    ProbabilityMap m(g, mp);
    // P(s=0 | c=0) = 0.2·0.9, P(s=0 | c=1) = 0.5·0.9, P(s=0 | outside) = 0.9² (eq. 12 corrected)
    const std::vector<FovCell> cells{{0, 0.8}, {1, 0.5}};
    const std::vector<std::uint8_t> z{0, 0};
    m.update(cells, z, sensor());
    const double zsum = 0.18 * 0.4 + 0.45 * 0.2 + 0.81 * 0.5;  // 0.567
    CHECK(m.tp()[0] == Approx(0.072 / zsum).epsilon(1e-12));
    CHECK(m.tp()[1] == Approx(0.09 / zsum).epsilon(1e-12));
    CHECK(m.tp()[2] == Approx(0.405 / zsum).epsilon(1e-12));
  }
  SECTION("declaration removes the target and renormalises") {
    ProbabilityMap m(g, mp);
    const std::vector<FovCell> cells{{0, 0.9}};
    const std::vector<std::uint8_t> one{1};
    std::vector<std::int32_t> declared;
    for (int k = 0; k < 40 && declared.empty(); ++k) declared = m.update(cells, one, sensor()).declared;
    REQUIRE(declared.size() == 1);
    CHECK(m.tp()[0] == 0.0);
    CHECK(m.tp()[1] + m.tp()[2] == Approx(1.0).epsilon(1e-12));
  }
}

TEST_CASE("eq. 7: the three cases of the uncertainty", "[runtime][map]") {
  CHECK(uncertainty(0.5, true) == Approx(0.5 * std::log(2.0)));
  CHECK(uncertainty(0.5, false) == Approx(0.5 * std::log(2.0)));
  CHECK(uncertainty(1.0, true) == 0.0);
  CHECK(uncertainty(0.0, true) == 0.0);    // TP = 0, observed
  CHECK(uncertainty(0.0, false) == 0.5);   // TP = 0, never observed
  CHECK(uncertainty(std::exp(-1.0), false) == Approx(std::exp(-1.0)));  // the maximum of −t ln t
}

TEST_CASE("eq. 8: density by stage, cleared cells excluded", "[runtime][map]") {
  CHECK(density_value(0.3, 0, Stage::T1) == 0.3);
  CHECK(density_value(0.3, 0, Stage::T2) == Approx(-0.3 * std::log(0.3)));
  CHECK(density_value(0.0, 0, Stage::T2) == 0.5);
  CHECK(density_value(0.0, cell_flags::kObserved, Stage::T2) == 0.0);
  CHECK(density_value(0.3, cell_flags::kCleared, Stage::T1) == 0.0);
  const SearchGrid g = three_cells();
  ProbabilityMap m(g, MapParams{});
  CHECK(m.density()[1] == Approx(0.2));
  m.set_stage(Stage::T2);
  CHECK(m.density()[1] == Approx(-0.2 * std::log(0.2)));
  const auto u = m.uncertainty_map();
  CHECK(u[2] == Approx(-0.5 * std::log(0.5)));
}

TEST_CASE("priors of eq. 38: paper peak and Gaussian mass", "[runtime][map]") {
  // 0.1 km cells over [0,10]², a mean at a cell centre.
  const CellGrid grid = CellGrid::over(Box2{{0, 0}, {10, 10}}, 100, 100);
  const std::vector<Point2> means{{5.05, 5.05}};
  const auto paper = make_prior(grid, {}, PriorKind::paper, means, 1.0);
  CHECK(paper[grid.index(50, 50)] == Approx(1.0 / std::sqrt(2.0 * 3.14159265358979323846)));
  const auto mass = make_prior(grid, {}, PriorKind::mass, means, 1.0);
  double total = 0.0;
  for (double v : mass) total += v;
  CHECK(total == Approx(1.0).epsilon(1e-3));  // the whole Gaussian lies in the square
  CHECK(mass[grid.index(50, 50)] == Approx(0.01 / (2 * 3.14159265358979323846)).epsilon(2e-3));
  std::vector<std::uint8_t> blocked(grid.cells(), 0);
  blocked[grid.index(50, 50)] = 1;
  CHECK(make_prior(grid, blocked, PriorKind::paper, means, 1.0)[grid.index(50, 50)] == 0.0);
}

TEST_CASE("paper prior with a small sigma stays a probability: a miss still lowers it",
          "[runtime][map]") {
  // σ = 0.2 km: eq. 38's density is 1/(0.2·√(2π)) ≈ 2 at the mean; as TP it is capped below 1.
  SearchGrid g;
  g.grid = CellGrid::over(Box2{{0, 0}, {10, 10}}, 100, 100);
  g.blocked.assign(static_cast<std::size_t>(g.grid.cells()), 0);
  g.prior = make_prior(g.grid, g.blocked, PriorKind::paper, {{5.05, 5.05}}, 0.2);
  const int at_mean = g.grid.index(50, 50);
  for (double v : g.prior) REQUIRE((v >= 0.0 && v < 1.0));
  CHECK(g.prior[at_mean] > 0.99);
  g.prepare();
  MapParams mp;
  mp.confirm_looks = 0;
  ProbabilityMap m(g, mp);
  const std::vector<FovCell> seen{{at_mean, 0.8}};
  const std::vector<std::uint8_t> miss{0};
  m.update(seen, miss, sensor());
  CHECK(m.tp()[at_mean] < g.prior[at_mean]);
}

TEST_CASE("found-clear radius clears the neighbourhood", "[runtime][map]") {
  SearchGrid g;
  g.grid = CellGrid::over(Box2{{0, 0}, {1, 1}}, 10, 10);
  g.blocked.assign(100, 0);
  g.prior.assign(100, 0.3);
  MapParams mp;
  mp.found_clear_radius = 0.15;
  ProbabilityMap m(g, mp);
  m.declare(g.grid.index(5, 5));
  CHECK(m.tp()[g.grid.index(5, 5)] == 0.0);
  CHECK(m.tp()[g.grid.index(6, 5)] == 0.0);   // 0.1 away
  CHECK(m.tp()[g.grid.index(6, 6)] == 0.0);   // 0.141 away
  CHECK(m.tp()[g.grid.index(7, 5)] == 0.3);   // 0.2 away
  CHECK(!(m.flags()[g.grid.index(6, 5)] & cell_flags::kFound));
  CHECK((m.flags()[g.grid.index(6, 5)] & cell_flags::kCleared));
}

TEST_CASE("prepared prior caches give the same density as per-cell evaluation", "[runtime][map]") {
  SearchGrid g;
  g.grid = CellGrid::over(Box2{{0, 0}, {2, 2}}, 20, 20);
  g.blocked.assign(400, 0);
  g.blocked[7] = 1;
  g.prior = make_prior(g.grid, g.blocked, PriorKind::paper, {{1.0, 1.0}}, 0.5);
  SearchGrid h = g;
  h.prepare();
  ProbabilityMap a(g, MapParams{}), b(h, MapParams{});
  const std::vector<FovCell> cells{{3, 0.8}, {44, 0.7}};
  const std::vector<std::uint8_t> z{1, 0};
  a.update(cells, z, SensorParams{});
  b.update(cells, z, SensorParams{});
  CHECK(a.density() == b.density());
  a.set_stage(Stage::T2);
  b.set_stage(Stage::T2);
  CHECK(a.density() == b.density());
  a.set_stage(Stage::T1);
  b.set_stage(Stage::T1);
  CHECK(a.density() == b.density());
}
