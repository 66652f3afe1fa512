#pragma once
/// @file greedy_peak_goal.hpp
/// An engineered goal source: the most likely target of the UAV's Voronoi cell, instead of its
/// centroid (search.md: a centroid between truncated Gaussians stalls).

#include "diffeomap/runtime/goal_source.hpp"

namespace diffeomap::runtime {

/// The sample with the largest γ in the UAV's Voronoi cell (GoalPick::greedy): a probability cell
/// with the push-forward quadrature, a density node with the pull-back one. The UAV keeps its
/// previous sample (UavState::goal_node) while its γ is at least commit_ratio × the cell's peak,
/// so that it does not flip between peaks as the cells move. A cell with no positive γ gives its
/// centroid, as CentroidGoal does. Gives every UAV a goal, inactive when its cell holds no mass.
class GreedyPeakGoal final : public GoalSource {
 public:
  /// Options of the greedy goal.
  struct Options {
    double commit_ratio = 1.0;  ///< keep the goal while γ(goal) ≥ this × the peak γ (1: move on
                                ///< only to a strictly higher peak)
  };
  explicit GreedyPeakGoal(Options options) : options_(options) {}
  std::optional<Goal> goal(const SearchContext& context, int uav, const CellMoments& cell) const override;
  std::shared_ptr<GoalSource> clone() const override { return std::make_shared<GreedyPeakGoal>(*this); }

 private:
  Options options_;
};

}  // namespace diffeomap::runtime
