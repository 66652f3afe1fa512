#pragma once
/// @file motion.hpp
/// Kinematics shared by the baselines (the same speed and turn limits as the runtime's control
/// law) and the two baseline planners of Sec. 5.2.3: `sweep` (boustrophedon lanes as wide as the
/// field of view, split among the UAVs, detouring around obstacles) and `random` (random free
/// waypoints, re-picked on conflict). Both fly obstacle-free visibility-graph paths.

#include <deque>
#include <optional>
#include <random>
#include <vector>

#include "geometry.hpp"
#include "world.hpp"

namespace searchsim {

/// Speed and turn limits of every algorithm.
struct Limits {
  double speed = 0.1;     ///< v_max, unit per second
  double max_turn = 1.0;  ///< θ_max, radians per step
  double dt = 1.0;        ///< step, seconds
};

/// One step of a turn- and speed-limited UAV towards `goal`: the heading turns towards the goal by
/// at most θ_max, the UAV advances at most v_max·dt along the new heading (less when the goal is
/// near or still far off the heading), and the step is shortened until its segment is
/// obstacle-free (possibly to zero: a turn on the spot).
Pose2 steer(const Pose2& pose, const Point2& goal, const Limits& lim, const FreeSpace& free);

/// A UAV following a list of waypoints.
struct PathFollower {
  std::deque<Point2> waypoints;  ///< remaining waypoints, next first
  /// One step along the path; drops waypoints within half a step.
  Pose2 step(const Pose2& pose, const Limits& lim, const FreeSpace& free);
  /// True when no waypoint is left.
  bool done() const { return waypoints.empty(); }
};

/// Motion planner of a baseline: next poses from current poses.
class Mover {
 public:
  virtual ~Mover() = default;
  /// Next pose of every UAV.
  virtual std::vector<Pose2> step(const std::vector<Pose2>& poses) = 0;
  /// The cells the shared map declared this step, before step() (planners that care: the oracle).
  virtual void declared(const std::vector<int>& /*cells*/) {}
};

/// One free stretch of a sweep lane.
struct LaneRun {
  Point2 a, b;  ///< ends, in sweep order
};

/// Boustrophedon sweep: lanes parallel to the x axis spaced by the FoV width (2·d_y), cut by the
/// obstacles (ends pulled back by `margin`), grouped into one contiguous block of lanes per UAV
/// with equal free length, each block swept back and forth; connections and detours are
/// visibility-graph paths. A UAV that finishes its block sweeps it again.
class SweepMover final : public Mover {
 public:
  /// @param free free space; @param planner path planner; @param lim limits;
  /// @param lane_width lane spacing (FoV width); @param start initial poses (for block assignment)
  SweepMover(const FreeSpace& free, const PathPlanner& planner, const Limits& lim, double lane_width,
             double margin, const std::vector<Pose2>& start);
  std::vector<Pose2> step(const std::vector<Pose2>& poses) override;
  /// The lanes of UAV i, in sweep order (for tests and pictures).
  const std::vector<LaneRun>& plan(int i) const { return plans_[i]; }

 private:
  void refill(int i, const Point2& from);
  const FreeSpace& free_;
  const PathPlanner& planner_;
  Limits lim_;
  std::vector<std::vector<LaneRun>> plans_;
  std::vector<PathFollower> follow_;
  std::vector<int> pass_;
};

/// Random waypoints: each UAV flies to a random free point, re-picking when the point is closer
/// than `separation` to another UAV's waypoint or unreachable; a new one on arrival.
class RandomMover final : public Mover {
 public:
  RandomMover(const FreeSpace& free, const PathPlanner& planner, const Limits& lim, double margin,
              double separation, std::mt19937_64& rng, int uavs);
  std::vector<Pose2> step(const std::vector<Pose2>& poses) override;

 private:
  void pick(int i, const Point2& from);
  const FreeSpace& free_;
  const PathPlanner& planner_;
  Limits lim_;
  double margin_, separation_;
  std::mt19937_64& rng_;
  std::vector<Point2> goal_;
  std::vector<PathFollower> follow_;
  // Per UAV: the legs from where it last picked, kept while it stays there (a UAV that found no
  // reachable goal tries again from the same point every step).
  std::vector<std::optional<Departure>> departure_;
};

/// Free x-intervals of the horizontal line y = `y`, each shrunk by `margin` where it ends at an
/// obstacle, in increasing x.
std::vector<LaneRun> lane_runs(const FreeSpace& free, double y, double margin);

}  // namespace searchsim
