// Spiral coverage chunks and the point a UAV flies to (see coverage_pattern.hpp).
#include "diffeomap/runtime/coverage_pattern.hpp"

#include <algorithm>
#include <cmath>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"

namespace diffeomap::runtime {

namespace {

/// cos 60°: points more than 60° off the heading and within the blind radius are skipped for now.
constexpr double kBlindCos = 0.5;

/// The points of one spiral around `mean`, spacing of arc apart, each tagged with its arc
/// length from the spiral's start (unit); points outside F dropped.
std::vector<std::pair<double, Point2>> spiral_points(const Point2& mean, const SpiralShape& s,
                                                     const std::function<bool(const Point2&)>& in_free) {
  const double b = s.lane_width / (2.0 * kPi);  // r = b θ
  std::vector<std::pair<double, Point2>> out;
  double theta = 0.0, arc = 0.0;  // from the mean itself, so the core lies within half a lane too
  while (b * theta <= s.radius) {
    const double r = b * theta;
    const Point2 p = mean + r * Vector2(std::cos(theta), std::sin(theta));
    if (in_free(p)) out.emplace_back(arc, p);
    // ds = √(r² + b²) dθ, with r taken half a step on (the step from r alone overshoots near the mean).
    double dtheta = s.spacing / std::hypot(r, b);
    dtheta = s.spacing / std::hypot(b * (theta + 0.5 * dtheta), b);
    theta += dtheta;
    arc += s.spacing;
  }
  return out;
}

}  // namespace

std::vector<PatternChunk> spiral_chunks(const std::vector<Point2>& means, const SpiralShape& shape,
                                        const std::function<bool(const Point2&)>& in_free) {
  DIFFEOMAP_ASSERT(shape.lane_width > 0.0 && shape.spacing > 0.0 && shape.chunk_length > 0.0,
                   "spiral lanes, point spacing and chunks must be positive");
  std::vector<std::vector<PatternChunk>> per_mean(means.size());
  std::size_t rings = 0;
  for (std::size_t k = 0; k < means.size(); ++k) {
    for (const auto& [arc, p] : spiral_points(means[k], shape, in_free)) {
      const int ring = static_cast<int>(arc / shape.chunk_length);
      while (static_cast<int>(per_mean[k].size()) <= ring)
        per_mean[k].push_back(PatternChunk{static_cast<int>(k), static_cast<int>(per_mean[k].size()), {}});
      per_mean[k][static_cast<std::size_t>(ring)].points.push_back(p);
    }
    rings = std::max(rings, per_mean[k].size());
  }
  std::vector<PatternChunk> chunks;
  for (std::size_t ring = 0; ring < rings; ++ring)
    for (auto& m : per_mean)
      if (ring < m.size() && !m[ring].points.empty()) chunks.push_back(std::move(m[ring]));
  return chunks;
}

std::optional<std::size_t> pattern_goal(const std::vector<Point2>& points, const std::function<bool(std::size_t)>& seen,
                                        const Point2& position, double heading_rad, double blind_radius) {
  const Vector2 ahead(std::cos(heading_rad), std::sin(heading_rad));
  std::optional<std::size_t> first_unseen;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (seen(k)) continue;
    if (!first_unseen) first_unseen = k;
    const Vector2 d = points[k] - position;
    const double dist = d.norm();
    const bool hidden = dist < blind_radius && dist > 0.0 && d.dot(ahead) < kBlindCos * dist;
    if (!hidden) return k;
  }
  return first_unseen;  // only blind points left: the first of them
}

}  // namespace diffeomap::runtime
