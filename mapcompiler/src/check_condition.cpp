// Contract item 8 in detail: cond(Jφ) beside the puncture estimate (transformation.md §6).
#include "check_condition.hpp"

#include <algorithm>
#include <map>
#include <numeric>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/free_space.hpp"
#include "singular_values.hpp"

namespace diffeomap::mapcompiler {
namespace {

/// The share of samples, by cond(Jφ), whose elementary maps are examined.
constexpr double kWorstFraction = 0.01;
constexpr double kFourPi = 4.0 * kPi;

Quantiles quantiles_of(const std::vector<double>& v) {
  Quantiles q;
  q.samples = static_cast<int>(v.size());
  q.p50 = quantile(v, 0.5);
  q.p99 = quantile(v, 0.99);
  q.p999 = quantile(v, 0.999);
  q.max = v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
  return q;
}

double ratio(const Quantiles& measured, const Quantiles& estimate) {
  return estimate.p99 > 0.0 ? measured.p99 / estimate.p99 : 0.0;
}

/// The per-obstacle rows: the samples grouped by the obstacle that sets their estimate, worst
/// ratio first.
std::vector<ConditionReport::Obstacle> per_obstacle(const std::vector<double>& perimeters,
                                                    const std::vector<int>& owner,
                                                    const std::vector<double>& conds,
                                                    const std::vector<double>& estimates) {
  std::map<int, std::pair<std::vector<double>, std::vector<double>>> groups;
  for (std::size_t s = 0; s < owner.size(); ++s) {
    if (owner[s] < 0) continue;
    auto& g = groups[owner[s]];
    g.first.push_back(conds[s]);
    g.second.push_back(estimates[s]);
  }
  std::vector<ConditionReport::Obstacle> rows;
  for (auto& [k, g] : groups) {
    ConditionReport::Obstacle o;
    o.obstacle = k;
    o.perimeter = perimeters[static_cast<std::size_t>(k)];
    o.measured = quantiles_of(g.first);
    o.estimate = quantiles_of(g.second);
    o.p99_ratio = ratio(o.measured, o.estimate);
    rows.push_back(o);
  }
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.p99_ratio > b.p99_ratio; });
  return rows;
}

/// At each of the worst samples, the elementary map whose own Jacobian has the largest cond.
std::vector<ConditionReport::Contributor> contributors(const formats::DmapFile& map,
                                                       const runtime::MapChain& chain,
                                                       const std::vector<Point2>& worst) {
  std::map<int, ConditionReport::Contributor> by_step;
  for (const Point2& x : worst) {
    // Maps that leave the point where it is have cond 1 and are never named. (The exact box test
    // here, against the chain's tolerant one, only differs where a map is the identity.)
    Point2 p = x;
    int arg = -1;
    double largest = 1.0;
    for (std::size_t i = 0; i < chain.size(); ++i) {
      if (!chain[i].cell_box().contains(p)) continue;
      Matrix2 J;
      const Point2 moved = chain[i].forward(p, &J);
      const double c = condition_number(J);
      if (c > largest) {
        largest = c;
        arg = static_cast<int>(i);
      }
      p = moved;
    }
    if (arg < 0) continue;
    ConditionReport::Contributor& c = by_step[arg];
    const formats::MapStep& step = map.steps[static_cast<std::size_t>(arg)];
    c.step = arg;
    c.obstacle = step.obstacle;
    c.bay = step.bay;
    c.piece_index = step.piece_index;
    ++c.worst_samples;
    c.max_cond = std::max(c.max_cond, largest);
  }
  std::vector<ConditionReport::Contributor> rows;
  for (const auto& [k, c] : by_step) rows.push_back(c);
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
    return a.worst_samples != b.worst_samples ? a.worst_samples > b.worst_samples : a.max_cond > b.max_cond;
  });
  return rows;
}

}  // namespace

std::vector<double> obstacle_perimeters(const formats::DmapFile& map) {
  std::vector<double> lengths;
  for (const Ring& r : map.obstacles) {
    double length = 0.0;
    for (std::size_t i = 0; i < r.size(); ++i) length += (r[(i + 1) % r.size()] - r[i]).norm();
    lengths.push_back(length);
  }
  return lengths;
}

double puncture_estimate(const formats::DmapFile& map, const std::vector<double>& perimeters,
                         const Point2& p, int* obstacle) {
  double best = 1.0;
  int arg = -1;
  for (std::size_t i = 0; i < map.obstacles.size(); ++i) {
    const double scale = perimeters[i] / kFourPi;
    // d_i ≥ the distance to the obstacle's box: skip the ring when even that cannot win.
    if (scale <= best * box_distance(bounding_box(map.obstacles[i]), Box2{p, p})) continue;
    const double d = runtime::distance_to_ring(map.obstacles[i], p);
    if (d > 0.0 && scale / d > best) {
      best = scale / d;
      arg = static_cast<int>(i);
    }
  }
  if (obstacle) *obstacle = arg;
  return best;
}

ConditionReport condition_report(const formats::DmapFile& map, const runtime::MapChain& chain,
                                 const std::vector<Point2>& samples, const std::vector<double>& conds) {
  const std::vector<double> perimeters = obstacle_perimeters(map);
  std::vector<double> estimates(samples.size());
  std::vector<int> owner(samples.size(), -1);
  for (std::size_t s = 0; s < samples.size(); ++s)
    estimates[s] = puncture_estimate(map, perimeters, samples[s], &owner[s]);

  ConditionReport r;
  r.measured = quantiles_of(conds);
  r.estimate = quantiles_of(estimates);
  r.p99_ratio = ratio(r.measured, r.estimate);
  r.obstacles = per_obstacle(perimeters, owner, conds, estimates);

  std::vector<std::size_t> order(samples.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return conds[a] > conds[b]; });
  const std::size_t worst_count =
      samples.empty() ? 0 : std::max<std::size_t>(1, static_cast<std::size_t>(kWorstFraction * samples.size()));
  std::vector<Point2> worst;
  for (std::size_t k = 0; k < worst_count; ++k) worst.push_back(samples[order[k]]);
  r.worst_samples = static_cast<int>(worst.size());
  r.contributors = contributors(map, chain, worst);
  return r;
}

}  // namespace diffeomap::mapcompiler
