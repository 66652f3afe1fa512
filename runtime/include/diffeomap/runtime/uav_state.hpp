#pragma once
/// @file uav_state.hpp
/// The state of one UAV, a target declaration and what one swarm step did.
/// Units: lengths in the map's unit (km for planar km maps, m for metre and geographic maps;
/// "unit" below), s, unit/s, radians.

#include <cstdint>
#include <vector>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/control.hpp"
#include "diffeomap/runtime/probability_map.hpp"

namespace diffeomap::runtime {

/// The state of one UAV.
struct UavState {
  Point2 position{0.0, 0.0};    ///< p, unit (must be in F)
  double heading_rad = 0.0;     ///< θ, radians from +x: the direction of the last motion, or
                                ///< where a UAV that hovers (held by the safety step, or in
                                ///< footprint mode looking at its goal) has yawed to
  Vector2 velocity{0.0, 0.0};   ///< last applied input u_{k−1}, unit/s
  Stage stage = Stage::T1;      ///< search stage
  int still_steps = 0;          ///< position rule: consecutive steps at the goal
  Point2 goal{0.0, 0.0};        ///< φ⁻¹(C̄) of the last step, unit (where the UAV is heading)
  Vector2 approach{0.0, 0.0};   ///< GoalMode::footprint: unit vector the goal is approached
                                ///< along (fixed within 2 d̄ of the goal; 0: not yet chosen)
  bool detour = false;          ///< RouteMode::roadmap: flying the roadmap instead of the law
  long goal_node = -1;          ///< GoalPick::greedy: the sample it is committed to (−1: none), a
                                ///< density node (pullback) or a table entry (pushforward)
  double cell_mass = 0.0;       ///< mass of its Voronoi cell at the last step
  std::vector<double> recent_change;  ///< information rule: Σ|ΔTP| of the last steps (ring)
};

/// A target declaration.
struct Declaration {
  int step = 0;                 ///< step index at which it was declared (0-based)
  int uav = 0;                  ///< declaring UAV
  std::int32_t cell = 0;        ///< probability-map cell
  Point2 position{0.0, 0.0};    ///< the cell centre, unit
};

/// What one step did.
struct StepReport {
  int step = 0;                          ///< index of the step just done (0-based)
  std::vector<Declaration> declared;     ///< new declarations (a cell is declared once per swarm)
  std::vector<SafetyAction> safety;      ///< per UAV: what the safety step did
  std::vector<int> neighbours;           ///< per UAV: number of neighbours within R_C
  std::vector<Segment2> moves;           ///< per UAV: the segment flown p_k → p_{k+1}, unit
};

}  // namespace diffeomap::runtime
