#pragma once
/// @file belief_peak_goal.hpp
/// An engineered goal source: the belief-peak plan (GoalPlan::peaks). The swarm's fused belief's
/// uncleared peaks are assigned to the UAVs by a min-makespan plan with visiting orders.
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "diffeomap/runtime/goal_source.hpp"
#include "diffeomap/runtime/makespan.hpp"
#include "diffeomap/runtime/peak_plan.hpp"
#include "diffeomap/runtime/routing.hpp"
#include "diffeomap/runtime/spiral_goal.hpp"

namespace diffeomap::runtime {

/// Where a UAV's goal comes from.
enum class GoalPlan : std::uint8_t {
  voronoi,  ///< default, the paper: from its own Voronoi cell (GoalPick)
  peaks,    ///< engineering option, the belief-peak plan: the swarm extracts the uncleared peaks
            ///< of its fused belief (belief_peaks: TP averaged over the UAVs' maps ≥ peaks.share ×
            ///< the prior's largest TP, at least peaks.separation apart, at most peaks.max_peaks)
            ///< and assigns them to the UAVs by a min-makespan plan with visiting orders
            ///< (makespan.hpp) over roadmap path lengths (straight lines without a roadmap); a
            ///< UAV's goal is its first planned peak (footprint stand-off, looks and confirmation
            ///< as for any goal). The plan is kept while the set of peaks is unchanged (each
            ///< planned peak still has a fresh one within peaks.separation, which it follows,
            ///< and no new one appeared); when it changes, or replan_s after the last plan, the
            ///< new min-makespan plan replaces the current one (its tours on the surviving
            ///< peaks, new peaks appended greedily) only if it is shorter by peaks.hysteresis,
            ///< so goals do not flip. A UAV without a planned peak falls back on GoalPick. The
            ///< plan is centralised over the maps of all UAVs (it assumes they are shared)
};

/// What the belief-peak plan (GoalPlan::peaks) counts as a peak: the level that a peak's fused TP
/// must reach is peaks.share × a reference TP.
enum class PeakReference : std::uint8_t {
  prior,      ///< default: the prior's largest TP. Once the peaks near the prior's means are
              ///< visited and cleared, the belief left around them (targets drawn σ away) lies
              ///< below that level, and the UAVs fall back on GoalPick
  exhausted,  ///< engineering option: the prior's largest TP while any peak reaches that level;
              ///< when none does, the current fused belief's largest uncleared TP, so the rings
              ///< around cleared discs become peaks and are planned like the first ones. Runs in
              ///< which some peak stays above the prior's level until the end plan as `prior`
};

/// The swarm extracts the uncleared peaks of its fused belief (belief_peaks: TP averaged over the
/// UAVs' maps ≥ share × a reference TP, at least separation apart, at most max_peaks) and assigns
/// them to the UAVs by a min-makespan plan with visiting orders (makespan.hpp) over the routing's
/// travel lengths; a UAV's goal is its first planned peak. The plan is kept while the set of
/// peaks is unchanged (each planned peak still has a fresh one within separation, which it
/// follows, and no new one appeared); when it changes, or replan_s after the last plan, the new
/// min-makespan plan replaces the current one (its tours on the surviving peaks, new peaks
/// appended greedily) only if it is shorter by hysteresis, so goals do not flip. A UAV without a
/// planned peak gets the pattern's goal (SpiralGoal) when there is one, else none (the next
/// source's). The plan is centralised over the maps of all UAVs (it assumes they are shared).
class BeliefPeakGoal final : public GoalSource {
 public:
  /// Options of the plan.
  struct Options {
    double share = 0.7;                        ///< a peak's fused TP is ≥ this × the reference (0..1]
    PeakReference reference = PeakReference::prior;  ///< the TP that `share` scales
    double separation = 1.0;                   ///< smallest distance between two peaks, and how
                                               ///< far a planned peak may drift and keep its UAV, unit
    int max_peaks = kMaxExactTargets;          ///< most peaks planned at once (the highest); beyond
                                               ///< kMaxExactTargets the plan is greedy
    double replan_s = 20.0;                    ///< replan at least this often, s (> 0)
    double hysteresis = 0.1;                   ///< a new plan replaces the current one only when
                                               ///< its makespan is shorter by this share [0, 1)
  };
  /// @param uav_count the swarm's UAV count
  /// @param routing   the travel lengths the plan's costs are measured on (shared with the swarm)
  /// @param pattern   what UAVs without a planned peak fly (null: nothing; the next source decides)
  BeliefPeakGoal(Options options, std::size_t uav_count, std::shared_ptr<const Routing> routing,
                 std::shared_ptr<SpiralGoal> pattern);

  /// Extracts the peaks and keeps, follows or replaces the plan; then updates the pattern.
  void update(const SearchContext& context) override;
  /// The UAV's first planned peak; without one, the pattern's goal.
  std::optional<Goal> goal(const SearchContext& context, int uav, const CellMoments& cell) const override;
  /// A copy with its own plan and its own copy of the pattern.
  std::shared_ptr<GoalSource> clone() const override;

  /// The current plan (never planned: planned_step −1).
  const PeakPlan& plan() const { return plan_; }
  /// Replaces the plan (checkpoints).
  void set_plan(PeakPlan plan) { plan_ = std::move(plan); }
  /// The pattern, or null.
  const SpiralGoal* pattern() const { return pattern_.get(); }
  /// The pattern, or null (checkpoints restore its tours).
  SpiralGoal* pattern() { return pattern_.get(); }

 private:
  std::vector<std::int32_t> peak_cells(const SearchContext& context) const;
  PeakPlan replan(const SearchContext& context, const std::vector<Point2>& fresh, const std::vector<int>& match) const;
  TourCosts costs(const SearchContext& context, const std::vector<Point2>& peaks) const;

  Options options_;
  std::shared_ptr<const Routing> routing_;
  std::shared_ptr<SpiralGoal> pattern_;
  PeakPlan plan_;
};

}  // namespace diffeomap::runtime
