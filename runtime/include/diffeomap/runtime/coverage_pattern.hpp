#pragma once
/// @file coverage_pattern.hpp
/// The coverage pattern of the belief-peak plan (SwarmParams::pattern): spirals outward from each
/// of the prior's means with lane spacing = the sensor's swath, cut into chunks that the swarm
/// hands to its UAVs by expected detections per step (Swarm, CoveragePattern::spiral). A chunk's
/// progress is read from the belief (a point is done once its cell is observed in some UAV's
/// map), so the pattern skips what peak visits and other UAVs have already seen.
/// Lengths in the map's unit, frame: the map's (x, y).

#include <functional>
#include <optional>
#include <vector>

#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// One piece of a spiral: consecutive points along it, in flying order.
struct PatternChunk {
  int mean = 0;                ///< index of the mean the spiral winds around
  int ring = 0;                ///< the chunk's order along that spiral (0: innermost)
  std::vector<Point2> points;  ///< points in F, unit, about spacing apart along the arc (gaps where F is not)
};

/// The geometry of the pattern.
struct SpiralShape {
  double radius = 1.5;   ///< the spiral ends this far from its mean, unit
  double lane_width = 0.16;    ///< distance between successive turns (the swath), unit (> 0)
  double spacing = 0.05; ///< arc length between successive points, unit (> 0)
  double chunk_length = 5.0;    ///< arc length of one chunk, unit (> 0)
};

/// Archimedean spirals r = lane_width·θ/(2π) around every mean, from the mean out to radius,
/// sampled about every spacing of arc (within 10 %: the step is taken from the radius at its
/// start); points for which `in_free` is false are dropped;
/// each spiral is cut into chunks of chunk_length of arc (empty chunks dropped). Ordered ring-major
/// (every mean's innermost chunk, then every mean's second, ...).
/// @param means   the prior's means μ_k, unit
/// @param shape   radius, lane spacing, point spacing and chunk length
/// @param in_free whether a point may be flown and looked at (in F, its cell free)
std::vector<PatternChunk> spiral_chunks(const std::vector<Point2>& means, const SpiralShape& shape,
                                        const std::function<bool(const Point2&)>& in_free);

/// The point of a chunk a UAV flies to: the first point (in flying order) that `seen` does not
/// report and that is not in the UAV's blind zone: closer than `blind_radius` and more than 60° off
/// its heading (points the footprint, which looks ahead, has just passed beside; they are taken
/// up once the UAV is farther away or the chunk is otherwise done).
/// @param points      the chunk's points, unit
/// @param seen        whether point k is done (its cell observed)
/// @param position    the UAV's position, unit
/// @param heading_rad its heading, radians from +x
/// @param blind_radius radius of the blind zone, unit
/// @return the point's index; nullopt when every point is seen
std::optional<std::size_t> pattern_goal(const std::vector<Point2>& points, const std::function<bool(std::size_t)>& seen,
                                        const Point2& position, double heading_rad, double blind_radius);

}  // namespace diffeomap::runtime
