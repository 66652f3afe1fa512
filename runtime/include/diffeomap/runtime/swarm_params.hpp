#pragma once
/// @file swarm_params.hpp
/// Everything that parameterises a Swarm (a scenario file maps onto it), and the switches that
/// pick the parts a swarm is composed of (composition.hpp builds the parts from them).
/// Lengths in the map's unit (see SwarmParams), times in s, angles in radians (unless a name
/// says _deg).

#include <cstdint>
#include <vector>

#include "diffeomap/runtime/belief_peak_goal.hpp"
#include "diffeomap/runtime/control.hpp"
#include "diffeomap/runtime/fusion.hpp"
#include "diffeomap/runtime/greedy_peak_goal.hpp"
#include "diffeomap/runtime/motion_model.hpp"
#include "diffeomap/runtime/probability_map.hpp"
#include "diffeomap/runtime/routing.hpp"
#include "diffeomap/runtime/sensor.hpp"
#include "diffeomap/runtime/spiral_goal.hpp"

namespace diffeomap::runtime {

/// When a UAV switches from stage T1 (γ = TP) to T2 (γ = I).
enum class StageSwitch : std::uint8_t {
  position,     ///< default, the paper: ‖p − φ⁻¹(C̄)‖ < stop_tolerance for stop_steps steps
  information,  ///< engineering option: Σ|ΔTP| of its own looks over the last stagnation_steps
                ///< steps is below stagnation_change (stagnation by information gain)
};

/// Which point the control law steers onto the centroid.
enum class GoalMode : std::uint8_t {
  airframe,   ///< default, the paper: the UAV position p
  footprint,  ///< engineering option: the airframe aims at the point d̄ = (d_x1 + d_x2)/2 short
              ///< of the goal g = φ⁻¹(C̄) on its line of approach, so it arrives facing g with the
              ///< sensor footprint (not the airframe) on it. The line of approach is fixed within
              ///< 2 d̄ of g (UavState::approach) and turned, in steps of 22.5°, while that point
              ///< lies outside F; if no turn helps, the airframe aims at g. A UAV slower than
              ///< look_speed_fraction·v_max whose goal is within the footprint's reach
              ///< [d_x1, d_x2] yaws towards g (by at most θ_max a step), so a hovering UAV looks at
              ///< its goal. The position stage rule then measures the footprint centre's distance
              ///< to g
};

/// How the Lloyd step integrates the transformed density over a Voronoi cell of Q̂ (eq. 29).
enum class Quadrature : std::uint8_t {
  pushforward,  ///< default: every free probability-map cell is one sample at φ(centre), weight
                ///< ΔA_P (PushforwardTable): each cell counts exactly once, and a greedy goal is
                ///< a cell centre in F
  pullback,     ///< samples at the density-node centres ω_n, weight |det Jφ⁻¹(ω_n)|·ΔA_Q
                ///< (ResamplingTable, tabulated offline in the .dmap); misses cells where φ
                ///< squeezes F between two node preimages (next to collapsed obstacles)
};

/// Most probability-map cells a swarm's grid may have (a larger grid is refused before anything
/// is allocated).
inline constexpr double kMaxSearchCells = 1.0e7;

/// The position and information rules of the stage switch T1 → T2 (StageSwitch).
struct StageSwitchOptions {
  double stop_tolerance = 0.05;    ///< position: distance to φ⁻¹(C̄) counted as "reached", unit
  int stop_steps = 3;              ///< position: consecutive steps at the goal
  double stagnation_change = 0.05; ///< information: Σ|ΔTP| threshold over the window
  int stagnation_steps = 20;       ///< information: window length, steps
};

/// GoalMode::footprint's look at the goal.
struct FootprintOptions {
  double look_speed_fraction = 0.5;  ///< below this share of v_max a UAV within [d_x1, d_x2] of
                                     ///< its goal g yaws towards g
};

/// Everything that parameterises a search (a scenario file maps onto it). Lengths are in the
/// map's unit: km for planar km maps, m for metre and geographic maps (a scenario converts the
/// defaults, which are km, to its unit). Each switch (an enum) picks a part, and the options
/// struct beside it is that part's; compose() (composition.hpp) builds the parts.
struct SwarmParams {
  SensorParams sensor;                ///< field of view and detection model (Table 1)
  MapParams probability_map;          ///< each UAV's probability map: update rule, confirmation
                                      ///< looks, clear radius
  ControlParams control;              ///< gain, Δt, v_max, θ_max, safety margin
  double cell_size = 0.1;             ///< probability-map cell size over bbox(Q), unit
  int density_side = 0;               ///< density cells per side of Q̂ (≤ 0 = probability cells
                                      ///< along the longer side of bbox(Q)); a checkpoint is only
                                      ///< restored with side² ≤ max(64 × cells, 4096²)
  Quadrature quadrature = Quadrature::pushforward;  ///< how eq. 29 is summed over a cell
  double comm_range = 5.0;            ///< R_C: UAVs closer than this exchange maps, unit
  FusionRule fusion = FusionRule::observations;  ///< observation sharing or eq. 19-20
  PriorKind prior = PriorKind::paper; ///< targets.prior
  std::vector<Point2> target_means;   ///< μ_k of eq. 38, unit
  double sigma = 1.0;                 ///< σ of eq. 38, unit
  MotionParams motion;                ///< how the targets move (default: static)
  PredictionOptions prediction;       ///< when the maps are predicted (targets that move only)
  StageSwitch stage_switch = StageSwitch::position;  ///< T1→T2 rule
  StageSwitchOptions stage;           ///< its tolerances
  GoalMode goal = GoalMode::airframe; ///< which point is steered onto the goal
  FootprintOptions footprint;         ///< GoalMode::footprint's look at the goal
  GoalPick pick = GoalPick::centroid; ///< the Voronoi cell's centroid (paper) or greedy peak
  GreedyPeakGoal::Options greedy;     ///< GoalPick::greedy's hysteresis
  RouteMode route = RouteMode::direct;  ///< direct (paper) or around obstacles on a roadmap
  RoadmapRouting::Options roadmap;    ///< RouteMode::roadmap's margin and release distance
  GoalPlan plan = GoalPlan::voronoi;  ///< goals from the Voronoi cell (paper) or a belief-peak plan
  BeliefPeakGoal::Options peaks;      ///< GoalPlan::peaks's levels, separation and replanning
  CoveragePattern pattern = CoveragePattern::none;  ///< under the plan: what UAVs without a peak fly
  SpiralGoal::Options spiral;         ///< CoveragePattern::spiral's radius and chunk length
  std::uint64_t seed = 1;             ///< seed of the swarm's generator (built-in sensor)
};

}  // namespace diffeomap::runtime
