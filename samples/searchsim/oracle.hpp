#pragma once
/// @file oracle.hpp
/// The oracle of Table 2 (issue 14): it knows where the targets are and flies a min-makespan
/// assignment of them to the UAVs (bounds.hpp's min_makespan on obstacle-free path lengths),
/// each UAV straight at its next target's cell along the baselines' visibility-graph paths, with
/// the baselines' kinematics, shared map and declaration rule (TP > P_max), judged by the same
/// referee. It passes over a target (the field of view sees a cell 73-273 m ahead, so the cell
/// passes through it on the approach); when the cell is still undeclared on arrival it flies out
/// to a free point a few footprints away and comes back. A UAV whose tour is done helps with the
/// nearest undeclared target. It is a good plan, not an optimum: the lower bound is the floor.
/// Targets that move (GroundTruth::paths): the oracle knows their trajectories; its plan is made
/// on their start, and each step it aims at where its target will be when it gets there (the
/// straight-line time at v_max), flying a new path whenever that point leaves the cell it aimed at.

#include <memory>
#include <vector>

#include "bounds.hpp"
#include "motion.hpp"
#include "sim.hpp"

namespace searchsim {

/// The oracle's motion planner.
class OracleMover final : public Mover {
 public:
  /// @param world the world (free space, planner, limits, grid); @param truth the run's truth
  /// (targets that move: read at every step, so it must outlive the mover)
  OracleMover(const World& world, const GroundTruth& truth);
  std::vector<Pose2> step(const std::vector<Pose2>& poses) override;
  void declared(const std::vector<int>& cells) override;
  /// The planned visiting order of UAV i (target indices; for tests).
  const std::vector<int>& tour(int i) const { return tours_[i]; }

 private:
  /// The tour costs the plan minimises: path lengths at v_max in steps, one step to declare.
  TourCosts costs(const GroundTruth& truth) const;
  /// The UAV's current target, or −1 when every target is declared.
  int current_target(int uav, const Point2& at);
  /// The world's path from a to b, else the fallback planner's (passages narrower than twice the
  /// world's margin), else nullopt.
  std::optional<std::vector<Point2>> path(const Point2& a, const Point2& b) const;
  /// Waypoints of UAV `uav` from `at` to target `j` (a straight leg when no planner has a path).
  void head_for(int uav, const Point2& at, int j);
  /// Waypoints out to a free point a few footprints from target j and back, for another look.
  void go_round(int uav, const Pose2& pose, int j);
  /// Targets that move: their cells now, and the aim of UAV `uav` at its target j (the target's
  /// position when the UAV can reach it). True when that aim left the cell the UAV flies to.
  void follow_moving_targets();
  bool intercept(int uav, const Point2& at, int j);

  const World& world_;
  std::vector<Point2> aim_;              // per target: its cell centre
  std::vector<int> cell_;                // per target: its cell
  std::vector<std::uint8_t> done_;       // per target: declared
  std::vector<std::vector<int>> tours_;  // per UAV: the planned order
  std::vector<size_t> next_;             // per UAV: index of its current target in its tour
  std::vector<int> heading_for_;         // per UAV: the target its waypoints lead to (−1: none)
  std::vector<PathFollower> follow_;
  const GroundTruth& truth_;               // moving targets: their paths (GroundTruth::targets_at)
  int step_ = 0;                           // steps flown
  std::vector<int> aimed_cell_;            // per UAV: the cell its waypoints lead to
};

}  // namespace searchsim
