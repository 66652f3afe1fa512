#pragma once
/// @file bounds.hpp
/// Floors under Table 2's numbers (issue 14): a lower bound on the time to find all targets that
/// holds for any algorithm under the simulator's rules, the expected number of targets a swarm
/// can at best sweep within the horizon when targets are sampled, and the min-makespan
/// assignment of targets to UAVs (diffeomap/runtime/makespan.hpp) that both the bound and the
/// oracle (oracle.hpp) solve.
///
/// The time bound, per run (docs/results.md, "Bounds"), relaxes the rules only in ways that make
/// it smaller:
///  - legs are straight lines at v_max through obstacles, with no turn limit;
///  - a target's cell counts as covered as soon as the UAV is within the field of view's far
///    reach R = hypot(d_x2, d_y) of the cell centre (every pose that covers the centre is within R;
///    the near edge d_x1 and the heading are ignored), so a leg from target a to target b is at
///    least |a − b| − 2R and the first leg |start − a| − R;
///  - the declaration rule is the paper's (TP > P_max, no confirmation looks), every look at the
///    cell is taken with the largest likelihood ratio the sensor allows within [d_x1, R], and
///    the U UAVs may all look at it in the same step: n looks from the cell's prior then need
///    ⌈n/U⌉ − 1 steps after the first (0 steps for the `fov` update rule, whose normalised
///    posterior has no per-cell ratio to bound);
///  - times are whole steps: k_b − k_a ≥ ⌈leg / (v_max·dt)⌉.
/// A target whose cell is blocked or outside the grid can never be declared: no finite bound.

#include <optional>
#include <vector>

#include "diffeomap/runtime/makespan.hpp"
#include "sim.hpp"

namespace searchsim {

// The min-makespan assignment lives in the runtime (makespan.hpp), which the engineered swarm's
// belief-peak plan shares; the bound and the oracle use it under these names.
using diffeomap::runtime::kMaxExactTargets;
using diffeomap::runtime::MakespanPlan;
using diffeomap::runtime::min_makespan;
using diffeomap::runtime::tour_makespan;
using diffeomap::runtime::TourCosts;

/// The field of view's far reach hypot(d_x2, d_y): no pose farther than this from a point has
/// it in view (environment unit).
double fov_far_reach(const diffeomap::runtime::FovShape& fov);

/// Positive looks the paper's rule needs to declare a cell of prior `prior_tp` (TP > P_max), each
/// with the largest likelihood ratio the sensor gives between distances d_x1 and far reach
/// (at least 1: a declaration happens at a look); nullopt when no sequence of looks can.
std::optional<int> declaration_looks(double prior_tp, const diffeomap::runtime::SensorParams& sensor,
                                     const diffeomap::runtime::FovShape& fov);

/// The lower bound on the time to find every target of a run, seconds (see the file comment);
/// nullopt when some target can never be declared. Targets that move (GroundTruth::paths): every
/// leg is shortened further to the closest the two ends' trajectories ever come (each target
/// replaced by the point of its whole path nearest to the other end, whatever the time), and no
/// declaration look is counted (the predicted map can lift a cell above its prior).
std::optional<double> time_bound_s(const World& world, const GroundTruth& truth);

/// (Targets that move: the coverage bound still takes the targets' static distribution.)
/// The coverage bound of a run with sampled targets: the expected number of targets inside the
/// `swept_area` (unit²) free cells of highest density, the density being Σ_k of N(μ_k, σ²)'s mass
/// per free cell normalised over the free cells (the truth's distribution restricted to F). The
/// area is a whole number of cells plus a fraction of the next.
double expected_targets_in_best_area(const World& world, const std::vector<Point2>& means, double swept_area);

/// The area the swarm sweeps by the horizon flying straight without overlap, as issue 14 defines
/// it: swath 2d_y × v_max × horizon × U, unit². (Not a strict maximum: a UAV turning on the spot
/// sees a new footprint each step; such turning never searches more in practice.)
double sweepable_area(const World& world, double horizon_s);

/// expected_targets_in_best_area of sweepable_area, for a scenario whose targets are sampled
/// (targets.truth "sampled"); nullopt otherwise.
std::optional<double> coverage_bound(const World& world, const GroundTruth& truth, double horizon_s);

}  // namespace searchsim
