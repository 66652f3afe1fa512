#pragma once
/// @file swarm.hpp
/// A swarm of UAVs running the paper's cooperative search on a Transform (usually a loaded Map).
/// Units: km, s, km/s, radians (unless a name says _deg).
///
/// One call to Swarm::step does, for every UAV, in this order:
///  1. sensing: the cells in its field of view (eq. 1) get detection outcomes (from the caller's
///     Sensor callback, or from the built-in simulated sensor), and its own map is updated
///     (`cell` or `fov` rule) and may declare targets;
///  2. fusion with the UAVs within comm_range_km, synchronous (FusionRule): by default each UAV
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

#include "diffeomap/runtime/control.hpp"
#include "diffeomap/runtime/coverage.hpp"
#include "diffeomap/runtime/coverage_pattern.hpp"
#include "diffeomap/runtime/makespan.hpp"
#include "diffeomap/runtime/peak_plan.hpp"
#include "diffeomap/runtime/probability_map.hpp"
#include "diffeomap/runtime/roadmap.hpp"
#include "diffeomap/runtime/sensor.hpp"
#include "diffeomap/runtime/transform.hpp"

namespace diffeomap::runtime {

/// When a UAV switches from stage T1 (γ = TP) to T2 (γ = I).
enum class StageSwitch : std::uint8_t {
  position,     ///< default, the paper: ‖p − φ⁻¹(C̄)‖ < stop_tolerance_km for stop_steps steps
  information,  ///< engineering option: Σ|ΔTP| of its own looks over the last stagnation_steps
                ///< steps is below stagnation_change (stagnation by information gain)
};

/// Which point the control law steers onto the centroid.
enum class GoalMode : std::uint8_t {
  airframe,   ///< default, the paper: the UAV position p
  footprint,  ///< engineering option: the airframe aims at the point d̄ = (d_x1 + d_x2)/2 short
              ///< of the goal g = φ⁻¹(C̄) on its line of approach, so it arrives facing g with the
              ///< sensor footprint (not the airframe) on it. The line of approach is fixed within
              ///< 2 d̄ of g (UavState::approach) and turned, in steps of 22.5°, while that point
              ///< lies outside F; if no turn helps, the airframe aims at g. A UAV slower than
              ///< look_speed_fraction·v_max whose goal is within the footprint's reach
              ///< [d_x1, d_x2] yaws towards g (by at most θ_max a step), so a hovering UAV looks at
              ///< its goal. The position stage rule then measures the footprint centre's distance
              ///< to g
};

/// How neighbours fuse their maps.
/// The default is `observations`: it scales (O(N·k·FoV) a step, against O(N·k·touched cells)) and
/// finds more targets in the simulator (docs/runtime.md has the numbers); `consensus` is the
/// paper's rule, kept for reproducing it.
enum class FusionRule : std::uint8_t {
  consensus,     ///< the paper's eq. 19-20: TP_i ← Σ_j ω_ij TP_j over the cells where the
                 ///< neighbourhood's maps differ (cost O(N·k·cells touched so far))
  observations,  ///< default: each UAV applies its neighbours' sensor outcomes of this step with
                 ///< the same Bayes update (decentralised Bayesian fusion) and merges their
                 ///< found-target lists; cost O(N·k·FoV), independent of how much was searched
};

/// Which point of its Voronoi cell a UAV heads for.
enum class GoalPick : std::uint8_t {
  centroid,  ///< default, the paper: the centroid C̄ of eq. 29-30
  greedy,    ///< engineering option: the sample with the largest γ in the cell (a probability
             ///< cell with the push-forward quadrature, a density node with the pull-back one:
             ///< the cell's most likely target), which avoids the stall of a centroid that sits
             ///< between truncated Gaussians (search.md); mass and Voronoi cell are unchanged.
             ///< The UAV keeps its previous goal sample while its γ is at least commit_ratio ×
             ///< the cell's peak (hysteresis: no flip-flop between peaks as the cells move)
};

/// Where a UAV's goal comes from.
enum class GoalPlan : std::uint8_t {
  voronoi,  ///< default, the paper: from its own Voronoi cell (GoalPick)
  peaks,    ///< engineering option, the belief-peak plan: the swarm extracts the uncleared peaks
            ///< of its fused belief (belief_peaks: TP averaged over the UAVs' maps ≥ peak_share ×
            ///< the prior's largest TP, at least peak_separation_km apart, at most plan_max_peaks)
            ///< and assigns them to the UAVs by a min-makespan plan with visiting orders
            ///< (makespan.hpp) over roadmap path lengths (straight lines without a roadmap); a
            ///< UAV's goal is its first planned peak (footprint stand-off, looks and confirmation
            ///< as for any goal). The plan is kept while the set of peaks is unchanged (each
            ///< planned peak still has a fresh one within peak_separation_km, which it follows,
            ///< and no new one appeared); when it changes, or replan_s after the last plan, the
            ///< new min-makespan plan replaces the current one (its tours on the surviving
            ///< peaks, new peaks appended greedily) only if it is shorter by plan_hysteresis,
            ///< so goals do not flip. A UAV without a planned peak falls back on GoalPick. The
            ///< plan is centralised over the maps of all UAVs (it assumes they are shared)
};

/// What the belief-peak plan (GoalPlan::peaks) counts as a peak: the level that a peak's fused TP
/// must reach is peak_share × a reference TP.
enum class PeakReference : std::uint8_t {
  prior,      ///< default: the prior's largest TP. Once the peaks near the prior's means are
              ///< visited and cleared, the belief left around them (targets drawn σ away) lies
              ///< below that level, and the UAVs fall back on GoalPick
  exhausted,  ///< engineering option: the prior's largest TP while any peak reaches that level;
              ///< when none does, the current fused belief's largest uncleared TP, so the rings
              ///< around cleared discs become peaks and are planned like the first ones. Runs in
              ///< which some peak stays above the prior's level until the end plan as `prior`
};

/// What a UAV without a planned peak flies under the belief-peak plan (GoalPlan::peaks).
enum class CoveragePattern : std::uint8_t {
  none,    ///< default: it falls back on GoalPick (its Voronoi cell)
  spiral,  ///< engineering option: spirals outward from each of the prior's means to
           ///< pattern_radius_sigma × σ, lanes one swath (2 d_y) apart, cut into chunks of
           ///< pattern_chunk_km of arc (coverage_pattern.hpp). Each UAV holds one chunk until no
           ///< map has a point of it left unobserved (kept while a peak diverts it); a UAV
           ///< without one takes, best pair first, the open chunk with the most unseen fused TP
           ///< (expected detections) per step of travel plus flight. A UAV without a planned peak
           ///< flies at v_max towards its chunk's first point whose cell no map has observed
           ///< (pattern_goal), on the roadmap when it is hidden. Peaks (the means, and candidates
           ///< lifted by positive looks) come first; once none reaches the prior's level, the
           ///< highest looked-at cell of the discs at the means is one more while its fused TP is
           ///< at least half the prior's top (a mean target whose looks were mixed)
};

/// How a UAV heads for a goal hidden behind an obstacle.
enum class RouteMode : std::uint8_t {
  direct,   ///< default, the paper: the control law towards the goal, whatever lies between
  roadmap,  ///< engineering option: a UAV whose goal is hidden behind an obstacle, or whose last
            ///< step the safety step had to cut (pressed against a wall), detours: it flies at
            ///< full speed, in F, towards the farthest visible vertex of the shortest path on a
            ///< visibility roadmap (the goal itself once in sight), until the goal is in sight
            ///< and closer than route_release_km; then the control law resumes (roadmap.hpp
            ///< says why the law alone gets stuck)
};

/// How the Lloyd step integrates the transformed density over a Voronoi cell of Q̂ (eq. 29).
enum class Quadrature : std::uint8_t {
  pushforward,  ///< default: every free probability-map cell is one sample at φ(centre), weight
                ///< ΔA_P (PushforwardTable): each cell counts exactly once, and a greedy goal is
                ///< a cell centre in F
  pullback,     ///< samples at the density-node centres ω_n, weight |det Jφ⁻¹(ω_n)|·ΔA_Q
                ///< (ResamplingTable, tabulated offline in the .dmap); misses cells where φ
                ///< squeezes F between two node preimages (next to collapsed obstacles)
};

/// Everything that parameterises a search (a scenario file maps onto it).
struct SwarmParams {
  SensorParams sensor;                ///< field of view and detection model (Table 1)
  MapParams probability_map;          ///< each UAV's probability map: update rule, confirmation
                                      ///< looks, clear radius
  ControlParams control;              ///< gain, Δt, v_max, θ_max, safety margin
  double cell_km = 0.1;               ///< probability-map cell size over bbox(Q), km
  int density_side = 0;               ///< density cells per side of Q̂ (≤ 0 = probability cells
                                      ///< along the longer side of bbox(Q)); a checkpoint is only
                                      ///< restored with side² ≤ max(64 × cells, 4096²)
  Quadrature quadrature = Quadrature::pushforward;  ///< how eq. 29 is summed over a cell
  double comm_range_km = 5.0;         ///< R_C: UAVs closer than this exchange maps and positions
  FusionRule fusion = FusionRule::observations;  ///< observation sharing or eq. 19-20
  PriorKind prior = PriorKind::paper; ///< targets.prior
  std::vector<Point2> target_means;   ///< μ_k of eq. 38, km
  double sigma_km = 1.0;              ///< σ of eq. 38, km
  StageSwitch stage_switch = StageSwitch::position;  ///< T1→T2 rule
  double stop_tolerance_km = 0.05;    ///< position rule: distance to φ⁻¹(C̄) counted as "reached"
  int stop_steps = 3;                 ///< position rule: consecutive steps at the goal
  double stagnation_change = 0.05;    ///< information rule: Σ|ΔTP| threshold over the window
  int stagnation_steps = 20;          ///< information rule: window length, steps
  GoalMode goal = GoalMode::airframe; ///< which point is steered onto the centroid
  double look_speed_fraction = 0.5;   ///< footprint mode: below this share of v_max a UAV within
                                      ///< [d_x1, d_x2] of its goal g yaws towards g
  GoalPick pick = GoalPick::centroid; ///< centroid (paper) or greedy goal in Q̂
  double commit_ratio = 1.0;          ///< greedy: keep the goal while γ(goal) ≥ this × peak γ
                                      ///< (1: move on only to a strictly higher peak)
  RouteMode route = RouteMode::direct;  ///< direct (paper) or around obstacles on a roadmap
  double route_margin_km = 0.1;       ///< roadmap: how far its nodes sit off the boundary, km
  double route_release_km = 1.0;      ///< roadmap: a detour ends this close to a visible goal, km
  GoalPlan plan = GoalPlan::voronoi;  ///< goals from the Voronoi cell (paper) or a belief-peak plan
  double peak_share = 0.7;            ///< peaks: a peak's fused TP is ≥ this × the prior's largest
                                      ///< TP (0..1]
  PeakReference peak_reference = PeakReference::prior;  ///< peaks: the TP that peak_share scales
  double peak_separation_km = 1.0;    ///< peaks: smallest distance between two peaks, and how far
                                      ///< a planned peak may drift and keep its UAV, km
  int plan_max_peaks = kMaxExactTargets;  ///< peaks: most peaks planned at once (the highest);
                                          ///< beyond kMaxExactTargets the plan is greedy
  double replan_s = 20.0;             ///< peaks: replan at least this often, s (> 0)
  double plan_hysteresis = 0.1;       ///< peaks: a new plan replaces the current one only when its
                                      ///< makespan is shorter by this share [0, 1)
  CoveragePattern pattern = CoveragePattern::none;  ///< peaks: what UAVs without a planned peak fly
  double pattern_radius_sigma = 1.5;  ///< spiral: its radius around each mean, in σ (> 0)
  double pattern_chunk_km = 5.0;      ///< spiral: arc length of one assigned chunk, km (> 0)
  std::uint64_t seed = 1;             ///< seed of the swarm's generator (built-in sensor)
};

/// What a run keeps beside its swarm, saved in the same checkpoint (version 7) so that one
/// versioned, checksummed format holds a whole run: nothing (a swarm its caller senses for), the
/// true targets of step_simulated, or a ScenarioSearch's ground truth and sensing stream.
struct RunExtras {
  enum class Kind : std::uint8_t {
    none = 0,       ///< the swarm only
    simulated = 1,  ///< step_simulated's true targets
    scenario = 2,   ///< a ScenarioSearch: its GroundTruth and sensing stream
  };
  Kind kind = Kind::none;
  std::vector<Point2> targets;             ///< simulated and scenario: the true targets, map unit
  std::vector<Point2> means;               ///< scenario: the expected positions μ_k, map unit
  std::vector<Point2> start_positions;     ///< scenario: the initial UAV positions, map unit
  std::vector<double> start_headings_rad;  ///< scenario: their headings, radians from +x
  std::string sensing_state;               ///< scenario: the sensing stream (mt19937_64's <<)
};

/// The state of one UAV.
struct UavState {
  Point2 position{0.0, 0.0};    ///< p, km (must be in F)
  double heading_rad = 0.0;     ///< θ, radians from +x: the direction of the last motion, or
                                ///< where a UAV that hovers (held by the safety step, or in
                                ///< footprint mode looking at its goal) has yawed to
  Vector2 velocity{0.0, 0.0};   ///< last applied input u_{k−1}, km/s
  Stage stage = Stage::T1;      ///< search stage
  int still_steps = 0;          ///< position rule: consecutive steps at the goal
  Point2 goal{0.0, 0.0};        ///< φ⁻¹(C̄) of the last step, km (where the UAV is heading)
  Vector2 approach{0.0, 0.0};   ///< GoalMode::footprint: unit direction the goal is approached
                                ///< along (fixed within 2 d̄ of the goal; 0: not yet chosen)
  bool detour = false;          ///< RouteMode::roadmap: flying the roadmap instead of the law
  long goal_node = -1;          ///< GoalPick::greedy: the sample it is committed to (−1: none), a
                                ///< density node (pullback) or a table entry (pushforward)
  double cell_mass = 0.0;       ///< mass of its Voronoi cell at the last step
  std::vector<double> recent_change;  ///< information rule: Σ|ΔTP| of the last steps (ring)
};

/// A target declaration.
struct Declaration {
  int step = 0;                 ///< step index at which it was declared (0-based)
  int uav = 0;                  ///< declaring UAV
  std::int32_t cell = 0;        ///< probability-map cell
  Point2 position{0.0, 0.0};    ///< the cell centre, km
};

/// What one step did.
struct StepReport {
  int step = 0;                          ///< index of the step just done (0-based)
  std::vector<Declaration> declared;     ///< new declarations (a cell is declared once per swarm)
  std::vector<SafetyAction> safety;      ///< per UAV: what the safety step did
  std::vector<int> neighbours;           ///< per UAV: number of neighbours within R_C
  std::vector<Segment2> moves;           ///< per UAV: the segment flown p_k → p_{k+1}, km
};

/// Sensing callback: given UAV `uav` and the cells in its field of view (with P(D|Z) of eq. 2),
/// write 1 into outcomes[k] when the sensor reports a detection in cells[k], else 0 (pre-filled
/// with 0). Called once per UAV per step, in UAV order, before any map changes.
using Sensor = std::function<void(int uav, Span<const FovCell> cells, Span<std::uint8_t> outcomes)>;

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
  ///         roadmap margin not above the clearance, a grid of over kMaxScenarioCells cells, or a
  ///         UAV that does not start in F (or has a non-finite heading)
  Swarm(std::shared_ptr<const Transform> transform, SwarmParams params, std::vector<UavState> uavs);

  /// One step with detections from the caller (see Sensor).
  StepReport step(const Sensor& sensor);
  /// One step with outcomes given up front: outcomes[i][k] for the cells view(i) returns now.
  /// @throws diffeomap::Error unless outcomes.size() == uav count and outcomes[i].size() ==
  ///         view(i).size() (the swarm is left as it was)
  StepReport step(const std::vector<std::vector<std::uint8_t>>& outcomes);
  /// One step with the built-in simulated sensor, drawing from the swarm's generator: a cell
  /// holding one of `targets` reports a detection with probability P(D|Z) (eq. 2), any other
  /// cell with probability p_a.
  /// @param targets true target positions, km (the caller removes the ones it counts as found)
  StepReport step_simulated(const std::vector<Point2>& targets);
  /// The built-in simulated sensor of step_simulated as a Sensor (it draws from the swarm's
  /// generator when called), for step_with_velocities.
  /// @param targets true target positions, km
  Sensor simulated_sensor(const std::vector<Point2>& targets);
  /// One step in which the caller, not the Lloyd control, chooses where the UAVs fly. Sensing,
  /// own-map update, declarations and fusion are exactly those of step(sensor); then UAV i's
  /// desired velocity goes through the same chain as the built-in control's: speed saturation
  /// (eq. 34, ‖u‖ ≤ v_max), turn limit (eq. 35-37, θ_max from the previous input) and the safety
  /// step (the segment p_k → p_{k+1} stays in F, at least δ/2 from ∂F), so no input can take a
  /// UAV into an obstacle or out of Q. A UAV the safety step holds yaws towards its desired
  /// direction (by at most θ_max), as in step(). No Voronoi cell or centroid is computed, and the
  /// stage (T1/T2), goal, cell mass and route state of every UAV are left as they were.
  /// @param sensor        detections, as for step(sensor)
  /// @param desired_km_s  per UAV, the desired velocity in the map frame (x, y), km/s
  /// @throws diffeomap::Error unless desired_km_s.size() == size() and every component is
  ///         finite (the swarm is left as it was)
  StepReport step_with_velocities(const Sensor& sensor, const std::vector<Vector2>& desired_km_s);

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
  const PeakPlan& peak_plan() const { return plan_; }
  /// The coverage pattern's chunks (CoveragePattern::spiral; empty otherwise).
  const std::vector<PatternChunk>& pattern_chunks() const { return chunks_; }
  /// Per UAV, the chunks (indices into pattern_chunks()) it is to fly, in order; a UAV with a
  /// planned peak has none.
  const std::vector<std::vector<int>>& pattern_tours() const { return pattern_tours_; }
  /// The swarm's random generator (used by step_simulated; saved in checkpoints).
  std::mt19937_64& rng() { return rng_; }

  /// The checkpoint format's version, stored after the magic; restore() reads only this one.
  /// 2: quadrature; 3: turn limit and camera angles in radians; 4: the belief-peak plan
  /// (GoalPlan::peaks); 5: its peak reference; 6: the coverage pattern and its chunk tours;
  /// 7: the run's extras (RunExtras).
  static constexpr std::uint32_t kCheckpointVersion = 7;
  /// CoveragePattern::spiral: points every this many probability cells of arc along a spiral
  /// (half a cell, so that every cell the lane crosses holds one).
  static constexpr double kPatternSpacingCells = 0.5;

  /// Writes the whole search state (parameters, UAV states, stages, maps, declarations, step
  /// count, generator) as a Boost.Serialization binary archive, with the map's fingerprint.
  /// @param extras what the run keeps beside the swarm (ScenarioSearch::save passes its own)
  void save(std::ostream& out, const RunExtras& extras = {}) const;
  /// Rebuilds a swarm from save()'s output on the same map; it continues bit for bit.
  /// @param extras if not null, receives the run's extras saved with it
  /// @throws diffeomap::Error when the archive is damaged or was saved on another map
  static Swarm restore(std::shared_ptr<const Transform> map, std::istream& in, RunExtras* extras = nullptr);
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

 private:
  friend struct CheckpointAccess;
  struct Pending {
    std::vector<std::int32_t> cell;
    std::vector<double> tp;
    std::vector<std::uint8_t> flags;
  };
  // FusionRule::consensus (eq. 19-20) and FusionRule::observations.
  void fuse_consensus(const std::vector<std::vector<int>>& neighbours);
  void fuse_observations(const std::vector<std::vector<int>>& neighbours);
  /// What fly() did to one UAV.
  struct Flight {
    SafetyAction action = SafetyAction::none;  // the safety step's verdict
    Vector2 applied{0.0, 0.0};                 // (p_{k+1} − p_k)/Δt, km/s
    double heading_before = 0.0;               // θ_k, radians
    bool yawed = false;                        // held by the safety step, it yawed towards desired
  };
  // Steps 1-3 of step(): sensing, own-map update and declarations, neighbours, fusion.
  StepReport sense_and_fuse(const Sensor& sensor, std::vector<std::vector<int>>& neighbours);
  // Steps 4-5 of step(): per UAV, its Voronoi cell, goal, aim, flight and stage switch.
  void control(const std::vector<std::vector<int>>& neighbours, StepReport& report);
  /// The generators q_j = φ(p_j) and Jφ(p_j) at the start of the step; valid[j] = 0 (and q_j =
  /// p_j, J = I) where φ is undefined.
  struct Generators {
    std::vector<Point2> q;
    std::vector<Matrix2> jacobian;
    std::vector<std::uint8_t> valid;
  };
  Generators generators() const;
  // Mass, centroid and peak of UAV i's Voronoi cell in Q̂ among its neighbours' generators.
  CellMoments cell_moments(int uav, const std::vector<Point2>& q, const std::vector<int>& neighbours) const;
  /// The point a UAV heads for (GoalPick): in Q̂, in F when known without φ⁻¹, and the
  /// greedy sample it commits to (UavState::goal_node, unchanged for the centroid).
  struct Target {
    Point2 q;
    std::optional<Point2> p;
    long node = -1;
  };
  Target pick_target(int uav, const CellMoments& moments) const;
  /// GoalPlan::peaks: the first planned peak of UAV i (node −1), or nullopt when it has none or
  /// φ is undefined there.
  std::optional<Target> planned_target(int uav) const;
  /// CoveragePattern::spiral: UAV i's pattern point (its first chunk's pattern_goal), or nullopt
  /// when it has a planned peak or no chunk.
  std::optional<Point2> pattern_point(int uav) const;
  /// CoveragePattern::spiral, once no peak reaches the prior's level: the highest peak among the
  /// cells whose prior reaches that level (the discs at the means) and that some map has observed
  /// (fused TP ≥ peak_share × the largest such TP, itself at least kLookedPeakFloor × the prior's
  /// top), or none. A target at a mean whose looks were mixed sinks below the level and the
  /// pattern counts its cell as seen: nothing else would bring a UAV back to it. Cells seen empty
  /// sink under the floor, so with targets away from the means no UAV is held there.
  std::vector<std::int32_t> looked_peak(const std::vector<double>& fused) const;
  /// CoveragePattern::spiral: the chunks around the prior's means and the cells of their points
  /// (from the parameters and F, so a restored swarm rebuilds them).
  void build_pattern();
  /// CoveragePattern::spiral: drops the chunks every point of which is seen from the tours and
  /// reassigns the rest when the UAVs without a planned peak changed or one of them has no chunk
  /// left (see CoveragePattern::spiral).
  void update_pattern();
  /// Whether some UAV's map has observed the cell of point k of chunk j.
  bool pattern_seen(int chunk, std::size_t k) const;
  /// A chunk with unseen points: its first unseen point, the fused TP summed over its unseen
  /// points (the belief mass its flight would look at) and their arc, steps at v_max.
  struct OpenChunk {
    int chunk = 0;
    Point2 first{0.0, 0.0};
    double mass = 0.0;
    double arc_steps = 0.0;
  };
  std::vector<OpenChunk> open_chunks() const;
  /// The chunk of each UAV: each keeps its chunk of `current` while it has unseen points; the
  /// others take, best pair first, the open chunk with the largest mass per step of travel and
  /// flight (OpenChunk), one each.
  std::vector<std::vector<int>> assign_chunks(const std::vector<std::vector<int>>& current) const;
  /// The desired velocity of a UAV flying its pattern towards `point`: v_max straight at it, or
  /// the roadmap's detour when it is hidden (sets u.detour), km/s.
  Vector2 pattern_velocity(UavState& u, const Point2& point) const;
  /// GoalPlan::peaks: extracts the peaks of the fused belief and keeps, follows or replaces the
  /// plan (see GoalPlan::peaks).
  void update_plan();
  /// GoalPlan::peaks: the cells of the fused belief's current peaks, at the level that
  /// peak_reference sets (belief_peaks).
  std::vector<std::int32_t> plan_peak_cells() const;
  /// The plan that replaces the current one when the peaks changed or the plan is due: the
  /// min-makespan plan over `fresh`, unless the current plan carried over (its tours on the
  /// peaks `match` pairs, the unpaired fresh peaks appended greedily) is within plan_hysteresis.
  PeakPlan replan(const std::vector<Point2>& fresh, const std::vector<int>& match) const;
  /// Tour costs of visiting `peaks` from the UAVs' positions, steps at v_max.
  TourCosts plan_costs(const std::vector<Point2>& peaks) const;
  /// Lengths of the ways from each of `from` to each of `to`, entry [i][j]: the roadmap's
  /// shortest path with a roadmap (straight where it has none), else straight, km.
  std::vector<std::vector<double>> travel_km(const std::vector<Point2>& from, const std::vector<Point2>& to) const;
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
  FootprintAim footprint_aim(const UavState& u, const Point2& previous_goal) const;
  /// RouteMode::roadmap: the desired velocity (km/s) and whether the UAV is on a detour.
  struct Route {
    Vector2 desired;
    bool detour = false;
  };
  Route route(const UavState& u, const Point2& aim_p, const Vector2& law_velocity) const;
  // Saturation, turn limit and safety step of UAV i's desired velocity (km/s); moves it, sets its
  // velocity and heading, and records the move in the report.
  Flight fly(int uav, const Vector2& desired, StepReport& report);
  // GoalMode::footprint: whether a UAV that has flown yaws towards its goal.
  bool looks_at_goal(const UavState& u, const Flight& f, bool have_goal) const;
  /// The stage rule's verdict (eq. 8) and the new count of steps at the goal.
  struct StageCheck {
    bool switch_now = false;
    int still_steps = 0;
  };
  StageCheck stage_check(const UavState& u, bool have_goal) const;

  std::shared_ptr<const Transform> transform_;
  SwarmParams params_;
  FovShape fov_;
  std::shared_ptr<SearchGrid> grid_;
  std::shared_ptr<const ResamplingTable> table_;   // Quadrature::pullback only
  std::shared_ptr<const PushforwardTable> push_;   // Quadrature::pushforward only
  std::shared_ptr<const Roadmap> roadmap_;  // RouteMode::roadmap only
  std::vector<UavState> uavs_;
  std::vector<ProbabilityMap> probability_maps_;  // one per UAV
  std::vector<Declaration> declarations_;
  std::vector<PatternChunk> chunks_;                 // CoveragePattern::spiral only
  std::vector<std::vector<std::int32_t>> chunk_cells_;  // per chunk, the cell of each point
  std::vector<std::vector<int>> pattern_tours_;      // per UAV: chunk indices, flying order
  std::vector<std::uint8_t> declared_;  // per cell: declared by the swarm
  std::mt19937_64 rng_;
  int step_ = 0;
  PeakPlan plan_;                       // GoalPlan::peaks
  double prior_peak_tp_ = 0.0;          // the prior's largest TP (derived from the grid)
  // scratch (not state)
  std::vector<int> stamp_;
  int stamp_counter_ = 0;
  std::vector<Pending> pending_;
  std::vector<std::vector<FovCell>> seen_;           // this step's cells per UAV
  std::vector<std::vector<std::uint8_t>> outcomes_;  // this step's outcomes per UAV
  std::vector<std::vector<std::int32_t>> found_;     // found cells each UAV knows (observations rule)
};

}  // namespace diffeomap::runtime
