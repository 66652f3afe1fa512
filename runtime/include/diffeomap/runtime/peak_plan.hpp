#pragma once
/// @file peak_plan.hpp
/// The pieces of the belief-peak plan (SwarmParams::plan, GoalPlan::peaks): the uncleared peaks
/// of the swarm's fused target probability, and how a new set of peaks is matched with the
/// planned one (so that a peak that drifts by a few cells as the UAVs look at it keeps its UAV).
/// Lengths in the map's unit.

#include <cstdint>
#include <vector>

#include "diffeomap/runtime/probability_map.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// The swarm's current belief-peak plan: the peaks and which UAV visits which, in order.
struct PeakPlan {
  std::vector<Point2> peaks;            ///< peak cell centres, unit (in F)
  std::vector<std::vector<int>> tours;  ///< per UAV: indices into `peaks`, visiting order
  int planned_step = -1;                ///< step of the last (re)plan; −1: never planned
};

/// The peaks of the fused belief, highest first: free cells that no map has found or cleared,
/// whose TP averaged over `maps` (the fused TP) is at least `min_tp`, no lower than that of any
/// of their 8 neighbours (found or cleared neighbours count as lower), and the highest within
/// `separation` (greedy non-maximum suppression: a cell is a peak unless a higher peak lies
/// closer than `separation`; ties go to the lower cell index), at most `max_peaks` of them.
/// @param grid          the shared search grid's cells
/// @param fused         the fused TP per cell (fused_tp)
/// @param min_tp        smallest fused TP of a peak
/// @param separation smallest distance between two peaks, unit
/// @param max_peaks     most peaks returned (≥ 0)
/// @return peak cells
std::vector<std::int32_t> belief_peaks(const CellGrid& grid, const std::vector<double>& fused, double min_tp,
                                       double separation, int max_peaks);

/// The fused TP per cell of `grid`: TP averaged over `maps` (at least one), −1 where the cell is
/// blocked or some map has found or cleared it (no peak, and no obstacle to one). Computed once
/// per plan step and shared by belief_peaks and fused_top_tp.
std::vector<double> fused_tp(const SearchGrid& grid, const std::vector<ProbabilityMap>& maps);

/// The largest fused TP (fused_tp) of a free cell that no map has found or cleared: the
/// belief's current top, which belief_peaks can be given as a reference.
/// @return that TP, 0 when every free cell is found or cleared
double fused_top_tp(const std::vector<double>& fused);

/// Matches the planned peaks with freshly extracted ones: each planned peak, in its index order
/// (highest first when planned), takes the nearest fresh peak not yet taken within `radius`.
/// @return per planned peak the index of its fresh peak, −1 when none is left within the radius
std::vector<int> match_peaks(const std::vector<Point2>& planned, const std::vector<Point2>& fresh, double radius);

/// True when `match` (match_peaks of `fresh_count` fresh peaks) pairs every planned peak with a
/// fresh one and leaves no fresh peak over: the set of peaks is unchanged.
bool same_peaks(const std::vector<int>& match, std::size_t fresh_count);

}  // namespace diffeomap::runtime
