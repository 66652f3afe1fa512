// From a scenario to a running search (see scenario_search.hpp). Moved here from
// samples/searchsim (world.cpp, algorithms.cpp) so that the simulator and the Python bindings
// run one implementation.
#include "diffeomap/scenario/scenario_search.hpp"

#include <cmath>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/composition.hpp"
#include "diffeomap/scenario/target_motion.hpp"

namespace diffeomap::scenario {

using namespace runtime;  // the core parts a scenario run composes

namespace {

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// The paper's presets (`paper`, `paper-min`) keep the paper's rules where the forward ablation
/// did not change them: declaration at TP > P_max with no confirmation look and no clearing,
/// eq. 7's uncertainty in stage T2, the runtime's gain, and no pattern.
bool keeps_paper_rules(const formats::CoverageOptions& o) { return o.preset != formats::CoveragePreset::engineered; }

std::string fmt_point(const Point2& p) {
  std::ostringstream os;
  os << "(" << p.x() << ", " << p.y() << ")";
  return os.str();
}

std::string file_of(const formats::Scenario& s) {
  const auto slash = s.path.find_last_of('/');
  return slash == std::string::npos ? s.path : s.path.substr(slash + 1);
}

}  // namespace

double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

RunStreams::RunStreams(std::uint64_t seed) {
  std::uint64_t x = seed;
  truth.seed(splitmix64(x));
  sensing.seed(splitmix64(x));
  planner.seed(splitmix64(x));
  motion.seed(splitmix64(x));
}

double standard_normal(std::mt19937_64& rng) {
  double u1 = uniform01(rng);
  while (u1 <= 0.0) u1 = uniform01(rng);
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

bool free_with_clearance(const FreeSpace& free, const Point2& p, double clearance) {
  const double eps = 1e-9 * free.box().extent().norm();
  const double d = free.clearance(p);
  if (!free.contains(p) && d > eps) return false;
  return !(clearance > 0.0 && d < clearance);
}

std::optional<Point2> random_free_point(const FreeSpace& free, std::mt19937_64& rng, double clearance) {
  const Box2& b = free.box();
  for (int i = 0; i < 100000; ++i) {
    const Point2 p(b.min.x() + uniform01(rng) * b.extent().x(), b.min.y() + uniform01(rng) * b.extent().y());
    if (free_with_clearance(free, p, clearance)) return p;
  }
  return std::nullopt;
}

GroundTruth draw_truth(const formats::Scenario& s, const FreeSpace& free, std::mt19937_64& rng) {
  GroundTruth g;
  if (s.random_means > 0) {
    for (int k = 0; k < s.random_means; ++k) {
      auto p = random_free_point(free, rng, 0.0);
      if (!p) throw Error(file_of(s) + ": targets.means: no free point found for a random mean");
      g.means.push_back(*p);
    }
  } else {
    for (size_t k = 0; k < s.means.size(); ++k)
      if (!free_with_clearance(free, s.means[k], 0.0))
        throw Error(file_of(s) + ": targets.means[" + std::to_string(k) + "]: " + fmt_point(s.means[k]) +
                    " is not in the free space");
    g.means = s.means;
  }
  for (const Point2& mu : g.means) {
    if (s.truth == formats::TargetTruth::mean) {
      g.targets.push_back(mu);
      continue;
    }
    Point2 t = mu;
    for (int tries = 0; tries < 100000; ++tries) {
      const Point2 c = mu + s.sigma * Point2(standard_normal(rng), standard_normal(rng));
      if (free_with_clearance(free, c, 0.0)) {
        t = c;
        break;
      }
    }
    g.targets.push_back(t);
  }
  if (!s.initial_poses.empty()) {
    for (size_t i = 0; i < s.initial_poses.size(); ++i)
      if (!free_with_clearance(free, s.initial_poses[i].position, 0.0))
        throw Error(file_of(s) + ": uavs.initial[" + std::to_string(i) + "]: " +
                    fmt_point(s.initial_poses[i].position) + " is not in the free space");
    g.start = s.initial_poses;
  } else {
    const double clearance = std::max(s.speed * s.dt_s, s.cell);
    for (int i = 0; i < s.uav_count; ++i) {
      auto p = random_free_point(free, rng, clearance);
      if (!p) throw Error(file_of(s) + ": uavs.initial: no free start position found");
      formats::Pose2 pose;
      pose.position = *p;
      pose.heading_rad = wrap_angle(2.0 * kPi * uniform01(rng));
      g.start.push_back(pose);
    }
  }
  return g;
}

SensorParams sensor_params(const formats::Scenario& s) {
  SensorParams p;
  const double unit_per_km = 1.0 / s.km_per_unit();
  p.height = s.height_m / 1000.0 * unit_per_km;  // in the map's unit
  p.alpha_rad = s.alpha_rad;
  p.beta_rad = s.beta_rad;
  p.gamma_rad = s.gamma_rad;
  p.p0 = s.p0;
  p.false_alarm = s.false_alarm;
  p.lambda = s.lambda * s.km_per_unit() * s.km_per_unit();  // per unit²
  p.p_max = s.p_max;
  p.orientation = s.fov == formats::FovFrame::axis ? FovOrientation::axis : FovOrientation::rotated;
  return p;
}

MapParams map_params(const formats::Scenario& s) {
  const auto& o = s.coverage;
  const bool paper = keeps_paper_rules(o);
  MapParams m;
  m.rule = s.update == formats::MapUpdate::fov ? UpdateRule::fov : UpdateRule::cell;
  // Engineered defaults (docs/results.md, ablation): five confirmation looks make a false
  // declaration rare (most failed runs with two had declared a cell next to a target and cleared
  // the target with it), and clearing 1 km (= σ) around a declared target stops its prior from
  // attracting.
  m.confirm_looks = o.confirm_looks.value_or(paper ? 0 : 5);
  m.found_clear_radius = o.found_clear_radius.value_or((paper ? 0.0 : 1.0) / s.km_per_unit());
  // In stage T2 a cell past P_max that still awaits its confirmation looks keeps γ = TP (eq. 7's
  // −TP ln TP would make it the least attractive cell of all).
  m.candidate_tp = o.candidate_tp.value_or(paper ? 0.0 : s.p_max);
  return m;
}

PriorKind prior_kind(const formats::Scenario& s) {
  return s.prior == formats::TargetPrior::mass ? PriorKind::mass : PriorKind::paper;
}

ControlParams control_params(const formats::Scenario& s) {
  const auto& o = s.coverage;
  const bool paper = keeps_paper_rules(o);
  ControlParams c;
  c.dt_s = s.dt_s;
  c.v_max = s.speed;
  c.max_turn_rad = s.max_turn_rad;
  // Engineered gain k = 0.3/s: the speed −k·J⁻¹(φ(f) − C̄) then falls off within 330 m of the
  // goal and the footprint settles on it; with k·Δt = 1 a UAV flies turn-limited hexagons around
  // its goal at full speed and its footprint, 73-273 m ahead, never covers the goal
  // (docs/results.md, ablation).
  c.gain = o.gain.value_or(paper ? c.gain : 0.3);
  // The runtime's length defaults are kilometres; a scenario in metres (every geographic one)
  // gets them converted to its unit.
  const double unit_per_km = 1.0 / s.km_per_unit();
  c.clearance = o.clearance.value_or(c.clearance * unit_per_km);
  return c;
}

namespace {
/// The stage switch, aim, fusion, cell goal, routing and quadrature of the scenario's preset.
void set_swarm_parts(SwarmParams& p, const formats::Scenario& s) {
  const auto& o = s.coverage;
  if (o.stage_switch) p.stage_switch = *o.stage_switch == "information" ? StageSwitch::information : StageSwitch::position;
  if (o.goal) p.goal = *o.goal == "footprint" ? GoalMode::footprint : GoalMode::airframe;
  if (o.fusion) p.fusion = *o.fusion == "observations" ? FusionRule::observations : FusionRule::consensus;
  if (o.pick) p.pick = *o.pick == "greedy" ? GoalPick::greedy : GoalPick::centroid;
  if (o.route) p.route = *o.route == "roadmap" ? RouteMode::roadmap : RouteMode::direct;
  // Both presets: every probability cell counts once in the Lloyd sums (swarm.hpp, Quadrature).
  const std::string quadrature = o.quadrature.value_or("pushforward");
  p.quadrature = quadrature == "pullback" ? Quadrature::pullback : Quadrature::pushforward;
  p.footprint.look_speed_fraction = o.look_speed.value_or(0.5);
  p.greedy.commit_ratio = o.commit_ratio.value_or(1.0);
  if (o.stop_tolerance) p.stage.stop_tolerance = *o.stop_tolerance;
  if (o.stop_steps) p.stage.stop_steps = *o.stop_steps;
  if (o.stagnation_change) p.stage.stagnation_change = *o.stagnation_change;
  if (o.stagnation_steps) p.stage.stagnation_steps = *o.stagnation_steps;
}

/// The scenario's overrides of the belief-peak plan and the spiral pattern.
void set_plan_parts(SwarmParams& p, const formats::Scenario& s) {
  const auto& o = s.coverage;
  const bool paper = keeps_paper_rules(o);
  if (o.plan) p.plan = *o.plan == "peaks" ? GoalPlan::peaks : GoalPlan::voronoi;
  // Peaks one σ apart, so that each of eq. 38's Gaussians gives one.
  p.peaks.separation = s.sigma;
  if (o.peak_share) p.peaks.share = *o.peak_share;
  if (o.pattern) p.pattern = *o.pattern == "spiral" ? CoveragePattern::spiral : CoveragePattern::none;
  if (o.pattern_radius) p.spiral.radius_sigma = *o.pattern_radius;
  const double unit_per_km = 1.0 / s.km_per_unit();
  p.spiral.chunk_length = o.pattern_chunk.value_or(p.spiral.chunk_length * unit_per_km);
  // With a pattern the peaks stay at the prior's level: the pattern, not the eroded rings, covers
  // the belief around the visited means. Without one the engineered preset plans the eroded rings
  // too (the current fused top), so the belief left around visited means is planned (found at
  // 500 s 1.75 → 2.30 on scenario1_sampled, docs/results.md).
  const bool pattern_on = p.pattern != CoveragePattern::none;
  const std::string reference = o.peak_reference.value_or(paper || pattern_on ? "prior" : "exhausted");
  p.peaks.reference = reference == "exhausted" ? PeakReference::exhausted : PeakReference::prior;
  if (o.replan_s) p.peaks.replan_s = *o.replan_s;
  if (o.plan_hysteresis) p.peaks.hysteresis = *o.plan_hysteresis;
}

/// The maps' motion model: the targets' mean drift and their diffusion (one field for all
/// targets), predicted every coverage.predict_every steps unless coverage.predict is false.
void set_motion(SwarmParams& p, const formats::Scenario& s) {
  if (s.motion) {
    p.motion.drift = s.motion->mean_drift(s.target_count());
    p.motion.diffusion = s.motion->diffusion;
  }
  p.prediction.on = s.coverage.predict.value_or(true);
  p.prediction.every_steps = s.coverage.predict_every.value_or(1);
}

}  // namespace

SwarmParams swarm_params(const formats::Scenario& s, const std::vector<Point2>& means, std::uint64_t seed) {
  SwarmParams p;
  p.sensor = sensor_params(s);
  p.probability_map = map_params(s);
  p.control = control_params(s);
  // The runtime's length defaults are kilometres: in the scenario's unit.
  const double unit_per_km = 1.0 / s.km_per_unit();
  p.stage.stop_tolerance *= unit_per_km;
  p.roadmap.margin *= unit_per_km;
  p.roadmap.release *= unit_per_km;
  p.cell_size = s.cell;
  if (s.coverage.density_side) p.density_side = *s.coverage.density_side;
  p.comm_range = s.comms_range;
  p.prior = prior_kind(s);
  p.target_means = means;
  p.sigma = s.sigma;
  // The preset's parts (composition.hpp), then the scenario's overrides of each.
  switch (s.coverage.preset) {
    case formats::CoveragePreset::paper: use_paper_search(p); break;
    case formats::CoveragePreset::paper_min: use_paper_min_search(p); break;
    case formats::CoveragePreset::engineered: use_engineered_search(p); break;
  }
  set_swarm_parts(p, s);
  set_plan_parts(p, s);
  set_motion(p, s);
  p.seed = seed;
  return p;
}

std::vector<UavState> initial_states(const std::vector<formats::Pose2>& poses) {
  std::vector<UavState> uavs;
  for (const formats::Pose2& q : poses) {
    UavState u;
    u.position = q.position;
    u.heading_rad = q.heading_rad;
    uavs.push_back(u);
  }
  return uavs;
}

void check_cell_count(const formats::Scenario& s, const Box2& box) {
  // The probability maps hold a few numbers per cell per UAV: refuse a cell size that would need
  // more cells than memory (or an int) holds, before anything is allocated.
  const auto e = box.extent();
  const double cells = std::max(1.0, std::round(e.x() / s.cell)) * std::max(1.0, std::round(e.y() / s.cell));
  if (!(cells <= kMaxScenarioCells)) {
    std::ostringstream m;
    m << file_of(s) << ": grid.cell_km: cells of " << s.cell * s.km_per_unit() << " km give " << cells
      << " cells over the environment (at most " << kMaxScenarioCells << ")";
    throw Error(m.str());
  }
}

namespace {
RunStreams checked_streams(const formats::Scenario& s, const Transform& map, std::uint64_t seed) {
  check_cell_count(s, map.free_space().box());
  return RunStreams(seed);
}
}  // namespace

ScenarioSearch::ScenarioSearch(const formats::Scenario& s, std::shared_ptr<const Transform> map,
                               std::uint64_t seed)
    : ScenarioSearch(s, map, checked_streams(s, *map, seed)) {}

// The streams are consumed as searchsim does: the truth, then the swarm's seed (planner).
ScenarioSearch::ScenarioSearch(const formats::Scenario& s, std::shared_ptr<const Transform> map,
                               RunStreams streams)
    : truth_(draw_truth(s, map->free_space(), streams.truth)), sensing_(streams.sensing),
      swarm_(map, swarm_params(s, truth_.means, streams.planner()), initial_states(truth_.start)),
      sensor_(std::make_shared<TrueTargetModel>(swarm_.params().sensor, swarm_.search_grid().grid, truth_.targets)),
      motion_(s.motion), motion_rng_(streams.motion) {}

ScenarioSearch::ScenarioSearch(Swarm swarm, GroundTruth truth, std::mt19937_64 sensing,
                               std::optional<formats::TargetMotion> motion, std::mt19937_64 motion_rng)
    : truth_(std::move(truth)), sensing_(sensing), swarm_(std::move(swarm)),
      sensor_(std::make_shared<TrueTargetModel>(swarm_.params().sensor, swarm_.search_grid().grid, truth_.targets)),
      motion_(std::move(motion)), motion_rng_(motion_rng) {
  if (!motion_) return;
  if (motion_->drift.size() != 1 && motion_->drift.size() != truth_.targets.size())
    throw Error("ScenarioSearch: " + std::to_string(motion_->drift.size()) + " target drifts for " +
                std::to_string(truth_.targets.size()) + " targets (one for all, or one per target)");
  for (const Vector2& d : motion_->drift)
    if (!d.allFinite()) throw Error("ScenarioSearch: a target drift is not finite");
  if (!(motion_->diffusion >= 0.0) || !std::isfinite(motion_->diffusion))
    throw Error("ScenarioSearch: the targets' diffusion is not a finite number >= 0");
}

Sensor ScenarioSearch::true_sensor() { return sensor_from(sensor_, swarm_, sensing_); }

StepReport ScenarioSearch::step(const StepOptions& options) { return step(true_sensor(), options); }

StepReport ScenarioSearch::step(const Sensor& sensor, const StepOptions& options) {
  StepReport report = swarm_.step(sensor, options);
  move_truth();
  return report;
}

void ScenarioSearch::move_truth() {
  if (!motion_) return;
  move_targets(*motion_, swarm_.transform().free_space(), swarm_.params().control.dt_s, truth_.targets, motion_rng_);
  sensor_ = std::make_shared<TrueTargetModel>(swarm_.params().sensor, swarm_.search_grid().grid, truth_.targets);
}

namespace {
std::string stream_state(const std::mt19937_64& rng) {
  std::ostringstream s;
  s << rng;
  return s.str();
}
std::mt19937_64 stream_from(const std::string& state, const char* what) {
  std::istringstream s(state);
  std::mt19937_64 rng;
  s >> rng;
  if (s.fail()) throw Error(std::string("checkpoint: the run's ") + what + " stream is damaged");
  return rng;
}
}  // namespace

void ScenarioSearch::save(std::ostream& out) const {
  RunExtras e;
  e.kind = RunExtras::Kind::scenario;
  e.targets = truth_.targets;
  e.means = truth_.means;
  for (const formats::Pose2& p : truth_.start) {
    e.start_positions.push_back(p.position);
    e.start_headings_rad.push_back(p.heading_rad);
  }
  e.sensing_state = stream_state(sensing_);
  if (motion_) {
    e.moving = true;
    e.target_drifts = motion_->drift;
    e.target_diffusion = motion_->diffusion;
    e.motion_state = stream_state(motion_rng_);
  }
  swarm_.save(out, e);
}

ScenarioSearch ScenarioSearch::from_checkpoint(Swarm swarm, const RunExtras& e) {
  if (e.kind != RunExtras::Kind::scenario)
    throw Error("checkpoint: it holds a swarm, not a scenario run (ScenarioSearch::save writes those)");
  GroundTruth truth;
  truth.targets = e.targets;
  truth.means = e.means;
  for (std::size_t i = 0; i < e.start_positions.size(); ++i)
    truth.start.push_back(formats::Pose2{e.start_positions[i], e.start_headings_rad[i]});
  const std::mt19937_64 sensing = stream_from(e.sensing_state, "sensing");
  if (!e.moving) return ScenarioSearch(std::move(swarm), std::move(truth), sensing);
  formats::TargetMotion motion;
  motion.drift = e.target_drifts;
  motion.diffusion = e.target_diffusion;
  return ScenarioSearch(std::move(swarm), std::move(truth), sensing, motion, stream_from(e.motion_state, "motion"));
}

ScenarioSearch ScenarioSearch::restore(std::shared_ptr<const Transform> map, std::istream& in) {
  RunExtras e;
  Swarm swarm = Swarm::restore(std::move(map), in, &e);
  return from_checkpoint(std::move(swarm), e);
}

}  // namespace diffeomap::scenario
