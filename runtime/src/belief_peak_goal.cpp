#include "diffeomap/runtime/belief_peak_goal.hpp"

#include "diffeomap/runtime/swarm_params.hpp"

namespace diffeomap::runtime {

BeliefPeakGoal::BeliefPeakGoal(Options options, std::size_t uav_count, std::shared_ptr<const Routing> routing,
                               std::shared_ptr<SpiralGoal> pattern)
    : options_(options), routing_(std::move(routing)), pattern_(std::move(pattern)) {
  plan_.tours.assign(uav_count, {});
}

std::vector<std::int32_t> BeliefPeakGoal::peak_cells(const SearchContext& context) const {
  const std::vector<double> fused = fused_tp(context.grid, context.maps);
  const auto peaks_at = [&](double reference_tp) {
    return belief_peaks(context.grid.grid, fused, options_.share * reference_tp, options_.separation,
                        options_.max_peaks);
  };
  std::vector<std::int32_t> cells = peaks_at(context.prior_peak_tp);
  if (pattern_ && !pattern_->chunks().empty() && cells.empty())
    return pattern_->looked_peak(context, fused, options_.share, options_.separation);
  if (options_.reference == PeakReference::prior || !cells.empty()) return cells;
  return peaks_at(fused_top_tp(fused));
}

void BeliefPeakGoal::update(const SearchContext& context) {
  const std::vector<std::int32_t> cells = peak_cells(context);
  std::vector<Point2> fresh;
  fresh.reserve(cells.size());
  for (std::int32_t c : cells) fresh.push_back(context.grid.grid.center(c));
  const std::vector<int> match = match_peaks(plan_.peaks, fresh, options_.separation);
  const double dt = context.params.control.dt_s;
  const bool due = plan_.planned_step < 0 || (context.step - plan_.planned_step) * dt >= options_.replan_s;
  if (same_peaks(match, fresh.size()) && !due) {
    // The same peaks, perhaps a few cells on: follow them.
    for (std::size_t k = 0; k < match.size(); ++k) plan_.peaks[k] = fresh[static_cast<std::size_t>(match[k])];
  } else {
    plan_ = replan(context, fresh, match);
  }
  if (pattern_) pattern_->update(context);
}

PeakPlan BeliefPeakGoal::replan(const SearchContext& context, const std::vector<Point2>& fresh,
                                const std::vector<int>& match) const {
  const TourCosts tour_costs = costs(context, fresh);
  std::vector<std::vector<int>> kept(context.uavs.size());
  std::vector<std::uint8_t> planned(fresh.size(), 0);
  for (std::size_t u = 0; u < kept.size(); ++u)
    for (int k : plan_.tours[u])
      if (const int j = match[static_cast<std::size_t>(k)]; j >= 0) {
        kept[u].push_back(j);
        planned[static_cast<std::size_t>(j)] = 1;
      }
  std::vector<int> unplanned;
  for (std::size_t j = 0; j < fresh.size(); ++j)
    if (!planned[j]) unplanned.push_back(static_cast<int>(j));
  const MakespanPlan carried = extend_greedily(tour_costs, std::move(kept), unplanned);
  const MakespanPlan best = min_makespan(tour_costs);
  const bool first = plan_.planned_step < 0;
  const bool better = best.makespan < (1.0 - options_.hysteresis) * carried.makespan;
  return PeakPlan{fresh, first || better ? best.tours : carried.tours, context.step};
}

TourCosts BeliefPeakGoal::costs(const SearchContext& context, const std::vector<Point2>& peaks) const {
  const std::size_t n = peaks.size(), uavs = context.uavs.size();
  const double step_km = context.params.control.v_max * context.params.control.dt_s;
  std::vector<Point2> from;  // the UAVs, then the peaks
  from.reserve(uavs + n);
  for (const UavState& u : context.uavs) from.push_back(u.position);
  from.insert(from.end(), peaks.begin(), peaks.end());
  const std::vector<std::vector<double>> km = routing_->travel_lengths(from, peaks);
  TourCosts c;
  c.from_start.assign(uavs, std::vector<double>(n, 0.0));
  for (std::size_t u = 0; u < uavs; ++u)
    for (std::size_t j = 0; j < n; ++j) c.from_start[u][j] = km[u][j] / step_km;
  c.between.assign(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) c.between[i][j] = c.between[j][i] = km[uavs + i][j] / step_km;
  // The looks a declaration takes at the peak: one past P_max plus the confirmation looks.
  c.declare.assign(n, static_cast<double>(context.params.probability_map.confirm_looks + 1));
  return c;
}

std::shared_ptr<GoalSource> BeliefPeakGoal::clone() const {
  auto copy = std::make_shared<BeliefPeakGoal>(*this);
  if (pattern_) copy->pattern_ = std::make_shared<SpiralGoal>(*pattern_);
  return copy;
}

std::optional<Goal> BeliefPeakGoal::goal(const SearchContext& context, int uav, const CellMoments& cell) const {
  const std::vector<int>& tour = plan_.tours[static_cast<std::size_t>(uav)];
  if (tour.empty()) return pattern_ ? pattern_->goal(context, uav, cell) : std::nullopt;
  return steer_to(context.transform, plan_.peaks[static_cast<std::size_t>(tour.front())]);
}

}  // namespace diffeomap::runtime
