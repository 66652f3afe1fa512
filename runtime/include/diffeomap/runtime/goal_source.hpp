#pragma once
/// @file goal_source.hpp
/// Where a UAV's goal comes from: the interface every goal source implements, and the read-only
/// view of the search it sees. Lengths in the map's unit (km for the samples), times in s.
///
/// Every step, a swarm calls update() on each of its goal sources, in order, then asks them for
/// each UAV's goal in that order until one gives one. The last source of a composition gives a
/// goal for every UAV (the Voronoi cell's centroid or peak: centroid_goal.hpp,
/// greedy_peak_goal.hpp). A new source is one class in its own file, added to a composition
/// (composition.hpp); docs/architecture.md shows one.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/coverage.hpp"
#include "diffeomap/runtime/probability_map.hpp"
#include "diffeomap/runtime/sensor.hpp"
#include "diffeomap/runtime/transform.hpp"
#include "diffeomap/runtime/uav_state.hpp"

namespace diffeomap::runtime {

struct SwarmParams;

/// What the parts of a swarm may read of it during a call. Every reference is into the swarm
/// itself, valid for the call only (a swarm moves and copies): never keep a context.
struct SearchContext {
  const Transform& transform;               ///< φ, φ⁻¹, F
  const SwarmParams& params;                ///< the search's parameters
  const SearchGrid& grid;                   ///< the probability grid, blocked mask and prior
  const FovShape& fov;                      ///< the field of view (eq. 1)
  const std::vector<UavState>& uavs;        ///< the UAVs (in goal(), those before `uav` have flown)
  const std::vector<ProbabilityMap>& maps;  ///< each UAV's probability map, after fusion
  const PushforwardTable* pushforward = nullptr;  ///< the Lloyd gather table (one of the two)
  const ResamplingTable* resampling = nullptr;    ///< … or the pull-back one
  int step = 0;                             ///< the step being taken (0-based)
  double prior_peak_tp = 0.0;               ///< the prior's largest TP
};

/// One UAV's goal for this step.
struct Goal {
  /// How the UAV heads for it.
  enum class Approach : std::uint8_t {
    steer,  ///< the control law (eq. 31-33) steers φ(p) onto q
    fly,    ///< straight at v_max to p (on the roadmap's detour when p is hidden)
  };
  Approach approach = Approach::steer;
  Point2 q{0.0, 0.0};        ///< steer: the point of Q̂ the law steers onto
  std::optional<Point2> p;   ///< its preimage in F when known without φ⁻¹ (fly: always set)
  long node = -1;            ///< the gather-table sample a greedy goal commits to (−1: none)
  bool active = true;        ///< false: the source has no goal worth flying to (an empty Voronoi
                             ///< cell), and the UAV hovers
};

/// The steered goal at a point p of F: q = φ(p), p kept as its preimage; nullopt where φ is not
/// defined (p outside F).
std::optional<Goal> steer_to(const Transform& transform, const Point2& p);

/// A source of goals (see the file comment).
class GoalSource {
 public:
  virtual ~GoalSource() = default;
  /// Once per step, before any goal() of the step: plans, assignments.
  virtual void update(const SearchContext& context) { (void)context; }
  /// UAV `uav`'s goal, or nullopt to leave it to the next source.
  /// @param cell the UAV's Voronoi cell in Q̂ among its neighbours: mass, centroid, peak
  virtual std::optional<Goal> goal(const SearchContext& context, int uav, const CellMoments& cell) const = 0;
  /// A copy with its own state (a copied swarm continues on its own).
  virtual std::shared_ptr<GoalSource> clone() const = 0;
};

}  // namespace diffeomap::runtime
