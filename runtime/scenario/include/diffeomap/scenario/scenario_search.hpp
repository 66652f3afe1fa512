#pragma once
/// @file scenario_search.hpp
/// From a scenario file (formats::Scenario) to a running search, as `searchsim run --seed S`
/// does it, shared by the simulator and the Python bindings: the run's random streams, the
/// ground-truth draw (target means and positions, random start poses), the runtime parameters a
/// scenario maps onto, the true sensor (eq. 1-2 with false alarms) and the coverage search that
/// ties them together. Lengths in the environment's unit (km for the samples), seconds, radians.
/// Every draw uses uniform01 / standard_normal on std::mt19937_64, so a run replays bit for bit
/// on every platform.

#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "diffeomap/formats/scenario.hpp"
#include "diffeomap/runtime/free_space.hpp"
#include "diffeomap/runtime/swarm.hpp"

namespace diffeomap::scenario {

// The core runtime types a scenario run is made of.
using runtime::ControlParams;
using runtime::FreeSpace;
using runtime::MapParams;
using runtime::PriorKind;
using runtime::RunExtras;
using runtime::SensorParams;
using runtime::Sensor;
using runtime::StepOptions;
using runtime::StepReport;
using runtime::Swarm;
using runtime::SwarmParams;
using runtime::Transform;
using runtime::TrueTargetModel;
using runtime::UavState;
using runtime::uniform01;

/// Independent random streams of a run, all derived from its seed by SplitMix64.
struct RunStreams {
  std::mt19937_64 truth;    ///< target positions, random means, initial poses
  std::mt19937_64 sensing;  ///< detection outcomes
  std::mt19937_64 planner;  ///< random choices of the algorithm (the swarm's seed, waypoints)
  std::mt19937_64 motion;   ///< the true targets' motion (targets.motion)
  /// Derives the four streams from `seed` (the first three as before the motion stream existed).
  explicit RunStreams(std::uint64_t seed);
};

/// A standard normal draw by Box-Muller on uniform01 (identical on every platform).
double standard_normal(std::mt19937_64& rng);

/// Wraps an angle (radians) to (−π, π].
double wrap_angle(double a);

/// True when p lies in the closed free space (points within 1e-9·diag(bbox Q) of its boundary
/// count as inside) and, when clearance > 0, at least `clearance` (unit) from every edge of Q and
/// of the obstacles.
bool free_with_clearance(const FreeSpace& free, const Point2& p, double clearance);

/// A uniform random point of the free space with the given clearance (unit), by rejection in
/// bbox(Q); std::nullopt after 100000 rejections.
std::optional<Point2> random_free_point(const FreeSpace& free, std::mt19937_64& rng, double clearance);

/// The true state of the world for one run.
struct GroundTruth {
  std::vector<Point2> means;                 ///< expected target positions μ_k (given or drawn), unit
  std::vector<Point2> targets;               ///< true target positions (in F), unit; at the start
                                             ///< when they move (ScenarioSearch moves them on)
  std::vector<formats::Pose2> start;         ///< initial UAV poses (in F)
  /// Targets that move (searchsim): their positions at every step 0..horizon (target_paths);
  /// empty for static targets.
  std::vector<std::vector<Point2>> paths;
  /// The targets' positions at step k (the last known after the horizon; `targets` when static).
  const std::vector<Point2>& targets_at(int k) const {
    if (paths.empty()) return targets;
    return paths[static_cast<std::size_t>(std::clamp<long>(k, 0, static_cast<long>(paths.size()) - 1))];
  }
};

/// Draws the ground truth of one run from the truth stream: random means (targets.means
/// "random"), target positions (targets.truth: at the mean, or N(μ, σ²) redrawn until free), and
/// random start poses (clearance max(v_max·Δt, cell), uniform heading) unless uavs.initial is given.
/// @throws diffeomap::Error "SCENARIO: targets.means[k]: (x, y) is not in the free space" (and the
///         same for uavs.initial), or when no free point is found
GroundTruth draw_truth(const formats::Scenario& s, const FreeSpace& free, std::mt19937_64& rng);

/// Most probability-map cells a scenario may ask for (grid.cell_size over bbox(Q)).
inline constexpr double kMaxScenarioCells = runtime::kMaxSearchCells;
/// Refuses a scenario whose probability grid over `box` (bbox(Q), unit) would exceed
/// kMaxScenarioCells, before anything is allocated.
/// @throws diffeomap::Error "SCENARIO: grid.cell_km: cells of C km give N cells over the
///         environment (at most 1e+07)"
void check_cell_count(const formats::Scenario& s, const Box2& box);

/// Sensor parameters of a scenario (eq. 1-2), lengths in the environment's unit.
SensorParams sensor_params(const formats::Scenario& s);
/// Probability-map parameters of a scenario (its coverage preset's defaults, docs/scenarios.md).
MapParams map_params(const formats::Scenario& s);
/// The prior reading of `targets.prior`.
PriorKind prior_kind(const formats::Scenario& s);
/// The scenario's control parameters (Table 1, with the preset's gain and clearance in its unit).
ControlParams control_params(const formats::Scenario& s);
/// Every search parameter of a scenario, with the run's target means and the swarm's seed.
SwarmParams swarm_params(const formats::Scenario& s, const std::vector<Point2>& means, std::uint64_t seed);
/// UAV states at the given poses (everything else at rest).
std::vector<UavState> initial_states(const std::vector<formats::Pose2>& poses);

/// The coverage search of a scenario exactly as `searchsim run SCENARIO --seed S` runs it: the
/// same streams, truth, parameters and sensor, so the same poses at every step.
class ScenarioSearch {
 public:
  /// @param s a validated scenario; @param map its compiled map (or any Transform)
  /// @param seed the run's seed
  /// @throws diffeomap::Error when the grid is too fine (check_cell_count) or the truth cannot be
  ///         drawn (draw_truth)
  ScenarioSearch(const formats::Scenario& s, std::shared_ptr<const Transform> map, std::uint64_t seed);
  /// Resumes a run from its parts (a restored swarm, the run's truth and its sensing stream), as
  /// a checkpoint of the run holds them; with `motion`, the targets move on from where `truth`
  /// holds them, on the motion stream `motion_rng`.
  ScenarioSearch(Swarm swarm, GroundTruth truth, std::mt19937_64 sensing,
                 std::optional<formats::TargetMotion> motion = std::nullopt, std::mt19937_64 motion_rng = {});
  /// Writes the run (the swarm with RunExtras::Kind::scenario: truth and sensing stream) as one
  /// checkpoint (Swarm::save's format).
  void save(std::ostream& out) const;
  /// Resumes a run from save()'s output on the same map; it continues bit for bit.
  /// @throws diffeomap::Error when the checkpoint is damaged, was saved on another map, or holds a
  ///         swarm without a scenario run
  static ScenarioSearch restore(std::shared_ptr<const Transform> map, std::istream& in);
  /// Resumes a run from a restored swarm and the extras saved with it.
  /// @throws diffeomap::Error unless extras.kind is RunExtras::Kind::scenario and consistent
  static ScenarioSearch from_checkpoint(Swarm swarm, const RunExtras& extras);
  /// One step: the swarm senses through the true sensor (TrueTargetModel on the sensing
  /// stream), fuses, declares and moves, by its own control or, with options.velocities, by the
  /// caller's (Swarm::step: speed and turn limits and the safety step, so no input leaves F);
  /// then targets that move take their step (target_motion.hpp), so a declaration counts for the
  /// cell a target was in when it was sensed.
  /// @throws diffeomap::Error as Swarm::step (the run is left as it was)
  StepReport step(const StepOptions& options = {});
  /// One step with the caller's sensor instead of the true one (a simulator's own detections);
  /// the truth still moves after it, as in step().
  StepReport step(const Sensor& sensor, const StepOptions& options = {});
  /// The swarm.
  Swarm& swarm() { return swarm_; }
  /// The swarm (read-only).
  const Swarm& swarm() const { return swarm_; }
  /// The ground truth of the run.
  const GroundTruth& truth() const { return truth_; }
  /// The true sensor.
  const TrueTargetModel& sensor() const { return *sensor_; }
  /// The sensing stream (its state belongs in a checkpoint of the run).
  std::mt19937_64& sensing() { return sensing_; }

 private:
  ScenarioSearch(const formats::Scenario& s, std::shared_ptr<const Transform> map, RunStreams streams);
  // The true sensor on the sensing stream, as a Swarm::Sensor.
  Sensor true_sensor();
  // Targets that move: their step after the swarm's (target_motion.hpp), and the sensor on them.
  void move_truth();
  GroundTruth truth_;
  std::mt19937_64 sensing_;
  Swarm swarm_;
  std::shared_ptr<const TrueTargetModel> sensor_;
  std::optional<formats::TargetMotion> motion_;  // targets.motion; none: static targets
  std::mt19937_64 motion_rng_;
};

}  // namespace diffeomap::scenario
