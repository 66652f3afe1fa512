#pragma once
/// @file world.hpp
/// Ground truth of one run and the referee: where the targets really are, where the UAVs start,
/// what a sensor really reports (eq. 1-2 with false alarms), and the metrics that judge a run
/// (targets found and when, repeated observations, obstacle incursions, kinematic violations,
/// false targets). Every random draw comes from streams derived from the run's seed, so a run
/// replays exactly.

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "diffeomap/formats/scenario.hpp"
#include "diffeomap/runtime/grid.hpp"
#include "diffeomap/scenario/scenario_search.hpp"
#include "diffeomap/runtime/sensor.hpp"
#include "geometry.hpp"

namespace searchsim {

using diffeomap::formats::Pose2;
using diffeomap::formats::Scenario;

// The run's random streams, its ground truth and the scenario's sensor parameters come from the
// library (diffeomap/scenario/scenario_search.hpp), which the Python bindings share, so that
// `searchsim run` and diffeomap.Swarm.from_scenario run one implementation.
using diffeomap::scenario::draw_truth;
using diffeomap::scenario::GroundTruth;
using diffeomap::scenario::RunStreams;
using diffeomap::scenario::sensor_params;

/// One UAV's reading at one step: the cells in its field of view and the detector's outcomes.
struct Reading {
  std::vector<diffeomap::runtime::FovCell> cells;  ///< cells in the FoV (runtime's eq. 1)
  std::vector<std::uint8_t> detected;              ///< per cell: 1 when the detector fired
  bool any = false;                                ///< FoV-level outcome s of eq. 9-18
};

/// The true sensor: cells from runtime::fov_cells, outcomes from the ground truth.
class Sensor {
 public:
  /// @param s scenario; @param grid probability-map grid; @param blocked obstacle cells;
  /// @param targets true target positions (unit of the scenario)
  Sensor(const Scenario& s, const diffeomap::runtime::CellGrid& grid, std::vector<std::uint8_t> blocked,
         const std::vector<Point2>& targets);
  /// Reads the sensor of a UAV at `pose`: a cell holding a target fires with probability
  /// P0·exp(−λ‖p − target‖²) (eq. 2, distance in km), any other cell with probability p_a.
  Reading read(const Pose2& pose, std::mt19937_64& rng) const;
  /// Draws the outcomes for given cells seen from `pose` (same model as read()).
  /// @param outcomes filled with 0/1, one per cell
  /// @return true when any cell fired
  bool fire(const Pose2& pose, const diffeomap::runtime::FovCell* cells, size_t n, std::uint8_t* outcomes,
            std::mt19937_64& rng) const;
  /// The field-of-view shape (km).
  const diffeomap::runtime::FovShape& fov() const { return fov_; }
  /// Cell of each target (−1 when outside the grid).
  const std::vector<int>& target_cells() const { return truth_.target_cells(); }
  /// Targets that move: where they are now (unit of the scenario).
  void move_targets(const std::vector<Point2>& targets);

 private:
  diffeomap::runtime::SensorParams params_;
  diffeomap::runtime::FovShape fov_;
  diffeomap::runtime::CellGrid grid_;
  std::vector<std::uint8_t> blocked_;
  diffeomap::runtime::TrueTargetModel truth_;  // the detection model (shared with the library)
};

/// Cells of `grid` whose centre is not in the free space (never searched).
std::vector<std::uint8_t> blocked_cells(const diffeomap::runtime::CellGrid& grid, const FreeSpace& free);

/// The referee's tallies of one run.
struct RunMetrics {
  std::vector<double> found_time_s;   ///< per target: time it was declared, NaN while not found
  std::optional<double> time_all_s;   ///< when the last target was found
  long long observations = 0;         ///< cell observations (one per cell per UAV per step)
  long long repeated = 0;             ///< of those, cells already observed by any UAV before
  long long revisited = 0;            ///< of those, not merely the same UAV's look one step before
                                      ///< (the FoV is two steps long: every pass sees a cell twice)
  int incursions = 0;                 ///< steps whose segment enters an obstacle or leaves Q
  int target_incursions = 0;          ///< moving targets: steps of a target that left F
  int kinematic_violations = 0;       ///< steps faster than v_max or turning more than θ_max
  int false_targets = 0;              ///< declared cells holding no target
  std::vector<int> declared_cells;    ///< every declared cell, in order

  /// Number of targets found so far.
  int found() const;
  /// Share of repeated observations (0 when nothing was observed).
  double repeat_rate() const { return observations ? double(repeated) / double(observations) : 0.0; }
  /// Share of revisits (0 when nothing was observed).
  double revisit_rate() const { return observations ? double(revisited) / double(observations) : 0.0; }
};

/// The referee: checks every move and every declaration of a run.
class Referee {
 public:
  /// @param s scenario (limits); @param free free space; @param grid probability-map grid;
  /// @param target_cells the cell of every true target
  Referee(const Scenario& s, const FreeSpace& free, const diffeomap::runtime::CellGrid& grid,
          std::vector<int> target_cells);
  /// Counts the observations of one step (in UAV order) and the repeated ones.
  void observe(const std::vector<Reading>& readings);
  /// Checks the moves of one step: every segment against the obstacle polygons and the region
  /// (incursions) and against the speed and turn limits.
  void move(const std::vector<Pose2>& from, const std::vector<Pose2>& to);
  /// Judges declared cells at time t: a cell holding an unfound target finds it (all targets in
  /// that cell), a cell holding none is a false target; a cell is judged once.
  void declare(const std::vector<int>& cells, double t_s);
  /// Targets that move: checks each target's step against the obstacles and the region (target
  /// incursions), then judges declarations against the cells they are in now.
  void move_targets(const std::vector<Point2>& from, const std::vector<Point2>& to, std::vector<int> cells);
  /// The tallies.
  const RunMetrics& metrics() const { return m_; }

 private:
  const FreeSpace& free_;
  double max_step_;
  double max_turn_;
  std::vector<int> target_cells_;
  std::vector<std::uint8_t> observed_;
  std::vector<int> last_step_;  // per cell: step of the last look (−1: never)
  std::vector<int> last_uav_;   // per cell: UAV of the last look
  int step_ = 0;
  std::vector<std::uint8_t> judged_;
  RunMetrics m_;
};

using diffeomap::scenario::wrap_angle;

}  // namespace searchsim
