// Fusion (eq. 19-20): synchronous, weights ω_ii = 1 − |ζ_i|/N and ω_ij = 1/N summing to one.
#include <catch2/catch.hpp>
#include <memory>

#include "diffeomap/runtime/swarm.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;
using Catch::Detail::Approx;

namespace {

/// A sensor that reports outcomes[i] for UAV i's cells (drawn for the cells view(i) returns).
Sensor replay(const std::vector<std::vector<std::uint8_t>>& outcomes) {
  return [&outcomes](int i, Span<const FovCell>, Span<std::uint8_t> out) {
    std::copy(outcomes[static_cast<std::size_t>(i)].begin(), outcomes[static_cast<std::size_t>(i)].end(), out.begin());
  };
}
SwarmParams params() {
  SwarmParams p;
  p.cell_size = 0.1;
  p.target_means = {{2.5, 2.5}, {7.5, 7.5}};
  p.probability_map.confirm_looks = 5;  // no declaration in these few steps
  p.fusion = FusionRule::consensus;  // the paper's eq. 19-20 (the observation test sets its own)
  return p;
}
std::vector<UavState> three() {
  // 0 and 1 are 2 km apart (neighbours at R_C = 5 km); 2 is far from both.
  std::vector<UavState> u(3);
  u[0].position = {2, 2};
  u[1].position = {4, 2};
  u[1].heading_rad = 1.0;
  u[2].position = {9.5, 9.5};
  u[2].heading_rad = 2.0;
  return u;
}
}  // namespace

TEST_CASE("fusion: weighted sum of the maps at the start of the exchange", "[runtime][fusion]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  Swarm swarm(map, params(), three());
  // Replay each UAV's own update on a standalone map, then fuse by hand.
  std::vector<ProbabilityMap> local;
  std::vector<std::vector<FovCell>> views;
  for (int i = 0; i < 3; ++i) {
    views.push_back(swarm.view(i));
    REQUIRE(!views.back().empty());
    local.emplace_back(swarm.search_grid(), swarm.params().probability_map);
  }
  // Outcomes: every cell positive for UAV 0, alternate for UAV 1, none for UAV 2.
  std::vector<std::vector<std::uint8_t>> z(3);
  for (int i = 0; i < 3; ++i)
    for (std::size_t k = 0; k < views[i].size(); ++k)
      z[i].push_back(i == 0 ? 1 : (i == 1 ? k % 2 : 0));
  for (int i = 0; i < 3; ++i) local[i].update(views[i], z[i], swarm.params().sensor);
  const StepReport r = swarm.step(replay(z));
  CHECK(r.neighbours == std::vector<int>{1, 1, 0});
  const double w_self = 1.0 - 1.0 / 3.0, w_other = 1.0 / 3.0;
  CHECK(w_self + w_other == Approx(1.0));
  const int n = swarm.search_grid().grid.cells();
  for (int c = 0; c < n; ++c) {
    const double e0 = w_self * local[0].tp()[c] + w_other * local[1].tp()[c];
    const double e1 = w_self * local[1].tp()[c] + w_other * local[0].tp()[c];
    INFO("cell " << c);
    REQUIRE(swarm.probability_map(0).tp()[c] == Approx(e0).margin(1e-15));
    REQUIRE(swarm.probability_map(1).tp()[c] == Approx(e1).margin(1e-15));
    REQUIRE(swarm.probability_map(2).tp()[c] == local[2].tp()[c]);  // alone: its own map
  }
  // Observed flags are shared by fusion.
  for (const FovCell& c : views[1]) CHECK((swarm.probability_map(0).flags()[c.cell] & cell_flags::kObserved));
}

TEST_CASE("fusion: weights sum to one (identical maps stay, total mass is conserved)",
          "[runtime][fusion]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  // Five UAVs in a 2 km cluster: everyone neighbours everyone, N = 5, ω = 1/5 each.
  std::vector<UavState> u(5);
  for (int i = 0; i < 5; ++i) u[i].position = {4.0 + 0.4 * i, 5.0 + 0.1 * i};
  SwarmParams p = params();
  Swarm swarm(map, p, u);
  // No sensing (callback leaves all outcomes 0 but the maps change); compare mass before/after.
  std::vector<ProbabilityMap> local;
  for (int i = 0; i < 5; ++i) {
    local.emplace_back(swarm.search_grid(), p.probability_map);
    local[i].update(swarm.view(i), std::vector<std::uint8_t>(swarm.view(i).size(), 0), p.sensor);
  }
  swarm.step(Sensor{});
  const int n = swarm.search_grid().grid.cells();
  double before = 0.0, after = 0.0;
  for (int i = 0; i < 5; ++i)
    for (int c = 0; c < n; ++c) {
      before += local[i].tp()[c];
      after += swarm.probability_map(i).tp()[c];
    }
  CHECK(after == Approx(before).epsilon(1e-12));
  // Complete graph with ω = 1/N: all maps equal the average afterwards.
  for (int c = 0; c < n; c += 37)
    for (int i = 1; i < 5; ++i) CHECK(swarm.probability_map(i).tp()[c] == Approx(swarm.probability_map(0).tp()[c]).margin(1e-15));
  // Untouched cells keep the prior exactly.
  CHECK(swarm.probability_map(3).tp()[0] == swarm.search_grid().prior[0]);
}

TEST_CASE("observation fusion: each UAV applies its neighbours' looks once", "[runtime][fusion]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p = params();
  p.fusion = FusionRule::observations;
  Swarm swarm(map, p, three());
  std::vector<std::vector<FovCell>> views;
  std::vector<std::vector<std::uint8_t>> z(3);
  for (int i = 0; i < 3; ++i) {
    views.push_back(swarm.view(i));
    for (std::size_t k = 0; k < views[i].size(); ++k) z[i].push_back(k % 2 == 0 ? 1 : 0);
  }
  // Expected: own update, then the neighbour's outcomes (0 <-> 1), UAV 2 alone.
  std::vector<ProbabilityMap> local;
  for (int i = 0; i < 3; ++i) {
    local.emplace_back(swarm.search_grid(), p.probability_map);
    local[i].update(views[i], z[i], p.sensor);
  }
  local[0].absorb(views[1], z[1], p.sensor);
  local[1].absorb(views[0], z[0], p.sensor);
  swarm.step(replay(z));
  for (int i = 0; i < 3; ++i) {
    INFO("UAV " << i);
    CHECK(swarm.probability_map(i).tp() == local[i].tp());
  }
}
