#pragma once
/// @file scenario.hpp
/// Scenario files: the JSON parameter sets of a search experiment (samples/scenario*.json),
/// Table 1 of the paper plus the target means. The schema is documented in docs/scenarios.md.
/// Parsing uses nlohmann-json; no CGAL. Every problem is reported as one line naming the file and
/// the JSON path, e.g. "scenario1.json: sensor.p0: must be in (0,1]".

#include <optional>
#include <string>
#include <vector>

#include "diffeomap/formats/environment.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::formats {

/// Where the true targets of a run are placed (`targets.truth`).
enum class TargetTruth {
  mean,    ///< each target exactly at its expected position μ_k
  sampled  ///< each target drawn from N(μ_k, σ²I), redrawn until it lies in the free space
};

/// How the prior probability map is built from the target means (`targets.prior`).
enum class TargetPrior {
  paper,  ///< eq. 38's Gaussian density value used as the cell probability, max over targets
  mass    ///< Bayes-consistent: 1 − Π_k (1 − w_k(c)), w_k(c) the Gaussian mass of cell c
};

/// Orientation of the field-of-view rectangle of eq. 1 (`sensor.fov`).
enum class FovFrame {
  rotated,  ///< the rectangle turns with the UAV's heading (physical reading, default)
  axis      ///< the rectangle is axis aligned, ahead along +x, as eq. 1 is printed
};

/// Form of the Bayesian probability-map update (`sensor.update`, search.md).
enum class MapUpdate {
  cell,  ///< per-cell Bernoulli (occupancy-grid) update, one detection outcome per cell (default)
  fov    ///< eq. 9-18: one FoV-level measurement, map normalised over all cells
};

/// Which search the cooperative algorithm starts from (`coverage.preset`); every other
/// `coverage` field overrides one of its choices. docs/scenarios.md lists what each sets.
enum class CoveragePreset {
  engineered,  ///< "engineered" (default): every change of docs/results.md's ablation
  paper,       ///< "paper": the literal Algorithm 1
  paper_min    ///< "paper-min": the literal method with the fewest changes that reach 94 % (forward ablation)
};

/// "mean" / "sampled".
const char* to_string(TargetTruth v);
/// "paper" / "mass".
const char* to_string(TargetPrior v);
/// "rotated" / "axis".
const char* to_string(FovFrame v);
/// "cell" / "fov".
const char* to_string(MapUpdate v);
/// "engineered" / "paper" / "paper-min".
const char* to_string(CoveragePreset v);

/// How the true targets move (`targets.motion`, optional; absent: they stand still). Each target
/// moves by its drift plus a Brownian step of variance 2·D·dt per axis every dt, reflected off
/// the obstacles and the region's edge. Lengths in the environment's unit (metres for geographic
/// scenarios).
struct TargetMotion {
  std::vector<Vector2> drift;  ///< `drift`: [vx, vy] for every target, or one per target; unit/s
  double diffusion = 0.0;      ///< `diffusion`: D, unit²/s (≥ 0)
  /// Target k's drift (the one for all, or its own).
  Vector2 drift_of(std::size_t k) const { return drift.size() == 1 ? drift[0] : drift[k]; }
  /// The mean drift over `targets` targets (what the probability maps predict with).
  Vector2 mean_drift(std::size_t targets) const;
};

/// A UAV's planar pose.
struct Pose2 {
  Point2 position{0.0, 0.0};  ///< in the environment's unit
  double heading_rad = 0.0;   ///< counter-clockwise from +x, radians
};

/// Knobs of the cooperative-search algorithm (`coverage`, optional). Unset fields take the value
/// of the preset (CoveragePreset). docs/scenarios.md lists the presets.
struct CoverageOptions {
  CoveragePreset preset = CoveragePreset::engineered;  ///< `preset`
  std::optional<std::string> goal;            ///< `goal`: "airframe" or "footprint"
  std::optional<std::string> stage_switch;    ///< `stage_switch`: "position" or "information"
  std::optional<std::string> pick;            ///< `pick`: "centroid" or "greedy" goal in Q̂
  std::optional<std::string> fusion;          ///< `fusion`: "consensus" (eq. 19-20) or "observations"
  std::optional<int> confirm_looks;           ///< `confirm_looks`: positive looks after P_max (≥ 0)
  std::optional<double> found_clear_radius;   ///< `found_clear_radius_km`, environment unit (≥ 0)
  std::optional<double> gain;                 ///< `gain`: k of eq. 31, 1/s (> 0)
  std::optional<int> density_side;            ///< `density_side`: density cells per side (≥ 0)
  std::optional<double> stop_tolerance;       ///< `stop_tolerance_km`, environment unit (> 0)
  std::optional<int> stop_steps;              ///< `stop_steps` (≥ 1)
  std::optional<double> stagnation_change;    ///< `stagnation_change`: Σ|ΔTP| threshold (≥ 0)
  std::optional<int> stagnation_steps;        ///< `stagnation_steps` (≥ 1)
  std::optional<double> clearance;            ///< `clearance_km`: safety margin δ, environment unit (> 0);
                                              ///< geographic scenarios default to kGeoClearanceM
  std::optional<std::string> quadrature;      ///< `quadrature`: "pushforward" or "pullback" (eq. 29 sum)
  std::optional<std::string> route;           ///< `route`: "direct" or "roadmap" (detour around obstacles)
  std::optional<double> look_speed;           ///< `look_speed`: footprint mode yaws below this × v_max (0..1)
  std::optional<double> commit_ratio;         ///< `commit_ratio`: greedy goal hysteresis (0..1]
  std::optional<double> candidate_tp;         ///< `candidate_tp`: in T2, TP ≥ this keeps γ = TP (0: off)
  std::optional<std::string> plan;            ///< `plan`: "voronoi" (goal from the Voronoi cell) or
                                              ///< "peaks" (belief-peak min-makespan plan)
  std::optional<double> peak_share;           ///< `peak_share`: a peak's TP ≥ this × the prior's largest (0..1]
  std::optional<std::string> peak_reference;  ///< `peak_reference`: "prior" (peak_share × the prior's
                                              ///< top) or "exhausted" (× the current fused top once
                                              ///< no peak reaches the prior's level)
  std::optional<double> replan_s;             ///< `replan_s`: peaks plan replanned at least this often, s (> 0)
  std::optional<double> plan_hysteresis;      ///< `plan_hysteresis`: a new plan must be this much shorter [0..1)
  std::optional<bool> predict;                ///< `predict`: the maps' prediction step for moving targets
  std::optional<int> predict_every;           ///< `predict_every`: steps between predictions (≥ 1)
  std::optional<std::string> pattern;         ///< `pattern`: what UAVs without a planned peak fly, "none"
                                              ///< (their Voronoi goal) or "spiral" (spirals around the means)
  std::optional<double> pattern_radius;       ///< `pattern_radius`: the spirals' radius, in σ (> 0)
  std::optional<double> pattern_chunk;        ///< `pattern_chunk`: arc of one assigned spiral chunk, scenario units (> 0)
};

/// Default safety margin δ (`coverage.clearance_km`) of a geographic scenario, metres: a real
/// UAV is not a point (planar scenarios keep the runtime's 10 cm, a numerical margin).
inline constexpr double kGeoClearanceM = 20.0;

/// A validated scenario. Lengths are converted to the environment's unit (`units`), angles to
/// radians; probabilities are as given.
struct Scenario {
  std::string path;              ///< the scenario file, for messages
  std::string name;              ///< `name`
  std::string environment_path;  ///< `environment`, resolved relative to the scenario file
  Units units = Units::km;       ///< `units`: unit of the environment and of every position here
                                 ///< (m for a geographic scenario: its local frame's metres)
  std::optional<GeoFrame> geo;   ///< geographic scenario (`units` "deg", or absent with a lon/lat
                                 ///< environment): the environment's local frame; the positions
                                 ///< below were given as [lon, lat] and are stored in it, metres

  double dt_s = 1.0;         ///< `time.dt_s`: control period, seconds (> 0)
  double horizon_s = 500.0;  ///< `time.horizon_s`: mission length, seconds (≥ dt_s)

  double cell = 0.1;  ///< `grid.cell_km`: probability-map cell side, environment unit (> 0)

  int uav_count = 5;                 ///< `uavs.count` (1..1000)
  std::vector<Pose2> initial_poses;  ///< `uavs.initial` as a list; empty means "random"
  double speed = 0.1;                ///< `uavs.speed_km_s`: v_max, environment unit per second
  double max_turn_rad = 1.0471975511965976;  ///< `uavs.max_turn_deg`: θ_max per step, (0, π]
  double height_m = 100.0;                    ///< `uavs.height_m`: flight height h, metres

  double alpha_rad = 0.7853981633974483;  ///< `sensor.alpha_deg`: camera tilt α, [0, 90°)
  double beta_rad = 0.5235987755982988;   ///< `sensor.beta_deg`: β of eq. 1, (0, 90°)
  double gamma_rad = 0.5235987755982988;  ///< `sensor.gamma_deg`: γ of eq. 1, (0, 90°)
  double p0 = 0.9;           ///< `sensor.p0`: P0 of eq. 2, (0, 1]
  double false_alarm = 0.1;  ///< `sensor.false_alarm`: p_a, [0, p0)
  double lambda = 1.0;       ///< `sensor.lambda`: λ of eq. 2, per km² (distances in km), ≥ 0
  double p_max = 0.9;        ///< `sensor.p_max`: declaration threshold P_max, (0, 1)
  FovFrame fov = FovFrame::rotated;  ///< `sensor.fov` (optional)
  MapUpdate update = MapUpdate::cell;  ///< `sensor.update` (optional)

  double comms_range = 5.0;  ///< `comms.range_km`: R_C, environment unit (≥ 0)

  TargetTruth truth = TargetTruth::mean;  ///< `targets.truth`
  TargetPrior prior = TargetPrior::paper; ///< `targets.prior`
  double sigma = 1.0;                     ///< `targets.sigma_km`, environment unit (> 0)
  std::vector<Point2> means;  ///< `targets.means` as a list; empty when random_means > 0
  int random_means = 0;       ///< `targets.means: "random"` with `targets.count`: that many means
                              ///< drawn uniformly in the free space for every run
  std::optional<TargetMotion> motion;  ///< `targets.motion` (optional): targets that move
  /// The number of targets (the listed means, or the random count).
  std::size_t target_count() const { return random_means > 0 ? static_cast<std::size_t>(random_means) : means.size(); }

  CoverageOptions coverage;  ///< `coverage` (optional): knobs of the cooperative search

  std::vector<std::string> warnings;  ///< one line each, e.g. an environment prepared for
                                      ///< another flight height (`prepare --above`)

  /// Length of one environment unit in kilometres (1 for km, 0.001 for m).
  double km_per_unit() const { return units == Units::km ? 1.0 : 0.001; }
};

/// Reads and validates a scenario file.
/// @param path the JSON file; `environment` inside it is resolved relative to its directory
/// @return the scenario. The environment file is read only to learn whether it is geographic
///         (and its frame), when it is a regular file; its defects are reported by its own reader
///         later unless the scenario says "units": "deg"
/// @throws diffeomap::Error "FILE: JSON.PATH: problem" on the first bad, missing or unknown field
Scenario read_scenario(const std::string& path);

/// Parses scenario text. `path` names the file in messages and anchors the environment path.
/// Same contract as read_scenario.
Scenario parse_scenario(const std::string& text, const std::string& path);

}  // namespace diffeomap::formats
