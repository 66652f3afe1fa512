#include "diffeomap/runtime/greedy_peak_goal.hpp"

#include "diffeomap/runtime/swarm_params.hpp"

namespace diffeomap::runtime {

std::optional<Goal> GreedyPeakGoal::goal(const SearchContext& context, int uav, const CellMoments& cell) const {
  const UavState& u = context.uavs[static_cast<std::size_t>(uav)];
  Goal g;
  g.q = cell.centroid;
  g.node = u.goal_node;
  g.active = cell.mass > 0.0;
  if (!(cell.peak_density > 0.0)) return g;
  const PushforwardTable* push = context.pushforward;
  const ResamplingTable* table = context.resampling;
  const float* density = context.maps[static_cast<std::size_t>(uav)].density().data();
  const long samples = push ? static_cast<long>(push->cell.size()) : static_cast<long>(table->source.size());
  const auto cell_of_sample = [&](long k) {
    return push ? push->cell[static_cast<std::size_t>(k)] : table->source[static_cast<std::size_t>(k)];
  };
  long node = cell.peak_node;
  if (u.goal_node >= 0 && u.goal_node < samples && u.goal_node != node) {
    // Hysteresis: stay with a goal still worth it.
    const std::int32_t s = cell_of_sample(u.goal_node);
    const double kept = s >= 0 ? density[s] : 0.0;
    if (kept > 0.0 && kept >= options_.commit_ratio * cell.peak_density) node = u.goal_node;
  }
  g.node = node;
  if (push) {
    g.q = push->image[static_cast<std::size_t>(node)];
    g.p = context.grid.grid.center(cell_of_sample(node));
  } else {
    g.q = table->nodes.center(static_cast<int>(node));
  }
  return g;
}

}  // namespace diffeomap::runtime
