#pragma once
/// @file centroid_goal.hpp
/// The paper's goal source: the centroid C̄ of the UAV's Voronoi cell in Q̂ (eq. 29-30).
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include "diffeomap/runtime/goal_source.hpp"

namespace diffeomap::runtime {

/// The centroid of the UAV's Voronoi cell under the transformed density (GoalPick::centroid).
/// It gives every UAV a goal, inactive when its cell holds no mass; it keeps no state.
class CentroidGoal final : public GoalSource {
 public:
  std::optional<Goal> goal(const SearchContext& context, int uav, const CellMoments& cell) const override;
  std::shared_ptr<GoalSource> clone() const override { return std::make_shared<CentroidGoal>(*this); }
};

}  // namespace diffeomap::runtime
