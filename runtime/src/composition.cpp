#include "diffeomap/runtime/composition.hpp"

#include "diffeomap/runtime/centroid_goal.hpp"
#include "diffeomap/runtime/greedy_peak_goal.hpp"
#include "diffeomap/runtime/motion_model.hpp"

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

void use_paper_search(SwarmParams& p) {
  p.stage_switch = StageSwitch::position;
  p.goal = GoalMode::airframe;
  p.fusion = FusionRule::consensus;
  p.pick = GoalPick::centroid;
  p.route = RouteMode::direct;
  p.plan = GoalPlan::voronoi;
  p.pattern = CoveragePattern::none;
}

void use_paper_min_search(SwarmParams& p) {
  use_paper_search(p);
  p.pick = GoalPick::greedy;
  p.goal = GoalMode::footprint;
  p.stage_switch = StageSwitch::information;
}

void use_engineered_search(SwarmParams& p) {
  p.stage_switch = StageSwitch::information;
  // The footprint goal (search.md's suggestion): stand off d̄ short of the goal and yaw onto it
  // when slow, so the sensor, not the airframe, is on the goal.
  p.goal = GoalMode::footprint;
  p.fusion = FusionRule::observations;
  p.pick = GoalPick::greedy;
  // Detour around obstacles on a visibility roadmap when the goal is hidden or a wall holds the
  // UAV (most failed runs ended with a UAV pressed against a wall before it).
  p.route = RouteMode::roadmap;
  // The belief-peak plan: the fused belief's peaks on a min-makespan plan, so that no two UAVs
  // serve one region while another flies to two far targets last (docs/results.md, robustness).
  p.plan = GoalPlan::peaks;
  // Peaks at 0.95 × the prior's top: at 0.7 false alarms keep the eroded peaks near the means
  // above the level and the swarm never leaves them (docs/results.md, robustness).
  p.peaks.share = 0.95;
  // UAVs without a planned peak spiral around the means (docs/results.md, sampled targets).
  p.pattern = CoveragePattern::spiral;
  p.peaks.reference = PeakReference::prior;
}

Composition::Composition(const Composition& other) : routing(other.routing), motion(other.motion) {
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
  if (params.motion.moving() && params.prediction.on)
    c.motion = std::make_shared<DriftDiffusion>(context.grid.grid, params.motion);
  return c;
}

}  // namespace diffeomap::runtime
