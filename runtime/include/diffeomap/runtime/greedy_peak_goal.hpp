#pragma once
/// @file greedy_peak_goal.hpp
/// An engineered goal source: the most likely target of the UAV's Voronoi cell, instead of its
/// centroid (search.md: a centroid between truncated Gaussians stalls).
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include "diffeomap/runtime/goal_source.hpp"

namespace diffeomap::runtime {

/// Which point of its Voronoi cell a UAV heads for.
enum class GoalPick : std::uint8_t {
  centroid,  ///< default, the paper: the centroid C̄ of eq. 29-30
  greedy,    ///< engineering option: the sample with the largest γ in the cell (a probability
             ///< cell with the push-forward quadrature, a density node with the pull-back one:
             ///< the cell's most likely target), which avoids the stall of a centroid that sits
             ///< between truncated Gaussians (search.md); mass and Voronoi cell are unchanged.
             ///< The UAV keeps its previous goal sample while its γ is at least commit_ratio ×
             ///< the cell's peak (hysteresis: no flip-flop between peaks as the cells move)
};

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
