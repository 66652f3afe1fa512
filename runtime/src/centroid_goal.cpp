#include "diffeomap/runtime/centroid_goal.hpp"

#include "diffeomap/runtime/swarm_params.hpp"

namespace diffeomap::runtime {

std::optional<Goal> CentroidGoal::goal(const SearchContext& context, int uav, const CellMoments& cell) const {
  Goal g;
  g.q = cell.centroid;
  g.node = context.uavs[static_cast<std::size_t>(uav)].goal_node;
  g.active = cell.mass > 0.0;
  return g;
}

}  // namespace diffeomap::runtime
