#pragma once
/// @file spiral_goal.hpp
/// An engineered goal source: a spiral pattern around the prior's means, for the UAVs the
/// belief-peak plan gives no peak (CoveragePattern::spiral). It runs inside a BeliefPeakGoal.
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include <cstdint>
#include <optional>
#include <vector>

#include "diffeomap/runtime/coverage_pattern.hpp"
#include "diffeomap/runtime/goal_source.hpp"

namespace diffeomap::runtime {

/// What a UAV without a planned peak flies under the belief-peak plan (GoalPlan::peaks).
enum class CoveragePattern : std::uint8_t {
  none,    ///< default: it falls back on GoalPick (its Voronoi cell)
  spiral,  ///< engineering option: spirals outward from each of the prior's means to
           ///< spiral.radius_sigma × σ, lanes one swath (2 d_y) apart, cut into chunks of
           ///< spiral.chunk_length of arc (coverage_pattern.hpp). Each UAV holds one chunk until no
           ///< map has a point of it left unobserved (kept while a peak diverts it); a UAV
           ///< without one takes, best pair first, the open chunk with the most unseen fused TP
           ///< (expected detections) per step of travel plus flight. A UAV without a planned peak
           ///< flies at v_max towards its chunk's first point whose cell no map has observed
           ///< (pattern_goal), on the roadmap when it is hidden. Peaks (the means, and candidates
           ///< lifted by positive looks) come first; once none reaches the prior's level, the
           ///< highest looked-at cell of the discs at the means is one more while its fused TP is
           ///< at least half the prior's top (a mean target whose looks were mixed)
};

/// Spirals outward from each of the prior's means to radius_sigma × σ, lanes one swath (2 d_y)
/// apart, cut into chunks of chunk_length of arc (coverage_pattern.hpp). Each UAV holds one chunk
/// until no map has a point of it left unobserved; a UAV without one takes, best pair first, the
/// open chunk with the most unseen fused TP (expected detections) per step of travel plus
/// flight. Its goal (Goal::Approach::fly) is its chunk's first point whose cell no map has
/// observed (pattern_goal).
class SpiralGoal final : public GoalSource {
 public:
  /// Options of the spiral.
  struct Options {
    double radius_sigma = 1.5;  ///< its radius around each mean, in σ (> 0)
    double chunk_length = 5.0;  ///< arc length of one assigned chunk, unit (> 0)
  };
  /// Points every this many probability cells of arc along a spiral (half a cell, so that every
  /// cell the lane crosses holds one).
  static constexpr double kSpacingCells = 0.5;

  /// Lays the chunks out from the parameters and F (so a restored swarm rebuilds them).
  SpiralGoal(Options options, const SearchContext& context);

  /// Drops the chunks every point of which is seen from the tours, and reassigns the rest when
  /// some UAV has no chunk left.
  void update(const SearchContext& context) override;
  /// The UAV's pattern point, or nullopt when it has no chunk (or every point of it is seen).
  std::optional<Goal> goal(const SearchContext& context, int uav, const CellMoments& cell) const override;
  std::shared_ptr<GoalSource> clone() const override { return std::make_shared<SpiralGoal>(*this); }

  /// Once no peak reaches the prior's level: the highest peak among the cells whose prior reaches
  /// share × the prior's top (the discs at the means) and that some map has observed (fused TP ≥
  /// share × the largest such TP, itself at least half the prior's top), or none. A target at a
  /// mean whose looks were mixed sinks below the level and the pattern counts its cell as seen:
  /// nothing else would bring a UAV back to it. Cells seen empty sink under the floor.
  /// @param separation the belief-peak plan's peak separation, unit
  std::vector<std::int32_t> looked_peak(const SearchContext& context, const std::vector<double>& fused,
                                        double share, double separation) const;

  /// The chunks.
  const std::vector<PatternChunk>& chunks() const { return chunks_; }
  /// Per UAV, the chunks (indices into chunks()) it is to fly, in order.
  const std::vector<std::vector<int>>& tours() const { return tours_; }
  /// Replaces the tours (checkpoints). False, and nothing changed, when their count is not the
  /// UAV count or an index is not a chunk's.
  bool set_tours(std::vector<std::vector<int>> tours);

 private:
  /// A chunk with unseen points: its first unseen point, the fused TP summed over its unseen
  /// points and their arc, steps at v_max.
  struct OpenChunk {
    int chunk = 0;
    Point2 first{0.0, 0.0};
    double mass = 0.0;
    double arc_steps = 0.0;
  };
  bool seen(const SearchContext& context, int chunk, std::size_t k) const;
  bool exhausted(const SearchContext& context, int chunk) const;
  std::vector<OpenChunk> open_chunks(const SearchContext& context) const;
  std::vector<std::vector<int>> assign(const SearchContext& context) const;

  std::vector<PatternChunk> chunks_;
  std::vector<std::vector<std::int32_t>> chunk_cells_;  // per chunk, the cell of each point
  std::vector<std::vector<int>> tours_;                 // per UAV: chunk indices, flying order
};

}  // namespace diffeomap::runtime
