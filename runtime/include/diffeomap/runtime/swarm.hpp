#pragma once
/// @file swarm.hpp
/// A swarm of UAVs running the paper's cooperative search on a Transform (usually a loaded Map).
/// Units: lengths in the map's unit (km for planar km maps, m for metre and geographic maps;
/// "unit" below), s, unit/s, radians (unless a name says _deg).
///
/// One call to Swarm::step does, for every UAV, in this order:
///  1. sensing: the cells in its field of view (eq. 1) get detection outcomes (from the caller's
///     Sensor callback, or from the built-in simulated sensor), and its own map is updated
///     (`cell` or `fov` rule) and may declare targets;
///  2. fusion with the UAVs within comm_range, synchronous (FusionRule): by default each UAV
///     applies its neighbours' sensor outcomes of this step; with `consensus`, the paper's
///     eq. 19-20 over the maps as they were at the start of the exchange, ω_ii = 1 − |ζ_i|/N,
///     ω_ij = 1/N;
///  3. the Voronoi cell of q_i = φ(p_i) in Q̂ among the neighbours it knows, its mass and centroid
///     C̄_i under γ_i(φ⁻¹(ω))|det Jφ⁻¹(ω)| by one gather over the push-forward (default) or
///     the pull-back table (eq. 29, Quadrature);
///  4. control: u = −k·Jφ(p)⁻¹(φ(p) − C̄) (eq. 31-33), speed saturation (eq. 34), turn limit
///     (eq. 35-37), safety step (no segment ever enters an obstacle), and the stage switch T1→T2
///     (eq. 8).
/// Cost per step: O(FoV) sensing, O(N·k·FoV) fusion (O(Σ touched cells of the neighbourhoods)
/// with `consensus`), and about one pass over the density grid in total for the centroids
/// (Voronoi cells partition Q̂ when UAVs know
/// their Voronoi neighbours), so the step grows with the grid, not with grid × UAVs.

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "diffeomap/runtime/composition.hpp"
#include "diffeomap/runtime/control.hpp"
#include "diffeomap/runtime/coverage.hpp"
#include "diffeomap/runtime/coverage_pattern.hpp"
#include "diffeomap/runtime/makespan.hpp"
#include "diffeomap/runtime/peak_plan.hpp"
#include "diffeomap/runtime/probability_map.hpp"
#include "diffeomap/runtime/roadmap.hpp"
#include "diffeomap/runtime/sensor.hpp"
#include "diffeomap/runtime/swarm_params.hpp"
#include "diffeomap/runtime/transform.hpp"
#include "diffeomap/runtime/uav_state.hpp"

namespace diffeomap::runtime {

/// What a run keeps beside its swarm, saved in the same checkpoint (version 7) so that one
/// versioned, checksummed format holds a whole run: nothing (a swarm its caller senses for), the
/// true targets of cell_centre_sensor, or a ScenarioSearch's ground truth and sensing stream.
struct RunExtras {
  enum class Kind : std::uint8_t {
    none = 0,       ///< the swarm only
    simulated = 1,  ///< cell_centre_sensor's true targets
    scenario = 2,   ///< a ScenarioSearch: its GroundTruth and sensing stream
  };
  Kind kind = Kind::none;
  std::vector<Point2> targets;             ///< simulated and scenario: the true targets, map unit
  std::vector<Point2> means;               ///< scenario: the expected positions μ_k, map unit
  std::vector<Point2> start_positions;     ///< scenario: the initial UAV positions, map unit
  std::vector<double> start_headings_rad;  ///< scenario: their headings, radians from +x
  std::string sensing_state;               ///< scenario: the sensing stream (mt19937_64's <<)
  bool moving = false;                     ///< scenario: the targets move (targets.motion)
  std::vector<Point2> target_drifts;       ///< scenario, moving: the drift of all or of each target, unit/s
  double target_diffusion = 0.0;           ///< scenario, moving: D, unit²/s
  std::string motion_state;                ///< scenario, moving: the motion stream (mt19937_64's <<)
};

/// Sensing callback: given UAV `uav` and the cells in its field of view (with P(D|Z) of eq. 2),
/// write 1 into outcomes[k] when the sensor reports a detection in cells[k], else 0 (pre-filled
/// with 0). Called once per UAV per step, in UAV order, before any map changes.
using Sensor = std::function<void(int uav, Span<const FovCell> cells, Span<std::uint8_t> outcomes)>;

/// What a step is given besides the sensor.
struct StepOptions {
  /// Per UAV, the caller's desired velocity in the map frame (x, y), unit/s, instead of the
  /// swarm's own control; empty: the swarm's control. The data must outlive the call.
  Span<const Vector2> velocities;
};

/// A swarm running the cooperative search. Not thread-safe (one thread steps it); the Transform
/// it holds may be shared with other swarms and threads.
class Swarm {
 public:
  /// Builds the search: the probability grid over bbox(Q) (cells whose centre is not in F are
  /// blocked), the prior, the Lloyd gather table of the quadrature (once), and one map per UAV.
  /// @param transform the transformation (shared, immutable)
  /// @param params  search parameters
  /// @param uavs    initial states (position in F, heading); at least one
  /// @throws diffeomap::Error (one line naming the value) on a null transform, no UAVs, a cell
  ///         size, Δt or v_max that is not finite and > 0, a negative θ_max or clearance, a
  ///         roadmap margin not above the clearance, a grid of over kMaxSearchCells cells, or a
  ///         UAV that does not start in F (or has a non-finite heading), or a composer that gives
  ///         no routing, no fusion or no goal source
  /// @param composer builds the swarm's parts (goal sources, routing, fusion); compose() builds
  ///                 the ones `params` asks for
  Swarm(std::shared_ptr<const Transform> transform, SwarmParams params, std::vector<UavState> uavs,
        const Composer& composer = compose);

  /// One step: sensing (the Sensor's outcomes for the cells view(i) returns now), own-map
  /// update, declarations and fusion, then the motion. By default the swarm's parts choose where
  /// the UAVs fly (goal, routing, control law); with StepOptions::velocities the caller does, and
  /// UAV i's desired velocity goes through the same chain as the built-in control's: speed
  /// saturation (eq. 34, ‖u‖ ≤ v_max), turn limit (eq. 35-37, θ_max from the previous input) and
  /// the safety step (the segment p_k → p_{k+1} stays in F, at least δ/2 from ∂F), so no input can
  /// take a UAV into an obstacle or out of Q. A UAV the safety step holds yaws towards its
  /// desired direction (by at most θ_max). With velocities no Voronoi cell or centroid is
  /// computed, and the stage (T1/T2), goal, cell mass and route state of every UAV are left as
  /// they were.
  /// @param sensor  detections: the caller's own, or a built-in model's (sensor_from,
  ///                cell_centre_sensor)
  /// @throws diffeomap::Error when velocities are given and their count is not size() or a
  ///         component is not finite (the swarm is left as it was)
  StepReport step(const Sensor& sensor, const StepOptions& options = {});
  /// The built-in cell-centre model (CellCentreModel) on the swarm's own generator, as a Sensor:
  /// a cell holding one of `targets` reports a detection with P(D|Z) (eq. 2), any other cell
  /// with p_a. The Sensor refers to this swarm, which must outlive it.
  /// @param targets true target positions, unit (the caller removes the ones it counts as found)
  Sensor cell_centre_sensor(const std::vector<Point2>& targets);

  /// The cells UAV i sees from its current pose (what step() will pass to the Sensor for it).
  std::vector<FovCell> view(int uav) const;

  /// Number of UAVs.
  int size() const { return static_cast<int>(uavs_.size()); }
  /// UAV states.
  const std::vector<UavState>& uavs() const { return uavs_; }
  /// UAV i's probability map.
  const ProbabilityMap& probability_map(int uav) const { return probability_maps_[uav]; }
  /// The shared grid, blocked mask and prior.
  const SearchGrid& search_grid() const { return *grid_; }
  /// The Lloyd-step gather table of Quadrature::pullback.
  /// Requires params().quadrature == Quadrature::pullback.
  const ResamplingTable& resampling_table() const {
    DIFFEOMAP_ASSERT(table_ != nullptr, "the swarm uses the push-forward quadrature");
    return *table_;
  }
  /// The Lloyd-step gather table of Quadrature::pushforward.
  /// Requires params().quadrature == Quadrature::pushforward.
  const PushforwardTable& pushforward_table() const {
    DIFFEOMAP_ASSERT(push_ != nullptr, "the swarm uses the pull-back quadrature");
    return *push_;
  }
  /// The transformation.
  const Transform& transform() const { return *transform_; }
  /// Parameters.
  const SwarmParams& params() const { return params_; }
  /// Field-of-view rectangle (eq. 1) for the parameters.
  const FovShape& fov_shape() const { return fov_; }
  /// Steps done so far.
  int steps() const { return step_; }
  /// Every declaration so far, in order (one per cell).
  const std::vector<Declaration>& declarations() const { return declarations_; }
  /// The belief-peak plan (GoalPlan::peaks; empty and never planned otherwise).
  const PeakPlan& peak_plan() const { return parts_.peak_plan ? parts_.peak_plan->plan() : no_plan_; }
  /// The coverage pattern's chunks (CoveragePattern::spiral; empty otherwise).
  const std::vector<PatternChunk>& pattern_chunks() const {
    const SpiralGoal* s = parts_.peak_plan ? parts_.peak_plan->pattern() : nullptr;
    return s ? s->chunks() : no_chunks_;
  }
  /// Per UAV, the chunks (indices into pattern_chunks()) it is to fly, in order; a UAV with a
  /// planned peak has none.
  const std::vector<std::vector<int>>& pattern_tours() const {
    const SpiralGoal* s = parts_.peak_plan ? parts_.peak_plan->pattern() : nullptr;
    return s ? s->tours() : no_tours_;
  }
  /// The swarm's random generator (used by cell_centre_sensor; saved in checkpoints).
  std::mt19937_64& rng() { return rng_; }

  /// The checkpoint format's version, stored after the magic; restore() reads only this one.
  /// 2: quadrature; 3: turn limit and camera angles in radians; 4: the belief-peak plan
  /// (GoalPlan::peaks); 5: its peak reference; 6: the coverage pattern and its chunk tours;
  /// 7: the run's extras (RunExtras); 8: the targets' motion and its prediction, and a scenario
  /// run's moving truth.
  static constexpr std::uint32_t kCheckpointVersion = 8;
  /// CoveragePattern::spiral: points every this many probability cells of arc along a spiral
  /// (half a cell, so that every cell the lane crosses holds one).
  static constexpr double kPatternSpacingCells = SpiralGoal::kSpacingCells;

  /// Writes the whole search state (parameters, UAV states, stages, maps, declarations, step
  /// count, generator) as a Boost.Serialization binary archive, with the map's fingerprint.
  /// @param extras what the run keeps beside the swarm (ScenarioSearch::save passes its own)
  void save(std::ostream& out, const RunExtras& extras = {}) const;
  /// Rebuilds a swarm from save()'s output on the same map; it continues bit for bit.
  /// @param extras   if not null, receives the run's extras saved with it
  /// @param composer the composer the saved swarm was built with: the checkpoint holds the state
  ///                 of the built-in parts (the belief-peak plan, the pattern's tours), not of an
  ///                 embedder's own goal sources
  /// @throws diffeomap::Error when the archive is damaged or was saved on another map
  static Swarm restore(std::shared_ptr<const Transform> map, std::istream& in, RunExtras* extras = nullptr,
                       const Composer& composer = compose);
  /// The checksum of a checkpoint payload (64-bit FNV-1a), as save() stores it in bytes 20-27 of
  /// the envelope (after the 8-byte magic, the 4-byte version and the 8-byte payload size); for
  /// tools, tests and fuzzers that write or repair checkpoints.
  /// @param payload the bytes after the 28-byte envelope
  static std::uint64_t checkpoint_checksum(const std::string& payload);
  /// save() to a file, atomically (temporary file, then rename).
  /// @throws diffeomap::Error when the file cannot be written
  void save_file(const std::string& path) const;
  /// restore() from a file.
  /// @throws diffeomap::Error when the file cannot be read or is invalid
  static Swarm restore_file(std::shared_ptr<const Transform> map, const std::string& path);

  /// The parts this swarm is composed of (composition.hpp).
  const Composition& composition() const { return parts_; }

 private:
  friend struct CheckpointAccess;
  /// What fly() did to one UAV.
  struct Flight {
    SafetyAction action = SafetyAction::none;  // the safety step's verdict
    Vector2 applied{0.0, 0.0};                 // (p_{k+1} − p_k)/Δt, unit/s
    double heading_before = 0.0;               // θ_k, radians
    bool yawed = false;                        // held by the safety step, it yawed towards desired
  };
  /// The generators q_j = φ(p_j) and Jφ(p_j) at the start of the step; valid[j] = 0 (and q_j =
  /// p_j, J = I) where φ is undefined.
  struct Generators {
    std::vector<Point2> q;
    std::vector<Matrix2> jacobian;
    std::vector<std::uint8_t> valid;
  };
  /// Where the control law steers: q in Q̂ and its preimage p in F (the airframe's aim).
  struct Aim {
    Point2 q;
    Point2 p;
  };
  /// GoalMode::footprint: the line of approach and the stand-off aim (none: aim at the goal).
  struct FootprintAim {
    Vector2 approach;
    std::optional<Aim> aim;
  };
  /// The stage rule's verdict (eq. 8) and the new count of steps at the goal.
  struct StageCheck {
    bool switch_now = false;
    int still_steps = 0;
  };

  /// What the parts read of the swarm during a step.
  SearchContext context() const;
  // Step 0 of step(), for targets that move: every map's prediction since the last one.
  void predict_maps();
  // Steps 1-3 of step(): sensing, own-map update and declarations, neighbours, fusion.
  StepReport sense_and_fuse(const Sensor& sensor, std::vector<std::vector<int>>& neighbours);
  // Sensing and own-map update of UAV i; its declarations go into the report.
  void sense(int uav, const Sensor& sensor, StepReport& report);
  // Steps 4-5 of step(): per UAV, its Voronoi cell, goal, aim, flight and stage switch.
  void control(const std::vector<std::vector<int>>& neighbours, StepReport& report);
  Generators generators() const;
  // Mass, centroid and peak of UAV i's Voronoi cell in Q̂ among its neighbours' generators.
  CellMoments cell_moments(int uav, const std::vector<Point2>& q, const std::vector<int>& neighbours) const;
  /// The first goal the composition's sources give UAV i.
  Goal goal_of(const SearchContext& context, int uav, const CellMoments& moments) const;
  /// The desired velocity towards a goal (unit/s), routed; updates the UAV's goal, approach and
  /// detour. `have_goal` false: it hovers.
  Vector2 desired_velocity(UavState& u, const Goal& goal, bool have_goal, const Generators& g, int uav) const;
  FootprintAim footprint_aim(const UavState& u, const Point2& previous_goal) const;
  // Saturation, turn limit and safety step of UAV i's desired velocity (unit/s); moves it, sets its
  // velocity and heading, and records the move in the report.
  Flight fly(int uav, const Vector2& desired, StepReport& report);
  // GoalMode::footprint: whether a UAV that has flown yaws towards its goal.
  bool looks_at_goal(const UavState& u, const Flight& f, bool have_goal) const;
  StageCheck stage_check(const UavState& u, bool have_goal) const;
  // After UAV i flew: the stage switch T1 → T2 (eq. 8).
  void switch_stage(int uav, bool have_goal);

  std::shared_ptr<const Transform> transform_;
  SwarmParams params_;
  FovShape fov_;
  std::shared_ptr<SearchGrid> grid_;
  std::shared_ptr<const ResamplingTable> table_;   // Quadrature::pullback only
  std::shared_ptr<const PushforwardTable> push_;   // Quadrature::pushforward only
  std::vector<UavState> uavs_;
  std::vector<ProbabilityMap> probability_maps_;  // one per UAV
  std::vector<Declaration> declarations_;
  std::vector<std::uint8_t> declared_;  // per cell: declared by the swarm
  std::mt19937_64 rng_;
  int step_ = 0;
  double prior_peak_tp_ = 0.0;          // the prior's largest TP (derived from the grid)
  Composition parts_;
  PeakPlan no_plan_;                                // peak_plan() without a belief-peak plan
  std::vector<PatternChunk> no_chunks_;             // pattern_chunks() without a spiral
  std::vector<std::vector<int>> no_tours_;          // pattern_tours() without a spiral
  std::vector<std::vector<std::int32_t>> found_;    // found cells each UAV knows
  // scratch (not state)
  std::vector<std::vector<FovCell>> seen_;           // this step's cells per UAV
  std::vector<std::vector<std::uint8_t>> outcomes_;  // this step's outcomes per UAV
};

/// A detection model as a step's Sensor: model.detect() from each UAV's current position, drawing
/// from `rng`. The Sensor refers to `swarm` and `rng`, which must outlive it; it shares `model`.
Sensor sensor_from(std::shared_ptr<const DetectionModel> model, const Swarm& swarm, std::mt19937_64& rng);

}  // namespace diffeomap::runtime
