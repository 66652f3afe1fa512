#pragma once
/// @file sim.hpp
/// One simulated search: the world shared by every run of a scenario (free space, map, grids,
/// planner), the algorithms behind one interface, and the run loop with the referee, the per-step
/// trace and the snapshots the pictures need.

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "diffeomap/formats/scenario.hpp"
#include "diffeomap/runtime/probability_map.hpp"
#include "diffeomap/runtime/transform.hpp"
#include "explain.hpp"
#include "geometry.hpp"
#include "motion.hpp"
#include "world.hpp"

namespace searchsim {

/// The algorithms of Table 2: the paper's three and the oracle that knows the targets (oracle.hpp).
enum class AlgorithmKind { coverage, sweep, random, oracle };
/// "coverage" / "sweep" / "random" / "oracle".
const char* to_string(AlgorithmKind a);
/// Parses an algorithm name; nullopt when unknown.
std::optional<AlgorithmKind> parse_algorithm(const std::string& name);

/// The oracle's second planner keeps this share of the baselines' margin from obstacles: targets
/// behind passages narrower than twice the margin stay reachable (steer keeps every step free).
inline constexpr double kFallbackMarginShare = 1.0 / 3.0;

/// The most target positions a run with moving targets records (steps × targets; 400 MB of
/// paths): a longer run is refused before it starts.
inline constexpr double kMaxPathPositions = 2.5e7;

/// Everything about a scenario that does not change between runs. Immutable after construction,
/// so runs on several threads share it.
struct World {
  Scenario scenario;                                        ///< the validated scenario
  FreeSpace free;                                           ///< referee's free space
  std::shared_ptr<const diffeomap::runtime::Transform> map; ///< φ (compiled map or identity)
  std::string map_path;                                     ///< .dmap used ("" for identity)
  diffeomap::runtime::CellGrid grid;                        ///< probability-map grid
  std::vector<std::uint8_t> blocked;                        ///< obstacle cells of `grid`
  Limits limits;                                            ///< speed and turn limits
  diffeomap::runtime::SensorParams sensor;                  ///< runtime sensor parameters
  diffeomap::runtime::FovShape fov;                         ///< FoV rectangle (eq. 1)
  double margin = 0.15;                                     ///< baselines' obstacle clearance
  double lane_width = 0.2;                                  ///< sweep lane spacing (whole cell rows)
  std::unique_ptr<PathPlanner> planner;                     ///< baselines' path planner

  /// The oracle's second planner, for passages narrower than twice `margin` (its margin is
  /// margin · kFallbackMarginShare): built once, by the first run that asks (its V² legs cost
  /// seconds at city scale, too much for every run).
  const PathPlanner& fallback_planner() const;

 private:
  mutable std::once_flag fallback_once_;
  mutable std::unique_ptr<PathPlanner> fallback_;
};

/// Most probability-map cells a scenario may ask for (grid.cell_km over the environment).
inline constexpr double kMaxCells = diffeomap::scenario::kMaxScenarioCells;

/// Builds the world: free space and φ from `map`, grids, limits, planner.
/// @param scenario the scenario; @param map φ (its free_space() gives the polygons)
/// @param map_path for reports
/// @throws diffeomap::Error "FILE: grid.cell_km: ..." when the grid would exceed kMaxCells
std::unique_ptr<World> make_world(const Scenario& scenario,
                                  std::shared_ptr<const diffeomap::runtime::Transform> map,
                                  const std::string& map_path);

/// What the run loop keeps for pictures and logs (only when asked: bench does not).
struct Trace {
  std::vector<double> t_s;                    ///< time of every step
  std::vector<std::vector<Pose2>> poses;      ///< poses at every step, per UAV
  std::vector<int> found;                     ///< targets found at every step
  std::vector<std::vector<int>> declared;     ///< cells judged at every step
  std::vector<double> snapshot_t_s;           ///< times of the probability-map snapshots
  std::vector<std::vector<double>> snapshots; ///< max over UAVs of TP per cell, at those times
};

/// Result of one run.
struct RunResult {
  AlgorithmKind algorithm = AlgorithmKind::coverage;  ///< which algorithm
  std::uint64_t seed = 0;                             ///< the run's seed
  GroundTruth truth;                                  ///< where the targets were
  RunMetrics metrics;                                 ///< the referee's tallies
  double horizon_s = 0.0;                             ///< horizon simulated
  int steps = 0;                                      ///< steps simulated
  /// UAV-steps at which the safety step found no admissible move and held the UAV in place
  /// (StepOutput::notes; algorithms that report no notes count none).
  int held_uav_steps = 0;
  std::optional<Trace> trace;                         ///< when requested
  std::optional<Explanation> explanation;             ///< when requested (RunOptions::explain)
  /// True when every target was found within the horizon.
  bool success() const { return metrics.time_all_s.has_value(); }
};

/// What the run loop shows a frame observer (RunOptions::on_frame) at one step. The references
/// are valid during the call only.
struct FrameState {
  int step = 0;                                 ///< step index k (t = k·dt)
  double t_s = 0.0;                             ///< time of the step, seconds
  const std::vector<Pose2>& poses;              ///< poses at this step, per UAV (environment unit)
  const std::vector<double>& probability;       ///< max over UAVs of TP per cell of World::grid
  const RunMetrics& metrics;                    ///< the referee's tallies so far (found_time_s)
  const GroundTruth& truth;                     ///< where the targets are
  const Trace* trace = nullptr;                 ///< the trace up to this step (nullptr: untraced)
};

/// Options of one run.
struct RunOptions {
  bool trace = false;                 ///< keep the per-step trace
  bool explain = false;               ///< tally the run's Explanation (explain.hpp)
  std::vector<double> snapshot_times; ///< times (s) of probability-map snapshots (with trace)
  bool stop_when_all_found = true;    ///< end the run when every target is found
  double horizon_s = -1.0;            ///< override of the scenario's horizon (< 0: scenario)
  /// Called at every step k with k mod frame_every_steps = 0 and at the last step (animations);
  /// empty: never. The probability map is only snapshotted for these calls.
  std::function<void(const FrameState&)> on_frame;
  int frame_every_steps = 5;          ///< period of on_frame, steps (≥ 1)
};

/// Simulates one run of `algorithm` with `seed` on the world.
RunResult run_once(const World& world, AlgorithmKind algorithm, std::uint64_t seed, const RunOptions& opt);

/// What an algorithm did in one step.
struct StepOutput {
  std::vector<Reading> readings;  ///< per UAV: the cells it saw at its current pose and the outcomes
  std::vector<int> declared;      ///< cells declared targets in this step
  std::vector<Pose2> next;        ///< poses after the step's move
  std::vector<UavStepNote> notes; ///< per UAV: goal, safety step, detour (empty: not reported)
};

/// Interface of a search algorithm inside the run loop. One step senses at the current poses
/// (outcomes drawn by the true `sensor` from `rng`), updates and fuses the maps, declares, and
/// moves.
class Algorithm {
 public:
  virtual ~Algorithm() = default;
  /// One step from `poses` (the poses the previous step returned, or the start poses).
  virtual StepOutput step(const std::vector<Pose2>& poses, const Sensor& sensor, std::mt19937_64& rng) = 0;
  /// Max over UAVs of TP per cell (pictures).
  virtual std::vector<double> snapshot() const = 0;
};

/// The coverage algorithm (Algorithm 1) on the runtime.
std::unique_ptr<Algorithm> make_coverage(const World& world, const GroundTruth& truth, RunStreams& streams);
/// A baseline: the runtime's probability maps and fusion with the given motion planner.
std::unique_ptr<Algorithm> make_baseline(const World& world, const GroundTruth& truth,
                                         std::unique_ptr<Mover> mover);

}  // namespace searchsim
