// Lower bound, coverage bound and min-makespan assignment (see bounds.hpp).
#include "bounds.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>

#include "diffeomap/error.hpp"

namespace searchsim {

namespace rt = diffeomap::runtime;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Slack on lengths compared with the reach, so that rounding never lengthens a bound (unit).
constexpr double kLengthSlack = 1e-9;
/// Most looks declaration_looks counts before it calls a cell undeclarable.
constexpr int kMaxLooks = 100000;

/// Whole steps needed to cover `length` at `step_length` per step.
double steps_for(double length, double step_length) {
  return length <= kLengthSlack ? 0.0 : std::ceil(length / step_length - 1e-9);
}

/// The largest odds factor one look can apply to a cell seen from distance d ∈ [d_x1, reach]:
/// a detection multiplies the odds by P(D|d)/p_a, a miss by (1 − P(D|d))/(1 − p_a).
double best_look_ratio(const rt::SensorParams& s, const rt::FovShape& fov) {
  const double near_pd = rt::detection_probability(s, Point2(0, 0), Point2(fov.dx1, 0));
  const double far_pd = rt::detection_probability(s, Point2(0, 0), Point2(fov_far_reach(fov), 0));
  const double hit = s.false_alarm > 0 ? near_pd / s.false_alarm : kInf;
  const double miss = s.false_alarm < 1 ? (1 - far_pd) / (1 - s.false_alarm) : kInf;
  return std::max(hit, miss);
}

}  // namespace

double fov_far_reach(const rt::FovShape& fov) { return std::hypot(fov.dx2, fov.dy); }

std::optional<int> declaration_looks(double prior_tp, const rt::SensorParams& s, const rt::FovShape& fov) {
  if (prior_tp <= 0.0) return std::nullopt;
  if (prior_tp > s.p_max) return 1;
  const double ratio = best_look_ratio(s, fov);
  if (std::isinf(ratio)) return 1;
  if (ratio <= 1.0) return std::nullopt;
  const double threshold = s.p_max / (1 - s.p_max);
  double odds = prior_tp / (1 - prior_tp);
  for (int n = 1; n <= kMaxLooks; ++n) {
    odds *= ratio;
    if (odds > threshold) return n;
  }
  return std::nullopt;
}

std::optional<double> time_bound_s(const World& w, const GroundTruth& truth) {
  const Scenario& s = w.scenario;
  const int uavs = static_cast<int>(truth.start.size());
  const int n = static_cast<int>(truth.targets.size());
  if (n == 0) return 0.0;
  const std::vector<double> prior =
      rt::make_prior(w.grid, w.blocked, diffeomap::scenario::prior_kind(s), truth.means, s.sigma);
  const double reach = fov_far_reach(w.fov) + kLengthSlack;
  const double step_length = s.speed * s.dt_s;
  TourCosts c;
  // Per target, the centres of the cells it is in: one for static targets, one per step else.
  std::vector<std::vector<Point2>> centre(n);
  c.declare.assign(n, kInf);
  const std::size_t times = truth.paths.empty() ? 1 : truth.paths.size();
  // Declaration looks count for static targets under the cell rule only: the fov rule declares at
  // once, and for moving targets the predicted map can lift a cell above its prior.
  const bool count_looks = s.update == diffeomap::formats::MapUpdate::cell && truth.paths.empty();
  for (int j = 0; j < n; ++j)
    for (std::size_t t = 0; t < times; ++t) {
      const std::optional<int> found_in = w.grid.cell_of(truth.targets_at(static_cast<int>(t))[j]);
      if (!found_in || w.blocked[*found_in]) continue;
      const Point2 here = w.grid.center(*found_in);
      if (centre[j].empty() || centre[j].back() != here) centre[j].push_back(here);
      if (!count_looks) {
        c.declare[j] = 0.0;
        continue;
      }
      if (const std::optional<int> looks = declaration_looks(prior[*found_in], w.sensor, w.fov))
        c.declare[j] = std::min(c.declare[j], std::ceil(double(*looks) / uavs) - 1.0);
    }
  for (int j = 0; j < n; ++j)
    if (centre[j].empty() || !std::isfinite(c.declare[j])) return std::nullopt;
  const auto closest = [](const std::vector<Point2>& a, const std::vector<Point2>& b) {
    double d2 = kInf;
    for (const Point2& p : a)
      for (const Point2& q : b) d2 = std::min(d2, (p - q).squaredNorm());
    return std::sqrt(d2);
  };
  c.from_start.assign(uavs, std::vector<double>(n));
  for (int u = 0; u < uavs; ++u)
    for (int j = 0; j < n; ++j)
      c.from_start[u][j] = steps_for(closest(centre[j], {truth.start[u].position}) - reach, step_length);
  c.between.assign(n, std::vector<double>(n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c.between[i][j] = steps_for(closest(centre[i], centre[j]) - 2 * reach, step_length);
  if (n <= kMaxExactTargets) return min_makespan(c).makespan * s.dt_s;
  // Beyond the exact size: the hardest single target (each UAV alone, its direct leg).
  double worst = 0.0;
  for (int j = 0; j < n; ++j) {
    double best = kInf;
    for (int u = 0; u < uavs; ++u) best = std::min(best, c.from_start[u][j] + c.declare[j]);
    worst = std::max(worst, best);
  }
  return worst * s.dt_s;
}

double expected_targets_in_best_area(const World& w, const std::vector<Point2>& means, double swept_area) {
  const int cells = w.grid.cells();
  std::vector<double> density(cells, 0.0);
  for (const Point2& mu : means) {
    // N(μ, σ²)'s mass per cell (the `mass` prior of one mean), restricted to the free cells.
    const std::vector<double> mass = rt::make_prior(w.grid, w.blocked, rt::PriorKind::mass, {mu}, w.scenario.sigma);
    const double total = std::accumulate(mass.begin(), mass.end(), 0.0);
    if (total <= 0.0) continue;
    for (int c = 0; c < cells; ++c) density[c] += mass[c] / total;
  }
  std::sort(density.begin(), density.end(), std::greater<double>());
  const double cell_area = w.grid.dx * w.grid.dy;
  double remaining = swept_area / cell_area, expected = 0.0;
  for (int c = 0; c < cells && remaining > 0.0; ++c) {
    expected += density[c] * std::min(1.0, remaining);
    remaining -= 1.0;
  }
  return expected;
}

double sweepable_area(const World& w, double horizon_s) {
  return w.scenario.uav_count * 2.0 * w.fov.dy * w.scenario.speed * horizon_s;
}

std::optional<double> coverage_bound(const World& w, const GroundTruth& truth, double horizon_s) {
  if (w.scenario.truth != diffeomap::formats::TargetTruth::sampled) return std::nullopt;
  return expected_targets_in_best_area(w, truth.means, sweepable_area(w, horizon_s));
}

}  // namespace searchsim
