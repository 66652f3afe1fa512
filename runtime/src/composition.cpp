#include "diffeomap/runtime/composition.hpp"

#include "diffeomap/runtime/centroid_goal.hpp"
#include "diffeomap/runtime/greedy_peak_goal.hpp"

namespace diffeomap::runtime {

namespace {
std::shared_ptr<Fusion> fusion_of(const SwarmParams& p) {
  if (p.fusion == FusionRule::consensus) return std::make_shared<ConsensusFusion>();
  return std::make_shared<ObservationFusion>();
}

std::shared_ptr<const Routing> routing_of(const SwarmParams& p, std::shared_ptr<const FreeSpace> free) {
  if (p.route != RouteMode::roadmap) return std::make_shared<StraightRouting>();
  return std::make_shared<RoadmapRouting>(std::move(free), p.roadmap, p.control.clearance);
}

std::shared_ptr<GoalSource> cell_goal_of(const SwarmParams& p) {
  if (p.pick == GoalPick::greedy) return std::make_shared<GreedyPeakGoal>(p.greedy);
  return std::make_shared<CentroidGoal>();
}

std::shared_ptr<BeliefPeakGoal> peak_plan_of(const SwarmParams& p, const SearchContext& context,
                                             std::shared_ptr<const Routing> routing) {
  std::shared_ptr<SpiralGoal> pattern;
  if (p.pattern == CoveragePattern::spiral)
    pattern = std::make_shared<SpiralGoal>(p.spiral, context);
  return std::make_shared<BeliefPeakGoal>(p.peaks, context.uavs.size(), std::move(routing), std::move(pattern));
}
}  // namespace

Composition::Composition(const Composition& other) : routing(other.routing) {
  for (const auto& source : other.goals) {
    goals.push_back(source->clone());
    if (source == other.peak_plan) peak_plan = std::static_pointer_cast<BeliefPeakGoal>(goals.back());
  }
  if (other.fusion) fusion = other.fusion->clone();
}

Composition& Composition::operator=(const Composition& other) {
  if (this != &other) *this = Composition(other);
  return *this;
}

Composition compose(const SwarmParams& params, const SearchContext& context, std::shared_ptr<const FreeSpace> free) {
  Composition c;
  c.routing = routing_of(params, std::move(free));
  c.fusion = fusion_of(params);
  if (params.plan == GoalPlan::peaks) {
    c.peak_plan = peak_plan_of(params, context, c.routing);
    c.goals.push_back(c.peak_plan);
  }
  c.goals.push_back(cell_goal_of(params));
  return c;
}

}  // namespace diffeomap::runtime
