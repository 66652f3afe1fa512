// Belief peaks and their matching (see peak_plan.hpp).
#include "diffeomap/runtime/peak_plan.hpp"

#include <algorithm>

#include "diffeomap/error.hpp"

namespace diffeomap::runtime {

namespace {

/// True when no 8-neighbour of cell (i, j) has a higher fused TP.
bool local_maximum(const CellGrid& grid, const std::vector<double>& fused, int i, int j) {
  const double v = fused[grid.index(i, j)];
  for (int dj = -1; dj <= 1; ++dj)
    for (int di = -1; di <= 1; ++di) {
      const int x = i + di, y = j + dj;
      if ((di || dj) && x >= 0 && y >= 0 && x < grid.nx && y < grid.ny && fused[grid.index(x, y)] > v) return false;
    }
  return true;
}

}  // namespace

std::vector<double> fused_tp(const SearchGrid& grid, const std::vector<ProbabilityMap>& maps) {
  DIFFEOMAP_ASSERT(!maps.empty(), "fused TP of no map");
  const int cells = grid.grid.cells();
  const double share = 1.0 / static_cast<double>(maps.size());
  constexpr std::uint8_t kGone = cell_flags::kFound | cell_flags::kCleared;
  std::vector<double> fused(static_cast<std::size_t>(cells), -1.0);
  for (std::int32_t c = 0; c < cells; ++c) {
    if (grid.blocked[c]) continue;
    double tp = 0.0;
    bool gone = false;
    for (const ProbabilityMap& m : maps) {
      gone = gone || (m.flags()[c] & kGone);
      tp += m.tp()[c];
    }
    if (!gone) fused[c] = tp * share;
  }
  return fused;
}

std::vector<std::int32_t> belief_peaks(const CellGrid& grid, const std::vector<double>& fused, double min_tp,
                                       double separation, int max_peaks) {
  DIFFEOMAP_ASSERT(fused.size() == static_cast<std::size_t>(grid.cells()), "one fused TP per cell");
  std::vector<std::pair<double, std::int32_t>> candidates;
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const std::int32_t c = grid.index(i, j);
      if (fused[c] >= min_tp && local_maximum(grid, fused, i, j)) candidates.emplace_back(fused[c], c);
    }
  std::sort(candidates.begin(), candidates.end(),
            [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
  std::vector<std::int32_t> peaks;
  std::vector<Point2> at;
  const double sep2 = separation * separation;
  for (const auto& [tp, c] : candidates) {
    if (static_cast<int>(peaks.size()) >= max_peaks) break;
    const Point2 p = grid.center(c);
    if (std::any_of(at.begin(), at.end(), [&](const Point2& q) { return (q - p).squaredNorm() < sep2; })) continue;
    peaks.push_back(c);
    at.push_back(p);
  }
  return peaks;
}

double fused_top_tp(const std::vector<double>& fused) {
  return std::max(0.0, fused.empty() ? 0.0 : *std::max_element(fused.begin(), fused.end()));
}

std::vector<int> match_peaks(const std::vector<Point2>& planned, const std::vector<Point2>& fresh, double radius) {
  std::vector<int> match(planned.size(), -1);
  std::vector<std::uint8_t> taken(fresh.size(), 0);
  for (size_t i = 0; i < planned.size(); ++i) {
    double best = radius;
    for (size_t j = 0; j < fresh.size(); ++j) {
      const double d = (fresh[j] - planned[i]).norm();
      if (!taken[j] && d <= best) best = d, match[i] = static_cast<int>(j);
    }
    if (match[i] >= 0) taken[static_cast<size_t>(match[i])] = 1;
  }
  return match;
}

bool same_peaks(const std::vector<int>& match, std::size_t fresh_count) {
  return match.size() == fresh_count && std::none_of(match.begin(), match.end(), [](int j) { return j < 0; });
}

}  // namespace diffeomap::runtime
