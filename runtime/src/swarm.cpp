#include "diffeomap/runtime/swarm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "diffeomap/error.hpp"

namespace diffeomap::runtime {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Uniform double in [0, 1) from 53 random bits (portable across standard libraries, unlike
// std::uniform_real_distribution).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Yaws a UAV in place from heading_before towards a direction, by at most θ_max; the next turn
// limit is measured from the new heading.
void yaw_towards(UavState& u, double heading_before, const Vector2& dir, double theta_max) {
  const double psi = std::remainder(std::atan2(dir.y(), dir.x()) - heading_before, 2.0 * kPi);
  u.heading_rad = heading_before + std::clamp(psi, -theta_max, theta_max);
  u.velocity.setZero();
}
}  // namespace

Swarm::Swarm(std::shared_ptr<const Transform> map, SwarmParams params, std::vector<UavState> uavs)
    : map_(std::move(map)), params_(std::move(params)), uavs_(std::move(uavs)), rng_(params_.seed) {
  DIFFEOMAP_ASSERT(map_ != nullptr, "swarm needs a transform");
  DIFFEOMAP_ASSERT(!uavs_.empty(), "swarm needs at least one UAV");
  DIFFEOMAP_ASSERT(params_.cell_km > 0 && params_.control.dt_s > 0 && params_.control.v_max_km_s > 0,
                   "cell size, time step and speed must be positive");
  fov_ = FovShape::from(params_.sensor);
  const FreeSpace& free = map_->free_space();
  auto grid = std::make_shared<SearchGrid>();
  grid->grid = CellGrid::with_cell_size(free.box(), params_.cell_km);
  const int n = grid->grid.cells();
  grid->blocked.assign(static_cast<std::size_t>(n), 0);
  for (int c = 0; c < n; ++c) grid->blocked[c] = free.contains(grid->grid.center(c)) ? 0 : 1;
  grid->prior = make_prior(grid->grid, grid->blocked, params_.prior, params_.target_means,
                           params_.sigma_km);
  grid->prepare();
  grid_ = grid;
  const int side = params_.density_side > 0 ? params_.density_side
                                            : std::max(grid->grid.nx, grid->grid.ny);
  if (params_.quadrature == Quadrature::pullback)
    table_ = std::make_shared<ResamplingTable>(map_->resampling_table(grid->grid, grid->blocked, side));
  else
    push_ = std::make_shared<PushforwardTable>(runtime::pushforward_table(*map_, grid->grid, grid->blocked, side));
  if (params_.route == RouteMode::roadmap) {
    DIFFEOMAP_ASSERT(params_.route_margin_km > params_.control.clearance_km,
                     "the roadmap margin must exceed the safety clearance");
    roadmap_ = std::make_shared<Roadmap>(free, params_.route_margin_km, params_.control.clearance_km);
  }
  maps_.reserve(uavs_.size());
  for (std::size_t i = 0; i < uavs_.size(); ++i) {
    DIFFEOMAP_ASSERT(free.contains(uavs_[i].position), "every UAV must start in the free space");
    maps_.emplace_back(*grid_, params_.map);
    if (uavs_[i].stage != Stage::T1) maps_.back().set_stage(uavs_[i].stage);
    uavs_[i].goal = uavs_[i].position;
  }
  declared_.assign(static_cast<std::size_t>(n), 0);
  stamp_.assign(static_cast<std::size_t>(n), 0);
  pending_.resize(uavs_.size());
  seen_.resize(uavs_.size());
  outcomes_.resize(uavs_.size());
  found_.resize(uavs_.size());
}

std::vector<FovCell> Swarm::view(int uav) const {
  std::vector<FovCell> cells;
  const UavState& u = uavs_[uav];
  fov_cells(grid_->grid, grid_->blocked, params_.sensor, fov_, u.position, u.heading_rad, cells);
  return cells;
}

StepReport Swarm::step(const std::vector<std::vector<std::uint8_t>>& outcomes) {
  DIFFEOMAP_ASSERT(outcomes.size() == uavs_.size(), "one outcome list per UAV");
  return step([&](int i, Span<const FovCell> cells, Span<std::uint8_t> out) {
    DIFFEOMAP_ASSERT(outcomes[i].size() == cells.size(), "one outcome per cell of view(i)");
    std::copy(outcomes[i].begin(), outcomes[i].end(), out.begin());
  });
}

StepReport Swarm::step_simulated(const std::vector<Point2>& targets) { return step(simulated_sensor(targets)); }

Sensor Swarm::simulated_sensor(const std::vector<Point2>& targets) {
  std::vector<std::int32_t> target_cells;
  for (const Point2& t : targets)
    if (auto c = grid_->grid.cell_of(t)) target_cells.push_back(*c);
  std::sort(target_cells.begin(), target_cells.end());
  const double pa = params_.sensor.false_alarm;
  return [this, target_cells = std::move(target_cells), pa](int, Span<const FovCell> cells, Span<std::uint8_t> out) {
    for (std::size_t k = 0; k < cells.size(); ++k) {
      const bool target = std::binary_search(target_cells.begin(), target_cells.end(), cells[k].cell);
      const double p = target ? cells[k].p_detect : pa;
      out[k] = uniform01(rng_) < p ? 1 : 0;
    }
  };
}

StepReport Swarm::step(const Sensor& sensor) {
  std::vector<std::vector<int>> neighbours;
  StepReport report = sense_and_fuse(sensor, neighbours);
  // 4-5. Centroids, control, safety, stage switch.
  control(neighbours, report);
  ++step_;
  return report;
}

StepReport Swarm::step_with_velocities(const Sensor& sensor, const std::vector<Vector2>& desired_km_s) {
  DIFFEOMAP_ASSERT(desired_km_s.size() == uavs_.size(), "one desired velocity per UAV");
  for (const Vector2& v : desired_km_s) DIFFEOMAP_ASSERT(v.allFinite(), "desired velocities must be finite");
  std::vector<std::vector<int>> neighbours;
  StepReport report = sense_and_fuse(sensor, neighbours);
  for (int i = 0; i < size(); ++i) fly(i, desired_km_s[i], report);
  ++step_;
  return report;
}

StepReport Swarm::sense_and_fuse(const Sensor& sensor, std::vector<std::vector<int>>& neighbours) {
  const int n = size();
  StepReport report;
  report.step = step_;
  report.safety.assign(n, SafetyAction::none);
  report.neighbours.assign(n, 0);
  report.moves.resize(n);

  // 1. Sensing and own-map update.
  for (int i = 0; i < n; ++i) {
    UavState& u = uavs_[i];
    std::vector<FovCell>& cells = seen_[i];
    std::vector<std::uint8_t>& outcomes = outcomes_[i];
    cells.clear();
    fov_cells(grid_->grid, grid_->blocked, params_.sensor, fov_, u.position, u.heading_rad, cells);
    outcomes.assign(cells.size(), 0);
    if (sensor) sensor(i, Span<const FovCell>(cells.data(), cells.size()),
                       Span<std::uint8_t>(outcomes.data(), outcomes.size()));
    const UpdateResult r = maps_[i].update(Span<const FovCell>(cells.data(), cells.size()),
                                           Span<const std::uint8_t>(outcomes.data(), outcomes.size()),
                                           params_.sensor);
    if (params_.stage_switch == StageSwitch::information) {
      const std::size_t w = static_cast<std::size_t>(std::max(1, params_.stagnation_steps));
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

  // 2. Neighbours within R_C (positions at the start of the exchange).
  neighbours.assign(n, {});
  const double rc2 = params_.comm_range_km * params_.comm_range_km;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (j != i && (uavs_[i].position - uavs_[j].position).squaredNorm() <= rc2)
        neighbours[i].push_back(j);
  for (int i = 0; i < n; ++i) report.neighbours[i] = static_cast<int>(neighbours[i].size());

  // 3. Fusion (synchronous).
  if (params_.fusion == FusionRule::consensus) fuse(neighbours);
  else fuse_observations(neighbours);
  return report;
}

void Swarm::fuse(const std::vector<std::vector<int>>& neighbours) {
  const int n = size();
  const double inv_n = 1.0 / n;
  for (int i = 0; i < n; ++i) {
    Pending& p = pending_[i];
    p.cell.clear();
    p.tp.clear();
    p.flags.clear();
    if (neighbours[i].empty()) continue;
    if (stamp_counter_ == std::numeric_limits<int>::max()) {
      std::fill(stamp_.begin(), stamp_.end(), 0);
      stamp_counter_ = 0;
    }
    const int mark = ++stamp_counter_;
    const double w_self = 1.0 - static_cast<double>(neighbours[i].size()) * inv_n;
    auto visit = [&](const ProbabilityMap& m) {
      for (std::int32_t c : m.touched()) {
        if (stamp_[c] == mark) continue;
        stamp_[c] = mark;
        double v = w_self * maps_[i].tp()[c];
        std::uint8_t f = maps_[i].flags()[c];
        for (int j : neighbours[i]) {
          v += inv_n * maps_[j].tp()[c];
          f |= maps_[j].flags()[c];
        }
        f &= static_cast<std::uint8_t>(cell_flags::kObserved | cell_flags::kFound | cell_flags::kCleared);
        if (f & cell_flags::kCleared) v = 0.0;
        p.cell.push_back(c);
        p.tp.push_back(v);
        p.flags.push_back(f);
      }
    };
    visit(maps_[i]);
    for (int j : neighbours[i]) visit(maps_[j]);
  }
  for (int i = 0; i < n; ++i) {
    const Pending& p = pending_[i];
    for (std::size_t k = 0; k < p.cell.size(); ++k) maps_[i].assign(p.cell[k], p.tp[k], p.flags[k]);
  }
}

void Swarm::fuse_observations(const std::vector<std::vector<int>>& neighbours) {
  const int n = size();
  // Found lists from the start of the exchange.
  const std::vector<std::vector<std::int32_t>> found = found_;
  for (int i = 0; i < n; ++i) {
    for (int j : neighbours[i]) {
      maps_[i].absorb(Span<const FovCell>(seen_[j].data(), seen_[j].size()),
                      Span<const std::uint8_t>(outcomes_[j].data(), outcomes_[j].size()), params_.sensor);
      for (std::int32_t c : found[j])
        if (!(maps_[i].flags()[c] & cell_flags::kFound)) {
          maps_[i].declare(c);
          found_[i].push_back(c);
        }
    }
  }
}

Swarm::Flight Swarm::fly(int i, const Vector2& desired, StepReport& report) {
  UavState& u = uavs_[i];
  const ControlParams& cp = params_.control;
  const double theta_max = cp.max_turn_deg * kDeg;
  Vector2 cmd = saturate_speed(desired, cp.v_max_km_s);
  cmd = limit_turn(cmd, u.velocity, u.heading_rad, theta_max);
  const Vector2 prev_dir = u.velocity.norm() > 0.0
                               ? Vector2(u.velocity)
                               : Vector2(std::cos(u.heading_rad), std::sin(u.heading_rad));
  const SafeMove mv = safety_step(map_->free_space(), u.position, cmd * cp.dt_s, prev_dir,
                                  theta_max, cp);
  report.safety[i] = mv.action;
  report.moves[i] = Segment2{u.position, mv.next};
  Flight f;
  f.action = mv.action;
  f.applied = (mv.next - u.position) / cp.dt_s;
  f.heading_before = u.heading_rad;
  // A step shorter than a millionth of the largest step (a UAV held against a wall moves by
  // rounding noise) carries no direction: keep the heading, so the turn limit stays exact.
  const bool held = !(f.applied.norm() * cp.dt_s > 1e-6 * cp.v_max_km_s * cp.dt_s);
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

void Swarm::control(const std::vector<std::vector<int>>& neighbours, StepReport& report) {
  const int n = size();
  const ControlParams& cp = params_.control;
  const double theta_max = cp.max_turn_deg * kDeg;
  const Box2 qbox = map_->image_box();
  // Generators q_j = φ(p_j), from the positions at the start of the step.
  std::vector<Point2> q(n);
  std::vector<Matrix2> jac(n);
  std::vector<std::uint8_t> valid(n, 1);
  for (int i = 0; i < n; ++i) {
    const auto qi = map_->phi(uavs_[i].position);
    const auto ji = map_->jacobian(uavs_[i].position);
    if (!qi || !ji) {
      valid[i] = 0;
      q[i] = uavs_[i].position;
      jac[i] = Matrix2::Identity();
    } else {
      q[i] = *qi;
      jac[i] = *ji;
    }
  }
  std::vector<Point2> others;
  for (int i = 0; i < n; ++i) {
    UavState& u = uavs_[i];
    others.clear();
    for (int j : neighbours[i]) others.push_back(q[j]);
    const Ring cell = voronoi_cell(qbox, q[i], Span<const Point2>(others.data(), others.size()));
    const float* density = maps_[i].density().data();
    const CellMoments mom = push_ ? gather_moments(*push_, cell, density) : gather_moments(*table_, cell, density);
    u.cell_mass = mom.mass;
    Vector2 desired(0.0, 0.0);
    bool have_goal = valid[i] && mom.mass > 0.0;
    Point2 target_q = mom.centroid;
    std::optional<Point2> goal_p;  // the goal in F when known without φ⁻¹
    if (params_.pick == GoalPick::greedy && mom.peak_density > 0.0) {
      long node = mom.peak_node;
      const long samples = push_ ? static_cast<long>(push_->cell.size()) : static_cast<long>(table_->source.size());
      auto cell_of_sample = [&](long k) {
        return push_ ? push_->cell[static_cast<std::size_t>(k)] : table_->source[static_cast<std::size_t>(k)];
      };
      if (u.goal_node >= 0 && u.goal_node < samples && u.goal_node != node) {
        // Hysteresis: stay with a goal still worth it.
        const std::int32_t s = cell_of_sample(u.goal_node);
        const double kept = s >= 0 ? density[s] : 0.0;
        if (kept > 0.0 && kept >= params_.commit_ratio * mom.peak_density) node = u.goal_node;
      }
      u.goal_node = node;
      if (push_) {
        target_q = push_->image[static_cast<std::size_t>(node)];
        goal_p = grid_->grid.center(cell_of_sample(node));
      } else {
        target_q = table_->nodes.center(static_cast<int>(node));
      }
    }
    if (have_goal) {
      const Point2 previous_goal = u.goal;
      if (goal_p) u.goal = *goal_p;
      else if (const auto g = map_->phi_inv(target_q)) u.goal = *g;
      Point2 aim_q = target_q;
      Point2 aim_p = u.goal;  // where the airframe steers for, in F
      if (params_.goal == GoalMode::footprint) {
        // Stand off: aim the airframe d̄ short of the goal on its line of approach, so that it
        // arrives facing the goal with the footprint centre on it.
        // The line of approach is fixed once the UAV is within 2 d̄ of the goal: were it re-taken
        // from the UAV's position, a UAV closer than the footprint's near edge (which cannot see
        // the goal) would chase a stand-off point that turns with it, and hover by the goal.
        const double d = fov_.center_offset();
        const Vector2 to_goal = u.goal - u.position;
        const bool moved = (u.goal - previous_goal).norm() > 0.5 * d;
        if (moved || to_goal.norm() > 2.0 * d || !(u.approach.norm() > 0.0))
          u.approach = to_goal.norm() > 1e-9 ? Vector2(to_goal.normalized())
                                             : Vector2(std::cos(u.heading_rad), std::sin(u.heading_rad));
        // A stand-off point inside an obstacle: turn the line of approach, alternately either
        // way by 22.5°, to the nearest one whose stand-off point is in F (else aim at the goal).
        Point2 standoff = u.goal - d * u.approach;
        std::optional<Point2> a = map_->phi(standoff);
        for (int k = 1; !a && k <= 15; ++k) {
          const Vector2 dir = rotate(u.approach, (k % 2 ? 1.0 : -1.0) * ((k + 1) / 2) * (kPi / 8.0));
          standoff = u.goal - d * dir;
          if ((a = map_->phi(standoff))) u.approach = dir;
        }
        if (a) {
          aim_q = *a;
          aim_p = standoff;
        }
      }
      desired = control_velocity(jac[i], q[i], aim_q, cp.gain);
      if (!desired.allFinite()) desired.setZero();
      // Detour (RouteMode::roadmap): fly the roadmap's first leg in F at full speed.
      if (roadmap_) {
        // The airframe's aim: the goal, or in footprint mode the stand-off point.
        const bool hidden = !roadmap_->visible(u.position, aim_p);
        if (hidden) u.detour = true;
        else if ((aim_p - u.position).norm() < params_.route_release_km) u.detour = false;
        if (u.detour) {
          // In sight, the aim itself (what waypoint() would return after testing it again).
          const Point2 w = hidden ? roadmap_->waypoint(u.position, aim_p) : aim_p;
          const Vector2 leg = w - u.position;
          if (leg.norm() > 0.0) desired = cp.v_max_km_s * leg.normalized();
        }
      }
    } else {
      u.goal = u.position;
    }
    const Flight f = fly(i, desired, report);
    if (roadmap_ && f.action != SafetyAction::none) u.detour = true;
    const Vector2 to_goal = u.goal - u.position;
    if (!f.yawed && params_.goal == GoalMode::footprint && have_goal &&
        f.applied.norm() < params_.look_speed_fraction * cp.v_max_km_s &&
        to_goal.norm() >= fov_.dx1 && to_goal.norm() <= fov_.dx2) {
      // Footprint mode: a UAV that (almost) hovers within the footprint's reach of its goal yaws
      // towards it, so that its sensor, which looks ahead, comes to bear on it. Closer than the
      // near edge it does not: it flies its loop back to the stand-off point.
      yaw_towards(u, f.heading_before, to_goal, theta_max);
    }

    // Stage switch T1 → T2 (eq. 8).
    if (u.stage == Stage::T1) {
      bool switch_now = false;
      if (params_.stage_switch == StageSwitch::position) {
        Point2 looked_at = u.position;  // the footprint centre in footprint mode
        if (params_.goal == GoalMode::footprint)
          looked_at += fov_.center_offset() * Vector2(std::cos(u.heading_rad), std::sin(u.heading_rad));
        if (have_goal && (looked_at - u.goal).norm() < params_.stop_tolerance_km) ++u.still_steps;
        else u.still_steps = 0;
        switch_now = u.still_steps >= params_.stop_steps;
      } else {
        double s = 0.0;
        for (double c : u.recent_change) s += c;
        switch_now = !u.recent_change.empty() && s < params_.stagnation_change;
      }
      if (switch_now) {
        u.stage = Stage::T2;
        maps_[i].set_stage(Stage::T2);
      }
    }
  }
}

}  // namespace diffeomap::runtime
