#pragma once
/// @file routing.hpp
/// How a UAV heads for its goal: straight under the control law (the paper), or around the
/// obstacles on a visibility roadmap (RouteMode::roadmap). Lengths in the map's unit (km for the
/// samples), velocities in unit/s.

#include <cstdint>
#include <memory>
#include <vector>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/free_space.hpp"
#include "diffeomap/runtime/roadmap.hpp"
#include "diffeomap/runtime/uav_state.hpp"

namespace diffeomap::runtime {

/// How a UAV heads for a goal hidden behind an obstacle.
enum class RouteMode : std::uint8_t {
  direct,   ///< default, the paper: the control law towards the goal, whatever lies between
  roadmap,  ///< engineering option: a UAV whose goal is hidden behind an obstacle, or whose last
            ///< step the safety step had to cut (pressed against a wall), detours: it flies at
            ///< full speed, in F, towards the farthest visible vertex of the shortest path on a
            ///< visibility roadmap (the goal itself once in sight), until the goal is in sight
            ///< and closer than roadmap.release; then the control law resumes (roadmap.hpp
            ///< says why the law alone gets stuck)
};

/// A UAV's desired velocity after routing, and whether it is on a detour.
struct Route {
  Vector2 desired{0.0, 0.0};  ///< unit/s
  bool detour = false;        ///< flying the roadmap instead of the law (UavState::detour)
};

/// How UAVs head for their goals. Immutable after construction (concurrent queries are safe).
class Routing {
 public:
  virtual ~Routing() = default;
  /// The desired velocity of UAV `u` whose airframe aims at `aim` in F, given the velocity the
  /// control law (or a pattern's straight flight) asks for.
  /// @param v_max the speed limit, unit/s
  virtual Route route(const UavState& u, const Point2& aim, const Vector2& law_velocity, double v_max) const = 0;
  /// Whether a UAV whose step the safety step cut (pressed against a wall) detours next.
  virtual bool detour_after_safety() const = 0;
  /// Lengths of the ways from each of `from` to each of `to`, entry [i][j], unit.
  virtual std::vector<std::vector<double>> travel_lengths(const std::vector<Point2>& from,
                                                          const std::vector<Point2>& to) const = 0;
};

/// The paper's routing (RouteMode::direct): the control law's velocity, whatever lies between;
/// travel lengths are straight lines.
class StraightRouting final : public Routing {
 public:
  Route route(const UavState& u, const Point2& aim, const Vector2& law_velocity, double v_max) const override;
  bool detour_after_safety() const override { return false; }
  std::vector<std::vector<double>> travel_lengths(const std::vector<Point2>& from,
                                                  const std::vector<Point2>& to) const override;
};

/// RouteMode::roadmap: a UAV whose aim is hidden behind an obstacle, or whose last step the
/// safety step had to cut, detours: it flies at full speed, in F, towards the farthest visible
/// vertex of the shortest path on a visibility roadmap (the aim itself once in sight), until the
/// aim is in sight and closer than release; then the control law resumes (roadmap.hpp says why
/// the law alone gets stuck). Travel lengths are the roadmap's shortest paths (straight where it
/// has none).
class RoadmapRouting final : public Routing {
 public:
  /// Options of the roadmap.
  struct Options {
    double margin = 0.1;   ///< how far its nodes sit off the boundary, unit (> the clearance)
    double release = 1.0;  ///< a detour ends this close to a visible aim, unit
  };
  /// @param free      the free space; shared, so that the roadmap's pointer into it stays valid
  /// @param clearance the legs keep clearance/2 from ∂F, unit (ControlParams::clearance)
  RoadmapRouting(std::shared_ptr<const FreeSpace> free, Options options, double clearance);
  Route route(const UavState& u, const Point2& aim, const Vector2& law_velocity, double v_max) const override;
  bool detour_after_safety() const override { return true; }
  std::vector<std::vector<double>> travel_lengths(const std::vector<Point2>& from,
                                                  const std::vector<Point2>& to) const override;
  /// The roadmap.
  const Roadmap& roadmap() const { return roadmap_; }

 private:
  std::shared_ptr<const FreeSpace> free_;
  Options options_;
  Roadmap roadmap_;
};

}  // namespace diffeomap::runtime
