// Min-makespan assignment of visits to UAVs (see makespan.hpp).
#include "diffeomap/runtime/makespan.hpp"

#include <algorithm>
#include <functional>
#include <limits>
#include <numeric>

#include "diffeomap/error.hpp"

namespace diffeomap::runtime {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Best tour (by tour_makespan) of every subset of targets for one UAV, by walking every order:
/// best[mask] and its order.
void best_tours_of(const TourCosts& c, int uav, std::vector<double>& best, std::vector<std::vector<int>>& order) {
  const int n = static_cast<int>(c.declare.size());
  best.assign(std::size_t(1) << n, kInf);
  order.assign(best.size(), {});
  best[0] = 0.0;
  std::vector<int> seq;
  // arrival: of the last target of seq; finish: max over seq of arrival + declare.
  std::function<void(unsigned, double, double)> walk = [&](unsigned mask, double arrival, double finish) {
    for (int j = 0; j < n; ++j) {
      if (mask & (1u << j)) continue;
      const double a = seq.empty() ? c.from_start[uav][j]
                                   : std::max(arrival + c.between[seq.back()][j], c.from_start[uav][j]);
      const double f = std::max(finish, a + c.declare[j]);
      const unsigned m = mask | (1u << j);
      seq.push_back(j);
      if (f < best[m]) {
        best[m] = f;
        order[m] = seq;
      }
      walk(m, a, f);
      seq.pop_back();
    }
  };
  walk(0u, 0.0, 0.0);
}

MakespanPlan exact_plan(const TourCosts& c) {
  const int uavs = static_cast<int>(c.from_start.size());
  const int n = static_cast<int>(c.declare.size());
  const unsigned full = (1u << n) - 1u;
  std::vector<std::vector<double>> best(uavs);
  std::vector<std::vector<std::vector<int>>> order(uavs);
  for (int u = 0; u < uavs; ++u) best_tours_of(c, u, best[u], order[u]);
  // g[u][S]: the smallest makespan of targets S shared among UAVs 0..u; pick[u][S]: UAV u's part.
  std::vector<std::vector<double>> g(uavs, std::vector<double>(full + 1, kInf));
  std::vector<std::vector<unsigned>> pick(uavs, std::vector<unsigned>(full + 1, 0));
  g[0] = best[0];
  for (unsigned s = 0; s <= full; ++s) pick[0][s] = s;
  for (int u = 1; u < uavs; ++u)
    for (unsigned s = 0; s <= full; ++s)
      for (unsigned t = s;; t = (t - 1) & s) {  // every subset t of s (t = 0 last)
        const double v = std::max(g[u - 1][s & ~t], best[u][t]);
        if (v < g[u][s]) {
          g[u][s] = v;
          pick[u][s] = t;
        }
        if (t == 0) break;
      }
  MakespanPlan plan;
  plan.makespan = g[uavs - 1][full];
  plan.tours.assign(uavs, {});
  unsigned s = full;
  for (int u = uavs - 1; u >= 0; --u) {
    plan.tours[u] = order[u][pick[u][s]];
    s &= ~pick[u][s];
  }
  return plan;
}

}  // namespace

double tour_makespan(const TourCosts& c, int uav, const std::vector<int>& tour) {
  double arrival = 0.0, finish = 0.0;
  for (size_t i = 0; i < tour.size(); ++i) {
    const int j = tour[i];
    arrival = i == 0 ? c.from_start[uav][j] : std::max(arrival + c.between[tour[i - 1]][j], c.from_start[uav][j]);
    finish = std::max(finish, arrival + c.declare[j]);
  }
  return finish;
}

double plan_makespan(const TourCosts& c, const std::vector<std::vector<int>>& tours) {
  double worst = 0.0;
  for (size_t u = 0; u < tours.size(); ++u) worst = std::max(worst, tour_makespan(c, static_cast<int>(u), tours[u]));
  return worst;
}

MakespanPlan extend_greedily(const TourCosts& c, std::vector<std::vector<int>> tours, const std::vector<int>& targets) {
  const int uavs = static_cast<int>(c.from_start.size());
  DIFFEOMAP_ASSERT(uavs >= 1 && tours.size() == static_cast<size_t>(uavs), "one tour per UAV");
  for (int j : targets) {
    int best_u = 0;
    double best_f = kInf;
    for (int u = 0; u < uavs; ++u) {
      std::vector<int> t = tours[u];
      t.push_back(j);
      const double f = tour_makespan(c, u, t);
      if (f < best_f) best_f = f, best_u = u;
    }
    tours[best_u].push_back(j);
  }
  MakespanPlan plan;
  plan.makespan = plan_makespan(c, tours);
  plan.tours = std::move(tours);
  return plan;
}

MakespanPlan min_makespan(const TourCosts& c) {
  DIFFEOMAP_ASSERT(!c.from_start.empty(), "a plan needs at least one UAV");
  if (c.declare.size() <= static_cast<size_t>(kMaxExactTargets)) return exact_plan(c);
  std::vector<int> all(c.declare.size());
  std::iota(all.begin(), all.end(), 0);
  return extend_greedily(c, std::vector<std::vector<int>>(c.from_start.size()), all);
}

}  // namespace diffeomap::runtime
