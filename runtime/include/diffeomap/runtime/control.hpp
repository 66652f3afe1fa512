#pragma once
/// @file control.hpp
/// The control law in the transformed domain (paper Sec. 4.2): ṗ = −k·Jφ(p)⁻¹·(φ(p) − C̄)
/// (eq. 31 written consistently, see search.md), its discretisation p_{k+1} = p_k + Δt·u_k
/// (eq. 33), the speed saturation (eq. 34), the turn limit (eq. 35-37), and the safety step that
/// keeps every segment p_k → p_{k+1} in the free space. Units: lengths in the map's unit (km for planar km maps, m for metre and geographic maps;
/// "unit" below), s, unit/s, radians.

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/free_space.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// Control parameters (Table 1 and Sec. 5.1 of the paper, units in the names).
struct ControlParams {
  double gain = 1.0;              ///< k of eq. 31, 1/s (k·Δt = 1: the linearised step reaches C̄)
  double dt_s = 1.0;              ///< Δt of eq. 33, s
  double v_max = 0.1;        ///< v_max of eq. 34 (100 m/s on km maps), unit/s
  double max_turn_rad = kPi / 3.0;  ///< θ_max of eq. 35-37, radians per step (60°)
  double clearance = 1e-4;     ///< safety margin δ kept between a trajectory and ∂F, unit
  int reaim_directions = 12;      ///< directions tried (within ±θ_max) when a step is blocked
};

/// v rotated counter-clockwise by `a` radians.
Vector2 rotate(const Vector2& v, double a);

/// The continuous control law ṗ = −k·Jφ(p)⁻¹·(φ(p) − C̄), unit/s.
/// @param jacobian Jφ(p) (must be invertible)
/// @param q        φ(p), in Q̂
/// @param goal     C̄, the centroid in Q̂
/// @param gain     k, 1/s
Vector2 control_velocity(const Matrix2& jacobian, const Point2& q, const Point2& goal, double gain);

/// Speed saturation, eq. 34: u if ‖u‖ ≤ v_max, else v_max·u/‖u‖.
Vector2 saturate_speed(const Vector2& u, double v_max);

/// Turn limit, eq. 35-37. With ψ the signed angle from the previous input u_prev to the desired
/// input u: returns u when |ψ| ≤ θ_max, else the previous direction rotated by sign(ψ)·θ_max
/// towards u, at the desired speed: R(±θ_max)·(u_prev/‖u_prev‖)·‖u‖ (a half turn ψ = ±π counts
/// as positive). Keeping ‖u‖ rather than ‖u_prev‖ lets a UAV slow down while it turns, so it can
/// settle on its centroid (the stage switch of eq. 8 needs that). When u_prev is zero (a stopped
/// UAV) the heading direction plays its role. A zero u is returned as is.
/// @param u        desired (saturated) input, unit/s
/// @param u_prev   previous input, unit/s
/// @param heading_rad current heading, radians from +x (used when u_prev is zero)
/// @param max_turn_rad θ_max, radians
Vector2 limit_turn(const Vector2& u, const Vector2& u_prev, double heading_rad, double max_turn_rad);

/// What the safety step did.
enum class SafetyAction : unsigned char {
  none,      ///< the step was free: taken unchanged
  shortened, ///< the step was cut or re-aimed within ±θ_max to keep clear of ∂F
  escaped,   ///< the UAV started closer than δ/2 to ∂F (placed there): it stepped out along the
             ///< boundary's inward normal (this may exceed the turn limit)
  blocked,   ///< no admissible move: the UAV stays where it is
};

/// Result of the safety step.
struct SafeMove {
  Point2 next{0.0, 0.0};                  ///< p_{k+1}
  SafetyAction action = SafetyAction::none; ///< what was done
};

/// The safety step: returns p_{k+1} such that the segment p_k → p_{k+1} lies in F.
/// A step is admissible when its segment keeps a distance ≥ δ/2 from every edge of ∂F (region
/// and obstacle edges) — a distance decision whose rounding error (≈1e-15·diam) is negligible
/// against δ, so it is exact in effect; with p_k ∈ F it implies the whole segment is in F.
/// If the desired step is not admissible, directions within ±θ_max of the previous direction are
/// tried (plus the desired one), each shortened by bisection to its longest admissible length, and
/// the endpoint nearest the desired endpoint wins; none ⇒ blocked (stay).
/// @param free      the free space (from the map)
/// @param p         current position p_k ∈ F
/// @param step      desired displacement Δt·u_k, unit
/// @param prev_dir  previous direction of motion (any length; zero = unconstrained)
/// @param max_turn_rad θ_max, radians
/// @param params    clearance δ and number of re-aim directions
SafeMove safety_step(const FreeSpace& free, const Point2& p, const Vector2& step,
                     const Vector2& prev_dir, double max_turn_rad, const ControlParams& params);

}  // namespace diffeomap::runtime
