#pragma once
/// @file swarm_params.hpp
/// Everything that parameterises a Swarm (a scenario file maps onto it), and the switches that
/// pick the parts a swarm is composed of (composition.hpp builds the parts from them).
/// Units: km, s, km/s, radians (unless a name says _deg).

#include <cstdint>
#include <vector>

#include "diffeomap/runtime/control.hpp"
#include "diffeomap/runtime/makespan.hpp"
#include "diffeomap/runtime/probability_map.hpp"
#include "diffeomap/runtime/sensor.hpp"

namespace diffeomap::runtime {

/// When a UAV switches from stage T1 (γ = TP) to T2 (γ = I).
enum class StageSwitch : std::uint8_t {
  position,     ///< default, the paper: ‖p − φ⁻¹(C̄)‖ < stop_tolerance_km for stop_steps steps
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

/// How neighbours fuse their maps.
/// The default is `observations`: it scales (O(N·k·FoV) a step, against O(N·k·touched cells)) and
/// finds more targets in the simulator (docs/runtime.md has the numbers); `consensus` is the
/// paper's rule, kept for reproducing it.
enum class FusionRule : std::uint8_t {
  consensus,     ///< the paper's eq. 19-20: TP_i ← Σ_j ω_ij TP_j over the cells where the
                 ///< neighbourhood's maps differ (cost O(N·k·cells touched so far))
  observations,  ///< default: each UAV applies its neighbours' sensor outcomes of this step with
                 ///< the same Bayes update (decentralised Bayesian fusion) and merges their
                 ///< found-target lists; cost O(N·k·FoV), independent of how much was searched
};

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

/// Where a UAV's goal comes from.
enum class GoalPlan : std::uint8_t {
  voronoi,  ///< default, the paper: from its own Voronoi cell (GoalPick)
  peaks,    ///< engineering option, the belief-peak plan: the swarm extracts the uncleared peaks
            ///< of its fused belief (belief_peaks: TP averaged over the UAVs' maps ≥ peak_share ×
            ///< the prior's largest TP, at least peak_separation_km apart, at most plan_max_peaks)
            ///< and assigns them to the UAVs by a min-makespan plan with visiting orders
            ///< (makespan.hpp) over roadmap path lengths (straight lines without a roadmap); a
            ///< UAV's goal is its first planned peak (footprint stand-off, looks and confirmation
            ///< as for any goal). The plan is kept while the set of peaks is unchanged (each
            ///< planned peak still has a fresh one within peak_separation_km, which it follows,
            ///< and no new one appeared); when it changes, or replan_s after the last plan, the
            ///< new min-makespan plan replaces the current one (its tours on the surviving
            ///< peaks, new peaks appended greedily) only if it is shorter by plan_hysteresis,
            ///< so goals do not flip. A UAV without a planned peak falls back on GoalPick. The
            ///< plan is centralised over the maps of all UAVs (it assumes they are shared)
};

/// What the belief-peak plan (GoalPlan::peaks) counts as a peak: the level that a peak's fused TP
/// must reach is peak_share × a reference TP.
enum class PeakReference : std::uint8_t {
  prior,      ///< default: the prior's largest TP. Once the peaks near the prior's means are
              ///< visited and cleared, the belief left around them (targets drawn σ away) lies
              ///< below that level, and the UAVs fall back on GoalPick
  exhausted,  ///< engineering option: the prior's largest TP while any peak reaches that level;
              ///< when none does, the current fused belief's largest uncleared TP, so the rings
              ///< around cleared discs become peaks and are planned like the first ones. Runs in
              ///< which some peak stays above the prior's level until the end plan as `prior`
};

/// What a UAV without a planned peak flies under the belief-peak plan (GoalPlan::peaks).
enum class CoveragePattern : std::uint8_t {
  none,    ///< default: it falls back on GoalPick (its Voronoi cell)
  spiral,  ///< engineering option: spirals outward from each of the prior's means to
           ///< pattern_radius_sigma × σ, lanes one swath (2 d_y) apart, cut into chunks of
           ///< pattern_chunk_km of arc (coverage_pattern.hpp). Each UAV holds one chunk until no
           ///< map has a point of it left unobserved (kept while a peak diverts it); a UAV
           ///< without one takes, best pair first, the open chunk with the most unseen fused TP
           ///< (expected detections) per step of travel plus flight. A UAV without a planned peak
           ///< flies at v_max towards its chunk's first point whose cell no map has observed
           ///< (pattern_goal), on the roadmap when it is hidden. Peaks (the means, and candidates
           ///< lifted by positive looks) come first; once none reaches the prior's level, the
           ///< highest looked-at cell of the discs at the means is one more while its fused TP is
           ///< at least half the prior's top (a mean target whose looks were mixed)
};

/// How a UAV heads for a goal hidden behind an obstacle.
enum class RouteMode : std::uint8_t {
  direct,   ///< default, the paper: the control law towards the goal, whatever lies between
  roadmap,  ///< engineering option: a UAV whose goal is hidden behind an obstacle, or whose last
            ///< step the safety step had to cut (pressed against a wall), detours: it flies at
            ///< full speed, in F, towards the farthest visible vertex of the shortest path on a
            ///< visibility roadmap (the goal itself once in sight), until the goal is in sight
            ///< and closer than route_release_km; then the control law resumes (roadmap.hpp
            ///< says why the law alone gets stuck)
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

/// Everything that parameterises a search (a scenario file maps onto it).
struct SwarmParams {
  SensorParams sensor;                ///< field of view and detection model (Table 1)
  MapParams probability_map;          ///< each UAV's probability map: update rule, confirmation
                                      ///< looks, clear radius
  ControlParams control;              ///< gain, Δt, v_max, θ_max, safety margin
  double cell_km = 0.1;               ///< probability-map cell size over bbox(Q), km
  int density_side = 0;               ///< density cells per side of Q̂ (≤ 0 = probability cells
                                      ///< along the longer side of bbox(Q)); a checkpoint is only
                                      ///< restored with side² ≤ max(64 × cells, 4096²)
  Quadrature quadrature = Quadrature::pushforward;  ///< how eq. 29 is summed over a cell
  double comm_range_km = 5.0;         ///< R_C: UAVs closer than this exchange maps and positions
  FusionRule fusion = FusionRule::observations;  ///< observation sharing or eq. 19-20
  PriorKind prior = PriorKind::paper; ///< targets.prior
  std::vector<Point2> target_means;   ///< μ_k of eq. 38, km
  double sigma_km = 1.0;              ///< σ of eq. 38, km
  StageSwitch stage_switch = StageSwitch::position;  ///< T1→T2 rule
  double stop_tolerance_km = 0.05;    ///< position rule: distance to φ⁻¹(C̄) counted as "reached"
  int stop_steps = 3;                 ///< position rule: consecutive steps at the goal
  double stagnation_change = 0.05;    ///< information rule: Σ|ΔTP| threshold over the window
  int stagnation_steps = 20;          ///< information rule: window length, steps
  GoalMode goal = GoalMode::airframe; ///< which point is steered onto the centroid
  double look_speed_fraction = 0.5;   ///< footprint mode: below this share of v_max a UAV within
                                      ///< [d_x1, d_x2] of its goal g yaws towards g
  GoalPick pick = GoalPick::centroid; ///< centroid (paper) or greedy goal in Q̂
  double commit_ratio = 1.0;          ///< greedy: keep the goal while γ(goal) ≥ this × peak γ
                                      ///< (1: move on only to a strictly higher peak)
  RouteMode route = RouteMode::direct;  ///< direct (paper) or around obstacles on a roadmap
  double route_margin_km = 0.1;       ///< roadmap: how far its nodes sit off the boundary, km
  double route_release_km = 1.0;      ///< roadmap: a detour ends this close to a visible goal, km
  GoalPlan plan = GoalPlan::voronoi;  ///< goals from the Voronoi cell (paper) or a belief-peak plan
  double peak_share = 0.7;            ///< peaks: a peak's fused TP is ≥ this × the prior's largest
                                      ///< TP (0..1]
  PeakReference peak_reference = PeakReference::prior;  ///< peaks: the TP that peak_share scales
  double peak_separation_km = 1.0;    ///< peaks: smallest distance between two peaks, and how far
                                      ///< a planned peak may drift and keep its UAV, km
  int plan_max_peaks = kMaxExactTargets;  ///< peaks: most peaks planned at once (the highest);
                                          ///< beyond kMaxExactTargets the plan is greedy
  double replan_s = 20.0;             ///< peaks: replan at least this often, s (> 0)
  double plan_hysteresis = 0.1;       ///< peaks: a new plan replaces the current one only when its
                                      ///< makespan is shorter by this share [0, 1)
  CoveragePattern pattern = CoveragePattern::none;  ///< peaks: what UAVs without a planned peak fly
  double pattern_radius_sigma = 1.5;  ///< spiral: its radius around each mean, in σ (> 0)
  double pattern_chunk_km = 5.0;      ///< spiral: arc length of one assigned chunk, km (> 0)
  std::uint64_t seed = 1;             ///< seed of the swarm's generator (built-in sensor)
};

}  // namespace diffeomap::runtime
