#include "diffeomap/runtime/routing.hpp"

#include <cmath>
#include <limits>

namespace diffeomap::runtime {

namespace {
/// `lengths` (unit) with every entry no path was found for replaced by the straight line.
std::vector<std::vector<double>> straight_where_missing(std::vector<std::vector<double>> lengths,
                                                        const std::vector<Point2>& from,
                                                        const std::vector<Point2>& to) {
  for (std::size_t i = 0; i < from.size(); ++i)
    for (std::size_t j = 0; j < to.size(); ++j)
      if (!std::isfinite(lengths[i][j])) lengths[i][j] = (to[j] - from[i]).norm();
  return lengths;
}
}  // namespace

Route StraightRouting::route(const UavState& u, const Point2&, const Vector2& law_velocity, double) const {
  return Route{law_velocity, u.detour};
}

std::vector<std::vector<double>> StraightRouting::travel_lengths(const std::vector<Point2>& from,
                                                                 const std::vector<Point2>& to) const {
  const double none = std::numeric_limits<double>::infinity();
  return straight_where_missing(std::vector<std::vector<double>>(from.size(), std::vector<double>(to.size(), none)),
                                from, to);
}

RoadmapRouting::RoadmapRouting(std::shared_ptr<const FreeSpace> free, Options options, double clearance)
    : free_(std::move(free)), options_(options), roadmap_(*free_, options.margin, clearance) {}

Route RoadmapRouting::route(const UavState& u, const Point2& aim, const Vector2& law_velocity, double v_max) const {
  const bool hidden = !roadmap_.visible(u.position, aim);
  Route r{law_velocity, u.detour};
  if (hidden) r.detour = true;
  else if ((aim - u.position).norm() < options_.release) r.detour = false;
  if (r.detour) {
    // In sight, the aim itself (what waypoint() would return after testing it again).
    const Point2 w = hidden ? roadmap_.waypoint(u.position, aim) : aim;
    const Vector2 leg = w - u.position;
    if (leg.norm() > 0.0) r.desired = v_max * leg.normalized();
  }
  return r;
}

std::vector<std::vector<double>> RoadmapRouting::travel_lengths(const std::vector<Point2>& from,
                                                                const std::vector<Point2>& to) const {
  return straight_where_missing(roadmap_.path_lengths(from, to), from, to);
}

}  // namespace diffeomap::runtime
