#include "diffeomap/runtime/spiral_goal.hpp"

#include <algorithm>

#include "diffeomap/runtime/peak_plan.hpp"
#include "diffeomap/runtime/swarm_params.hpp"

namespace diffeomap::runtime {

namespace {
// The looked-at peak is planned only while its fused TP is at least this share of the prior's
// top: a cell looked at and seen empty sinks to about a fifth of its prior, so what passes has had
// a positive look.
constexpr double kLookedPeakFloor = 0.5;

bool observed_by_some(const std::vector<ProbabilityMap>& maps, std::size_t cell) {
  return std::any_of(maps.begin(), maps.end(),
                     [cell](const ProbabilityMap& m) { return (m.flags()[cell] & cell_flags::kObserved) != 0; });
}
}  // namespace

SpiralGoal::SpiralGoal(Options options, const SearchContext& context) {
  const FreeSpace& free = context.transform.free_space();
  const CellGrid& grid = context.grid.grid;
  const auto in_free = [&](const Point2& p) {
    const std::optional<std::int32_t> c = grid.cell_of(p);
    return c && !context.grid.blocked[*c] && free.contains(p);
  };
  SpiralShape shape;
  shape.radius = options.radius_sigma * context.params.sigma;
  shape.lane_width = 2.0 * context.fov.dy;
  shape.spacing = kSpacingCells * context.params.cell_size;
  shape.chunk_length = options.chunk_length;
  chunks_ = spiral_chunks(context.params.target_means, shape, in_free);
  for (const PatternChunk& chunk : chunks_) {
    std::vector<std::int32_t> cells;
    for (const Point2& p : chunk.points) cells.push_back(*grid.cell_of(p));
    chunk_cells_.push_back(std::move(cells));
  }
  tours_.assign(context.uavs.size(), {});
}

bool SpiralGoal::seen(const SearchContext& context, int chunk, std::size_t k) const {
  return observed_by_some(context.maps, static_cast<std::size_t>(chunk_cells_[static_cast<std::size_t>(chunk)][k]));
}

bool SpiralGoal::exhausted(const SearchContext& context, int chunk) const {
  const std::size_t n = chunks_[static_cast<std::size_t>(chunk)].points.size();
  for (std::size_t k = 0; k < n; ++k)
    if (!seen(context, chunk, k)) return false;
  return true;
}

std::optional<Goal> SpiralGoal::goal(const SearchContext& context, int uav, const CellMoments&) const {
  const std::vector<int>& tour = tours_[static_cast<std::size_t>(uav)];
  if (chunks_.empty() || tour.empty()) return std::nullopt;
  const int j = tour.front();
  const UavState& u = context.uavs[static_cast<std::size_t>(uav)];
  const std::vector<Point2>& points = chunks_[static_cast<std::size_t>(j)].points;
  const auto k = pattern_goal(points, [&](std::size_t point) { return seen(context, j, point); }, u.position, u.heading_rad,
                              context.fov.dx2);
  if (!k) return std::nullopt;
  Goal g;
  g.approach = Goal::Approach::fly;
  g.p = points[*k];
  g.q = points[*k];
  return g;
}

std::vector<SpiralGoal::OpenChunk> SpiralGoal::open_chunks(const SearchContext& context) const {
  const ControlParams& cp = context.params.control;
  const double step_km = cp.v_max * cp.dt_s;
  const double share = 1.0 / static_cast<double>(context.maps.size());
  std::vector<OpenChunk> open;
  for (int j = 0; j < static_cast<int>(chunks_.size()); ++j) {
    const std::vector<Point2>& points = chunks_[static_cast<std::size_t>(j)].points;
    OpenChunk o{j, {}, 0.0, 0.0};
    int unseen = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
      if (seen(context, j, k)) continue;
      if (unseen++ == 0) o.first = points[k];
      const std::int32_t c = chunk_cells_[static_cast<std::size_t>(j)][k];
      for (const ProbabilityMap& m : context.maps) o.mass += share * m.tp()[c];
    }
    if (unseen == 0) continue;
    o.arc_steps = unseen * kSpacingCells * context.params.cell_size / step_km;
    open.push_back(o);
  }
  return open;
}

std::vector<std::vector<int>> SpiralGoal::assign(const SearchContext& context) const {
  const ControlParams& cp = context.params.control;
  const double step_km = cp.v_max * cp.dt_s;
  const std::vector<OpenChunk> open = open_chunks(context);
  std::vector<std::vector<int>> tours(context.uavs.size());
  std::vector<std::uint8_t> taken(open.size(), 0);
  // Every UAV keeps the chunk it flies (or was flying before a peak took it) while it is open.
  for (std::size_t u = 0; u < tours.size(); ++u) {
    if (tours_[u].empty()) continue;
    for (std::size_t j = 0; j < open.size(); ++j)
      if (open[j].chunk == tours_[u].front() && !taken[j]) {
        taken[j] = 1;
        tours[u].push_back(open[j].chunk);
      }
  }
  // The others, best pair first: the chunk whose unseen belief mass per step of travel and
  // flight is largest.
  for (;;) {
    double best_rate = 0.0;
    std::size_t best_u = tours.size(), best_j = open.size();
    for (std::size_t u = 0; u < tours.size(); ++u) {
      if (!tours[u].empty()) continue;
      for (std::size_t j = 0; j < open.size(); ++j) {
        if (taken[j]) continue;
        const double travel = (open[j].first - context.uavs[u].position).norm() / step_km;
        const double rate = open[j].mass / (travel + open[j].arc_steps);
        if (rate > best_rate) best_rate = rate, best_u = u, best_j = j;
      }
    }
    if (best_u == tours.size()) break;
    taken[best_j] = 1;
    tours[best_u].push_back(open[best_j].chunk);
  }
  return tours;
}

void SpiralGoal::update(const SearchContext& context) {
  if (chunks_.empty()) return;
  bool starved = false;
  for (std::vector<int>& tour : tours_) {
    tour.erase(std::remove_if(tour.begin(), tour.end(), [&](int j) { return exhausted(context, j); }), tour.end());
    starved = starved || tour.empty();
  }
  if (starved) tours_ = assign(context);
}

std::vector<std::int32_t> SpiralGoal::looked_peak(const SearchContext& context, const std::vector<double>& fused,
                                                  double share, double separation) const {
  const double level_tp = share * context.prior_peak_tp;
  std::vector<double> looked(fused.size(), -1.0);
  for (std::size_t c = 0; c < fused.size(); ++c)
    if (fused[c] >= 0.0 && context.grid.prior[c] >= level_tp && observed_by_some(context.maps, c)) looked[c] = fused[c];
  const double top = fused_top_tp(looked);
  if (!(top >= kLookedPeakFloor * context.prior_peak_tp)) return {};
  return belief_peaks(context.grid.grid, looked, share * top, separation, 1);
}

bool SpiralGoal::set_tours(std::vector<std::vector<int>> tours) {
  if (tours.size() != tours_.size()) return false;
  for (const std::vector<int>& t : tours)
    for (int j : t)
      if (j < 0 || static_cast<std::size_t>(j) >= chunks_.size()) return false;
  tours_ = std::move(tours);
  return true;
}

}  // namespace diffeomap::runtime
