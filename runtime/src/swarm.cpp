#include "diffeomap/runtime/swarm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/text.hpp"

namespace diffeomap::runtime {

namespace {
// The line of approach of GoalMode::footprint turns in steps of 22.5°, up to 15 turns (±180°).
constexpr double kStandoffTurnRad = kPi / 8.0;
constexpr int kStandoffTurns = 15;

// Unit vector of a heading, radians from +x.
Vector2 heading_vector(double heading_rad) { return {std::cos(heading_rad), std::sin(heading_rad)}; }


// Yaws a UAV in place from heading_before towards a direction, by at most θ_max; the next turn
// limit is measured from the new heading.
void yaw_towards(UavState& u, double heading_before, const Vector2& dir, double theta_max) {
  const double psi = std::remainder(std::atan2(dir.y(), dir.x()) - heading_before, 2.0 * kPi);
  u.heading_rad = heading_before + std::clamp(psi, -theta_max, theta_max);
  u.velocity.setZero();
}

// The targets' motion and its prediction (SwarmParams::motion, ::prediction).
void check_motion_input(const SwarmParams& p) {
  if (!p.motion.drift.allFinite())
    throw Error(printf_string("Swarm: motion.drift = (%g, %g): must be finite", p.motion.drift.x(), p.motion.drift.y()));
  if (!(p.motion.diffusion >= 0.0) || !std::isfinite(p.motion.diffusion))
    throw Error(printf_string("Swarm: motion.diffusion = %g: must be a finite number >= 0", p.motion.diffusion));
  if (p.prediction.every_steps < 1)
    throw Error(printf_string("Swarm: prediction.every_steps = %d: must be at least 1", p.prediction.every_steps));
  // Diffusion sub-steps of one prediction on cells of cell_size (half the limit: the grid's
  // cells are rounded to fit the box).
  const double substeps = 4.0 * p.motion.diffusion * p.control.dt_s * p.prediction.every_steps / (p.cell_size * p.cell_size);
  if (p.motion.moving() && p.prediction.on && !(substeps <= 0.5 * kMaxDiffusionSubsteps))
    throw Error(printf_string("Swarm: motion.diffusion = %g: a prediction every %d steps of %g s on cells of %g "
                              "would take %.3g diffusion sub-steps (at most %d): lower D or predict_every",
                              p.motion.diffusion, p.prediction.every_steps, p.control.dt_s, p.cell_size, substeps,
                              kMaxDiffusionSubsteps / 2));
}

// The embedder's input, checked where it enters (issue 32): one Error naming the value, never an
// assertion. The grid's cell count is refused before anything is allocated, as a scenario's is.
void check_swarm_input(const Transform* transform, const SwarmParams& p, const std::vector<UavState>& uavs) {
  if (transform == nullptr) throw Error("Swarm: no transform (a null map)");
  if (uavs.empty()) throw Error("Swarm: no UAVs: at least one is needed");
  const auto positive = [](const char* name, double value) {
    if (!(value > 0.0) || !std::isfinite(value))
      throw Error(printf_string("Swarm: %s = %g: must be a finite number > 0", name, value));
  };
  positive("cell_size", p.cell_size);
  positive("dt_s", p.control.dt_s);
  positive("v_max", p.control.v_max);
  positive("sigma", p.sigma);
  if (p.plan == GoalPlan::peaks) positive("peaks.replan_s", p.peaks.replan_s);
  if (p.pattern == CoveragePattern::spiral) {
    positive("spiral.chunk_length", p.spiral.chunk_length);
    positive("spiral.radius_sigma", p.spiral.radius_sigma);
  }
  check_motion_input(p);
  if (p.probability_map.confirm_looks < 0 || p.probability_map.confirm_looks > 250)
    throw Error(printf_string("Swarm: confirm_looks = %d: must be in [0, 250]", p.probability_map.confirm_looks));
  if (!(p.control.max_turn_rad >= 0.0) || !std::isfinite(p.control.max_turn_rad))
    throw Error(printf_string("Swarm: max_turn_rad = %g: must be a finite number >= 0", p.control.max_turn_rad));
  if (!(p.control.clearance >= 0.0) || !std::isfinite(p.control.clearance))
    throw Error(printf_string("Swarm: clearance = %g: must be a finite number >= 0", p.control.clearance));
  if (p.route == RouteMode::roadmap && !(p.roadmap.margin > p.control.clearance))
    throw Error(printf_string("Swarm: roadmap.margin = %g: the roadmap's margin must exceed clearance = %g",
                              p.roadmap.margin, p.control.clearance));
  const FreeSpace& free = transform->free_space();
  const Vector2 e = free.box().extent();
  const double cells = std::max(1.0, std::round(e.x() / p.cell_size)) * std::max(1.0, std::round(e.y() / p.cell_size));
  if (!(cells <= kMaxSearchCells))
    throw Error(printf_string("Swarm: cell_size = %g gives %g cells over the free space's box (at most %g)", p.cell_size,
                              cells, kMaxSearchCells));
  for (std::size_t i = 0; i < uavs.size(); ++i) {
    const Point2& x = uavs[i].position;
    if (!x.allFinite() || !free.contains(x))
      throw Error(printf_string("Swarm: UAV %zu starts at (%.9g, %.9g), which is not in the free space", i, x.x(),
                                x.y()));
    if (!std::isfinite(uavs[i].heading_rad))
      throw Error(printf_string("Swarm: UAV %zu: heading_rad = %g: must be finite", i, uavs[i].heading_rad));
  }
}
}  // namespace

Swarm::Swarm(std::shared_ptr<const Transform> transform, SwarmParams params, std::vector<UavState> uavs,
             const Composer& composer)
    : transform_(std::move(transform)), params_(std::move(params)), uavs_(std::move(uavs)), rng_(params_.seed) {
  check_swarm_input(transform_.get(), params_, uavs_);
  fov_ = FovShape::from(params_.sensor);
  const FreeSpace& free = transform_->free_space();
  auto grid = std::make_shared<SearchGrid>();
  grid->grid = CellGrid::with_cell_size(free.box(), params_.cell_size);
  const int n = grid->grid.cells();
  grid->blocked.assign(static_cast<std::size_t>(n), 0);
  for (int c = 0; c < n; ++c) grid->blocked[c] = free.contains(grid->grid.center(c)) ? 0 : 1;
  grid->prior = make_prior(grid->grid, grid->blocked, params_.prior, params_.target_means,
                           params_.sigma);
  grid->prepare();
  grid_ = grid;
  prior_peak_tp_ = grid->prior.empty() ? 0.0 : *std::max_element(grid->prior.begin(), grid->prior.end());
  const int side = params_.density_side > 0 ? params_.density_side
                                            : std::max(grid->grid.nx, grid->grid.ny);
  if (params_.quadrature == Quadrature::pullback)
    table_ = std::make_shared<ResamplingTable>(transform_->resampling_table(grid->grid, grid->blocked, side));
  else
    push_ = std::make_shared<PushforwardTable>(runtime::pushforward_table(*transform_, grid->grid, grid->blocked, side));
  probability_maps_.reserve(uavs_.size());
  for (std::size_t i = 0; i < uavs_.size(); ++i) {
    probability_maps_.emplace_back(*grid_, params_.probability_map);
    if (uavs_[i].stage != Stage::T1) probability_maps_.back().set_stage(uavs_[i].stage);
    uavs_[i].goal = uavs_[i].position;
  }
  declared_.assign(static_cast<std::size_t>(n), 0);
  // The free space shared with the transform that holds it (an aliasing pointer).
  std::shared_ptr<const FreeSpace> shared_free(transform_, &free);
  parts_ = composer(params_, context(), std::move(shared_free));
  if (!parts_.routing || !parts_.fusion || parts_.goals.empty())
    throw Error("Swarm: the composer gave no routing, no fusion or no goal source");
  if (parts_.peak_plan &&
      std::find(parts_.goals.begin(), parts_.goals.end(), parts_.peak_plan) == parts_.goals.end())
    throw Error("Swarm: the composer's peak_plan is not one of its goal sources");
  no_plan_.tours.assign(uavs_.size(), {});
  no_tours_.assign(uavs_.size(), {});
  seen_.resize(uavs_.size());
  outcomes_.resize(uavs_.size());
  found_.resize(uavs_.size());
}

SearchContext Swarm::context() const {
  return SearchContext{*transform_, params_,     *grid_,      fov_,  uavs_,
                       probability_maps_, push_.get(), table_.get(), step_, prior_peak_tp_};
}

std::vector<FovCell> Swarm::view(int uav) const {
  std::vector<FovCell> cells;
  const UavState& u = uavs_[uav];
  fov_cells(grid_->grid, grid_->blocked, params_.sensor, fov_, u.position, u.heading_rad, cells);
  return cells;
}

Sensor Swarm::cell_centre_sensor(const std::vector<Point2>& targets) {
  return sensor_from(std::make_shared<CellCentreModel>(params_.sensor, grid_->grid, targets), *this, rng_);
}

Sensor sensor_from(std::shared_ptr<const DetectionModel> model, const Swarm& swarm, std::mt19937_64& rng) {
  return [model = std::move(model), &swarm, &rng](int uav, Span<const FovCell> cells, Span<std::uint8_t> out) {
    model->detect(swarm.uavs()[static_cast<std::size_t>(uav)].position, cells, out, rng);
  };
}

StepReport Swarm::step(const Sensor& sensor, const StepOptions& options) {
  const Span<const Vector2> desired = options.velocities;
  const bool steered = desired.size() > 0;
  if (steered && desired.size() != uavs_.size())
    throw Error(printf_string("Swarm::step: %zu velocities for %zu UAVs", desired.size(), uavs_.size()));
  for (std::size_t i = 0; i < desired.size(); ++i)
    if (!desired[i].allFinite())
      throw Error(printf_string("Swarm::step: UAV %zu: velocity (%g, %g) unit/s is not finite", i, desired[i].x(),
                                desired[i].y()));
  std::vector<std::vector<int>> neighbours;
  StepReport report = sense_and_fuse(sensor, neighbours);
  if (steered) {
    for (int i = 0; i < size(); ++i) fly(i, desired[static_cast<std::size_t>(i)], report);
  } else {
    control(neighbours, report);  // goals, routing, control law, safety, stage switch
  }
  ++step_;
  return report;
}

void Swarm::sense(int i, const Sensor& sensor, StepReport& report) {
  UavState& u = uavs_[i];
  std::vector<FovCell>& cells = seen_[i];
  std::vector<std::uint8_t>& outcomes = outcomes_[i];
  cells.clear();
  fov_cells(grid_->grid, grid_->blocked, params_.sensor, fov_, u.position, u.heading_rad, cells);
  outcomes.assign(cells.size(), 0);
  if (sensor)
    sensor(i, Span<const FovCell>(cells.data(), cells.size()), Span<std::uint8_t>(outcomes.data(), outcomes.size()));
  const UpdateResult r = probability_maps_[i].update(Span<const FovCell>(cells.data(), cells.size()),
                                                     Span<const std::uint8_t>(outcomes.data(), outcomes.size()),
                                                     params_.sensor);
  if (params_.stage_switch == StageSwitch::information) {
    const std::size_t w = static_cast<std::size_t>(std::max(1, params_.stage.stagnation_steps));
    if (u.recent_change.size() != w) u.recent_change.assign(w, std::numeric_limits<double>::infinity());
    u.recent_change[static_cast<std::size_t>(step_) % w] = r.change;
  }
  for (std::int32_t c : r.declared) {
    found_[i].push_back(c);
    if (declared_[c]) continue;
    declared_[c] = 1;
    Declaration d{step_, i, c, grid_->grid.center(c)};
    declarations_.push_back(d);
    report.declared.push_back(d);
  }
}

void Swarm::predict_maps() {
  // Every `every_steps` steps, the time since the last prediction (none at step 0).
  const int every = std::max(1, params_.prediction.every_steps);
  if (!parts_.motion || step_ == 0 || step_ % every != 0) return;
  const double t1 = step_ * params_.control.dt_s, t0 = (step_ - every) * params_.control.dt_s;
  for (ProbabilityMap& m : probability_maps_) m.predict(*parts_.motion, t0, t1);
}

StepReport Swarm::sense_and_fuse(const Sensor& sensor, std::vector<std::vector<int>>& neighbours) {
  const int n = size();
  StepReport report;
  report.step = step_;
  report.safety.assign(n, SafetyAction::none);
  report.neighbours.assign(n, 0);
  report.moves.resize(n);
  predict_maps();
  for (int i = 0; i < n; ++i) sense(i, sensor, report);
  // Neighbours within R_C (positions at the start of the exchange).
  neighbours.assign(n, {});
  const double rc2 = params_.comm_range * params_.comm_range;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (j != i && (uavs_[i].position - uavs_[j].position).squaredNorm() <= rc2) neighbours[i].push_back(j);
  for (int i = 0; i < n; ++i) report.neighbours[i] = static_cast<int>(neighbours[i].size());
  parts_.fusion->fuse(probability_maps_, found_, Exchange{neighbours, seen_, outcomes_, params_.sensor});
  return report;
}

Swarm::Flight Swarm::fly(int i, const Vector2& desired, StepReport& report) {
  UavState& u = uavs_[i];
  const ControlParams& cp = params_.control;
  const double theta_max = cp.max_turn_rad;
  Vector2 cmd = saturate_speed(desired, cp.v_max);
  cmd = limit_turn(cmd, u.velocity, u.heading_rad, theta_max);
  const Vector2 prev_dir = u.velocity.norm() > 0.0 ? Vector2(u.velocity) : heading_vector(u.heading_rad);
  const SafeMove mv = safety_step(transform_->free_space(), u.position, cmd * cp.dt_s, prev_dir,
                                  theta_max, cp);
  report.safety[i] = mv.action;
  report.moves[i] = Segment2{u.position, mv.next};
  Flight f;
  f.action = mv.action;
  f.applied = (mv.next - u.position) / cp.dt_s;
  f.heading_before = u.heading_rad;
  // A step shorter than a millionth of the largest step (a UAV held against a wall moves by
  // rounding noise) carries no direction: keep the heading, so the turn limit stays exact.
  const bool held = !(f.applied.norm() * cp.dt_s > 1e-6 * cp.v_max * cp.dt_s);
  if (!held) {
    u.velocity = f.applied;
    u.heading_rad = std::atan2(f.applied.y(), f.applied.x());
  } else {
    u.velocity.setZero();
  }
  if (held && mv.action != SafetyAction::none && desired.norm() > 0.0) {
    // Held by the safety step (e.g. facing the wall of a concave corner, where every direction
    // the turn limit allows runs into a wall): hover and yaw towards the desired direction.
    yaw_towards(u, f.heading_before, desired, theta_max);
    f.yawed = true;
  }
  u.position = mv.next;
  return f;
}

Swarm::Generators Swarm::generators() const {
  const int n = size();
  Generators g{std::vector<Point2>(n), std::vector<Matrix2>(n), std::vector<std::uint8_t>(n, 1)};
  for (int i = 0; i < n; ++i) {
    const auto qi = transform_->phi(uavs_[i].position);
    const auto ji = transform_->jacobian(uavs_[i].position);
    if (!qi || !ji) {
      g.valid[i] = 0;
      g.q[i] = uavs_[i].position;
      g.jacobian[i] = Matrix2::Identity();
    } else {
      g.q[i] = *qi;
      g.jacobian[i] = *ji;
    }
  }
  return g;
}

CellMoments Swarm::cell_moments(int i, const std::vector<Point2>& q, const std::vector<int>& neighbours) const {
  std::vector<Point2> others;
  others.reserve(neighbours.size());
  for (int j : neighbours) others.push_back(q[j]);
  const Ring cell = voronoi_cell(transform_->image_box(), q[i], Span<const Point2>(others.data(), others.size()));
  const float* density = probability_maps_[i].density().data();
  return push_ ? gather_moments(*push_, cell, density) : gather_moments(*table_, cell, density);
}

Swarm::FootprintAim Swarm::footprint_aim(const UavState& u, const Point2& previous_goal) const {
  // Stand off: aim the airframe d̄ short of the goal on its line of approach, so that it arrives
  // facing the goal with the footprint centre on it.
  // The line of approach is fixed once the UAV is within 2 d̄ of the goal: were it re-taken from
  // the UAV's position, a UAV closer than the footprint's near edge (which cannot see the goal)
  // would chase a stand-off point that turns with it, and hover by the goal.
  const double d = fov_.center_offset();
  const Vector2 to_goal = u.goal - u.position;
  const bool moved = (u.goal - previous_goal).norm() > 0.5 * d;
  FootprintAim f{u.approach, std::nullopt};
  if (moved || to_goal.norm() > 2.0 * d || !(u.approach.norm() > 0.0))
    f.approach = to_goal.norm() > 1e-9 ? Vector2(to_goal.normalized()) : heading_vector(u.heading_rad);
  // A stand-off point inside an obstacle: turn the line of approach, alternately either way by
  // 22.5°, to the nearest one whose stand-off point is in F (else aim at the goal).
  Point2 standoff = u.goal - d * f.approach;
  std::optional<Point2> a = transform_->phi(standoff);
  for (int k = 1; !a && k <= kStandoffTurns; ++k) {
    const Vector2 dir = rotate(f.approach, (k % 2 ? 1.0 : -1.0) * ((k + 1) / 2) * kStandoffTurnRad);
    standoff = u.goal - d * dir;
    if ((a = transform_->phi(standoff))) f.approach = dir;
  }
  if (a) f.aim = Aim{*a, standoff};
  return f;
}

bool Swarm::looks_at_goal(const UavState& u, const Flight& f, bool have_goal) const {
  // Footprint mode: a UAV that (almost) hovers within the footprint's reach of its goal yaws
  // towards it, so that its sensor, which looks ahead, comes to bear on it. Closer than the near
  // edge it does not: it flies its loop back to the stand-off point.
  const double to_goal = (u.goal - u.position).norm();
  return !f.yawed && params_.goal == GoalMode::footprint && have_goal &&
         f.applied.norm() < params_.footprint.look_speed_fraction * params_.control.v_max && to_goal >= fov_.dx1 &&
         to_goal <= fov_.dx2;
}

Swarm::StageCheck Swarm::stage_check(const UavState& u, bool have_goal) const {
  // Stage switch T1 → T2 (eq. 8).
  StageCheck c{false, u.still_steps};
  if (params_.stage_switch == StageSwitch::position) {
    Point2 looked_at = u.position;  // the footprint centre in footprint mode
    if (params_.goal == GoalMode::footprint) looked_at += fov_.center_offset() * heading_vector(u.heading_rad);
    if (have_goal && (looked_at - u.goal).norm() < params_.stage.stop_tolerance) ++c.still_steps;
    else c.still_steps = 0;
    c.switch_now = c.still_steps >= params_.stage.stop_steps;
  } else {
    double s = 0.0;
    for (double change : u.recent_change) s += change;
    c.switch_now = !u.recent_change.empty() && s < params_.stage.stagnation_change;
  }
  return c;
}

Goal Swarm::goal_of(const SearchContext& context, int i, const CellMoments& moments) const {
  for (const auto& source : parts_.goals)
    if (std::optional<Goal> g = source->goal(context, i, moments)) return *g;
  // The last source gives every UAV a goal; a composition without one leaves the UAV hovering.
  Goal none;
  none.active = false;
  none.node = uavs_[i].goal_node;
  return none;
}

Vector2 Swarm::desired_velocity(UavState& u, const Goal& goal, bool have_goal, const Generators& g, int i) const {
  const double v_max = params_.control.v_max;
  if (goal.approach == Goal::Approach::fly) {
    u.goal = *goal.p;
    const Vector2 leg = u.goal - u.position;
    const Vector2 straight = leg.norm() > 0.0 ? Vector2(v_max * leg.normalized()) : Vector2(0.0, 0.0);
    const Route r = parts_.routing->route(u, u.goal, straight, v_max);
    u.detour = r.detour;
    return r.desired;
  }
  if (!have_goal) {
    u.goal = u.position;
    return Vector2(0.0, 0.0);
  }
  const Point2 previous_goal = u.goal;
  if (goal.p) u.goal = *goal.p;
  else if (const auto p = transform_->phi_inv(goal.q)) u.goal = *p;
  Aim aim{goal.q, u.goal};  // the airframe steers for aim.p, in F
  if (params_.goal == GoalMode::footprint) {
    const FootprintAim f = footprint_aim(u, previous_goal);
    u.approach = f.approach;
    if (f.aim) aim = *f.aim;
  }
  Vector2 desired = control_velocity(g.jacobian[i], g.q[i], aim.q, params_.control.gain);
  if (!desired.allFinite()) desired.setZero();
  const Route r = parts_.routing->route(u, aim.p, desired, v_max);
  u.detour = r.detour;
  return r.desired;
}

void Swarm::switch_stage(int i, bool have_goal) {
  UavState& u = uavs_[i];
  if (u.stage != Stage::T1) return;
  const StageCheck c = stage_check(u, have_goal);
  u.still_steps = c.still_steps;
  if (!c.switch_now) return;
  u.stage = Stage::T2;
  probability_maps_[i].set_stage(Stage::T2);
}

void Swarm::control(const std::vector<std::vector<int>>& neighbours, StepReport& report) {
  // Generators q_j = φ(p_j), from the positions at the start of the step.
  const Generators g = generators();
  const SearchContext ctx = context();
  for (const auto& source : parts_.goals) source->update(ctx);
  for (int i = 0; i < size(); ++i) {
    UavState& u = uavs_[i];
    const CellMoments mom = cell_moments(i, g.q, neighbours[i]);
    u.cell_mass = mom.mass;
    const Goal goal = goal_of(ctx, i, mom);
    const bool fly_to = goal.approach == Goal::Approach::fly;
    const bool have_goal = fly_to || (g.valid[i] && goal.active);
    u.goal_node = goal.node;
    const Vector2 desired = desired_velocity(u, goal, have_goal, g, i);
    const Flight f = fly(i, desired, report);
    if (parts_.routing->detour_after_safety() && f.action != SafetyAction::none) u.detour = true;
    if (looks_at_goal(u, f, have_goal))
      yaw_towards(u, f.heading_before, u.goal - u.position, params_.control.max_turn_rad);
    switch_stage(i, have_goal);
  }
}

}  // namespace diffeomap::runtime
