#pragma once
/// @file composition.hpp
/// The parts a swarm is composed of (goal sources, routing, fusion) and the named compositions
/// that build them. A composition owns its parts; a swarm holds one.
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include <functional>
#include <memory>
#include <vector>

#include "diffeomap/runtime/belief_peak_goal.hpp"
#include "diffeomap/runtime/fusion.hpp"
#include "diffeomap/runtime/goal_source.hpp"
#include "diffeomap/runtime/routing.hpp"
#include "diffeomap/runtime/swarm_params.hpp"

namespace diffeomap::runtime {

/// A swarm's parts. Copying a composition copies its stateful parts (goal sources, fusion) and
/// shares the immutable routing.
struct Composition {
  Composition() = default;
  Composition(const Composition& other);
  Composition& operator=(const Composition& other);
  Composition(Composition&&) = default;
  Composition& operator=(Composition&&) = default;

  std::vector<std::shared_ptr<GoalSource>> goals;  ///< asked in order; the last gives every UAV one
  std::shared_ptr<const Routing> routing;          ///< how UAVs head for their goals
  std::shared_ptr<Fusion> fusion;                  ///< how neighbours fuse their maps
  std::shared_ptr<BeliefPeakGoal> peak_plan;       ///< the belief-peak plan, one of `goals`
                                                   ///< (checkpoints save its state), else null
  std::shared_ptr<const MotionModel> motion;       ///< the maps' prediction step; null: static targets
};

/// The paper's search (Algorithm 1), part by part: the position stage switch (eq. 8), the
/// airframe steered onto the goal, consensus fusion (eq. 19-20), the Voronoi cell's centroid
/// (CentroidGoal), straight routing and no plan. Sets the switches of `params`; their options
/// keep their values.
void use_paper_search(SwarmParams& params);
/// The paper's search with the three changes the forward ablation needed to reach the paper's
/// 94 % on scenario 1 (docs/results.md, "The paper's own method"): the Voronoi cell's greedy peak
/// instead of its centroid (eq. 30), the footprint instead of the airframe on the goal (eq. 31-33),
/// and the information stage switch instead of the position one (Algorithm 1). Everything else
/// is use_paper_search()'s.
void use_paper_min_search(SwarmParams& params);
/// The engineered search (docs/results.md has what each part buys): the information stage
/// switch, the footprint on the goal, observation fusion, the cell's greedy peak, roadmap
/// routing, and the belief-peak plan at 0.95 × the prior's top with the spiral pattern for UAVs
/// without a peak. Sets the switches of `params` and peaks.share.
void use_engineered_search(SwarmParams& params);

/// Builds a swarm's parts once its grid, tables and maps exist (Swarm's constructor calls it).
/// compose() is the built-in one; an embedder's own passes its own goal sources, e.g. one in
/// front of compose()'s (docs/architecture.md shows one).
/// @param free the free space, shared with the transform that holds it
using Composer =
    std::function<Composition(const SwarmParams& params, const SearchContext& context, std::shared_ptr<const FreeSpace> free)>;

/// The composition `params` asks for, part by part: the belief-peak plan (with the spiral
/// pattern) first when GoalPlan::peaks, then the Voronoi cell's centroid or greedy peak
/// (GoalPick); roadmap or straight routing (RouteMode); the fusion rule (FusionRule); the
/// prediction step (DriftDiffusion) when params.motion moves and params.prediction is on. The
/// engineered preset (ScenarioSearch) asks for the belief-peak plan with the spiral, the greedy
/// peak and the roadmap.
/// @param free the free space, shared with the transform that holds it
Composition compose(const SwarmParams& params, const SearchContext& context, std::shared_ptr<const FreeSpace> free);

}  // namespace diffeomap::runtime
