#pragma once
/// @file makespan.hpp
/// The min-makespan assignment of visits to UAVs with a visiting order per UAV: which UAV visits
/// which point, in which order, so that the last UAV is done as early as possible. searchsim's
/// lower bound and oracle (samples/searchsim/bounds.hpp, oracle.hpp) solve it over the true
/// targets; the engineered swarm's belief-peak plan (swarm.hpp, GoalPlan::peaks) over the peaks
/// of its fused map. Costs are in steps (any unit works, as long as all costs share it).

#include <vector>

namespace diffeomap::runtime {

/// Most visits for which the assignment is solved exactly (brute force over orders, then a subset
/// DP over UAVs); beyond it the plan is greedy.
inline constexpr int kMaxExactTargets = 8;

/// Costs of visiting targets, in steps (whole numbers stored as doubles; +inf: impossible).
struct TourCosts {
  std::vector<std::vector<double>> from_start;  ///< [uav][target]: steps from the UAV's start
  std::vector<std::vector<double>> between;     ///< [target][target]: steps from one to the next
  std::vector<double> declare;                  ///< [target]: steps after its arrival until declared
};

/// An assignment of targets to UAVs with a visiting order.
struct MakespanPlan {
  double makespan = 0.0;                ///< steps until the last UAV has declared its last target
  std::vector<std::vector<int>> tours;  ///< per UAV: target indices in visiting order
};

/// The finishing time of one UAV's tour: arrival a_i = max(a_{i−1} + between, from_start) (the
/// direct leg from the start is a bound too), finishing time max_i (a_i + declare_i); 0 for an
/// empty tour. Steps.
double tour_makespan(const TourCosts& costs, int uav, const std::vector<int>& tour);

/// The longest tour_makespan of a plan's tours (its makespan), steps; 0 without tours.
double plan_makespan(const TourCosts& costs, const std::vector<std::vector<int>>& tours);

/// The assignment and orders minimising the longest tour_makespan: exact (every order of every
/// subset, then a subset DP over the UAVs) for at most kMaxExactTargets targets; otherwise each
/// target in turn is appended to the tour it lengthens least (a heuristic: `makespan` is then
/// that plan's, not a minimum).
/// @pre at least one UAV
MakespanPlan min_makespan(const TourCosts& costs);

/// Appends each of `targets`, in turn, to the tour of `tours` whose tour_makespan it raises
/// least (ties: the lower UAV index); returns the plan with its makespan. min_makespan's greedy
/// plan is this from empty tours; the belief-peak plan extends its current tours with new peaks.
/// @pre tours.size() == costs.from_start.size() ≥ 1
MakespanPlan extend_greedily(const TourCosts& costs, std::vector<std::vector<int>> tours,
                             const std::vector<int>& targets);

}  // namespace diffeomap::runtime
