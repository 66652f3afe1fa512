#pragma once
/// @file explain.hpp
/// `searchsim run --explain`: why a run went as it did, per UAV. The run loop feeds every step to
/// an ExplainRecorder; its Explanation counts
///  - goal switches: steps at which the UAV's goal jumped farther than kGoalSwitchReaches far
///    reaches of the field of view (the goal drifts a little every step as the centroid moves; a
///    jump is a new peak). Only algorithms that report goals (the cooperative search) have them;
///  - steps held by the safety step (no admissible move: the UAV stayed) and steps it shortened or
///    re-aimed;
///  - detour steps (flying the roadmap instead of the control law) and detours begun;
///  - time near an undeclared target: steps at which the UAV was within the field of view's far
///    reach hypot(d_x2, d_y) (≈ 285 m in Table 1, in the scenario's unit) of a target not yet
///    declared, and of those the steps at which that target's cell was in its field of view;
///  - where the goals go: the mean distance from the UAV's goal to the nearest undeclared target,
///    and the time the goal's cell was in the UAV's field of view (a UAV whose sensor never looks
///    at its goal cannot confirm or refute it).
/// And per target: when it was declared, the closest any UAV came while it was undeclared, and
/// how often its cell was in some field of view while undeclared.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "world.hpp"

namespace searchsim {

/// A goal jump longer than this many far reaches counts as a goal switch.
inline constexpr double kGoalSwitchReaches = 4.0;

/// What an algorithm tells about one UAV's step (the cooperative search; the baselines leave it).
struct UavStepNote {
  std::optional<Point2> goal;  ///< where the UAV is heading (environment unit); none: not reported
  bool held = false;           ///< the safety step found no admissible move: the UAV stayed
  bool shortened = false;      ///< the safety step cut or re-aimed the step (or stepped out)
  bool detour = false;         ///< flying the roadmap instead of the control law
};

/// The per-UAV tallies of a run.
struct UavExplanation {
  int goal_switches = 0;         ///< goal jumps farther than kGoalSwitchReaches far reaches
  int held_steps = 0;            ///< steps the safety step held the UAV in place
  int shortened_steps = 0;       ///< steps the safety step shortened or re-aimed
  int detour_steps = 0;          ///< steps on a roadmap detour
  int detours = 0;               ///< detours begun
  double near_undeclared_s = 0;  ///< time within far reach of an undeclared target, s
  double near_in_view_s = 0;     ///< of that time, with that target's cell in the field of view, s
  int goal_steps = 0;            ///< steps with a reported goal while some target was undeclared
  double mean_goal_to_target = -1.0;  ///< over those steps: goal to nearest undeclared target (unit; −1: none)
  double goal_in_view_s = 0;     ///< of those steps, the time the goal's cell was in the UAV's field of view, s
};

/// The per-target tallies of a run.
struct TargetExplanation {
  std::optional<double> declared_s;  ///< when it was declared (none: never)
  double closest_undeclared = -1.0;  ///< closest approach of any UAV while undeclared (unit; −1: none)
  int looks_undeclared = 0;          ///< fields of view holding its cell while undeclared
};

/// Why a run went as it did.
struct Explanation {
  double near_distance = 0.0;          ///< the "near" radius: far reach of the field of view (unit)
  double goal_switch_distance = 0.0;   ///< goal jumps longer than this are switches (unit)
  bool goals_reported = false;         ///< the algorithm reported goals (goal switches meaningful)
  std::vector<UavExplanation> uavs;    ///< per UAV
  std::vector<TargetExplanation> targets;  ///< per target
};

/// Accumulates an Explanation step by step.
class ExplainRecorder {
 public:
  /// @param far_reach the field of view's far reach (unit); @param dt_s the step;
  /// @param uavs UAVs; @param targets true target positions; @param target_cells their cells;
  /// @param grid the probability-map grid (the cell of a goal)
  ExplainRecorder(double far_reach, double dt_s, int uavs, std::vector<Point2> targets, std::vector<int> target_cells,
                  diffeomap::runtime::CellGrid grid);
  /// One step: the poses sensed from, what each UAV saw, the algorithm's notes (may be empty), and
  /// the found times after this step's declarations (NaN: not found).
  void record(double t_s, const std::vector<Pose2>& poses, const std::vector<Reading>& readings,
              const std::vector<UavStepNote>& notes, const std::vector<double>& found_time_s);
  /// Targets that move: where they are from the next step on, and their cells.
  void move_targets(std::vector<Point2> targets, std::vector<int> cells) {
    targets_ = std::move(targets);
    target_cells_ = std::move(cells);
  }
  /// The tallies so far.
  const Explanation& result() const { return e_; }

 private:
  void record_goal(UavExplanation& u, const Point2& goal, const Reading* reading, double t_s,
                   const std::vector<double>& found_time_s) const;

  diffeomap::runtime::CellGrid grid_;
  double dt_s_;
  std::vector<Point2> targets_;
  std::vector<int> target_cells_;
  std::vector<std::optional<Point2>> last_goal_;
  std::vector<bool> last_detour_;
  Explanation e_;
};

/// The explanation as JSON: {"near_distance", "goal_switch_distance", "goals_reported",
/// "uavs": [{...UavExplanation fields}], "targets": [{...TargetExplanation fields}]}.
nlohmann::json explanation_json(const Explanation& e);

/// The explanation as a readable table (two tables: UAVs, targets).
std::string explanation_table(const Explanation& e);

}  // namespace searchsim
