#include "diffeomap/runtime/swarm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/scenario_search.hpp"  // kMaxScenarioCells, uniform01
#include "diffeomap/text.hpp"

namespace diffeomap::runtime {

namespace {
// The line of approach of GoalMode::footprint turns in steps of 22.5°, up to 15 turns (±180°).
constexpr double kStandoffTurnRad = kPi / 8.0;
constexpr int kStandoffTurns = 15;
// CoveragePattern::spiral: the looked-at peak is planned only while its fused TP is at least this
// share of the prior's top: a cell looked at and seen empty sinks to about a fifth of its prior,
// so what passes has had a positive look.
constexpr double kLookedPeakFloor = 0.5;

// Unit vector of a heading, radians from +x.
Vector2 heading_vector(double heading_rad) { return {std::cos(heading_rad), std::sin(heading_rad)}; }


// Yaws a UAV in place from heading_before towards a direction, by at most θ_max; the next turn
// limit is measured from the new heading.
void yaw_towards(UavState& u, double heading_before, const Vector2& dir, double theta_max) {
  const double psi = std::remainder(std::atan2(dir.y(), dir.x()) - heading_before, 2.0 * kPi);
  u.heading_rad = heading_before + std::clamp(psi, -theta_max, theta_max);
  u.velocity.setZero();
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
  positive("cell_km", p.cell_km);
  positive("dt_s", p.control.dt_s);
  positive("v_max_km_s", p.control.v_max_km_s);
  positive("sigma_km", p.sigma_km);
  if (p.plan == GoalPlan::peaks) positive("replan_s", p.replan_s);
  if (p.pattern == CoveragePattern::spiral) {
    positive("pattern_chunk_km", p.pattern_chunk_km);
    positive("pattern_radius_sigma", p.pattern_radius_sigma);
  }
  if (p.probability_map.confirm_looks < 0 || p.probability_map.confirm_looks > 250)
    throw Error(printf_string("Swarm: confirm_looks = %d: must be in [0, 250]", p.probability_map.confirm_looks));
  if (!(p.control.max_turn_rad >= 0.0) || !std::isfinite(p.control.max_turn_rad))
    throw Error(printf_string("Swarm: max_turn_rad = %g: must be a finite number >= 0", p.control.max_turn_rad));
  if (!(p.control.clearance_km >= 0.0) || !std::isfinite(p.control.clearance_km))
    throw Error(printf_string("Swarm: clearance_km = %g: must be a finite number >= 0", p.control.clearance_km));
  if (p.route == RouteMode::roadmap && !(p.route_margin_km > p.control.clearance_km))
    throw Error(printf_string("Swarm: route_margin_km = %g: the roadmap's margin must exceed clearance_km = %g",
                              p.route_margin_km, p.control.clearance_km));
  const FreeSpace& free = transform->free_space();
  const Vector2 e = free.box().extent();
  const double cells = std::max(1.0, std::round(e.x() / p.cell_km)) * std::max(1.0, std::round(e.y() / p.cell_km));
  if (!(cells <= kMaxScenarioCells))
    throw Error(printf_string("Swarm: cell_km = %g gives %g cells over the free space's box (at most %g)", p.cell_km,
                              cells, kMaxScenarioCells));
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

Swarm::Swarm(std::shared_ptr<const Transform> transform, SwarmParams params, std::vector<UavState> uavs)
    : transform_(std::move(transform)), params_(std::move(params)), uavs_(std::move(uavs)), rng_(params_.seed) {
  check_swarm_input(transform_.get(), params_, uavs_);
  fov_ = FovShape::from(params_.sensor);
  const FreeSpace& free = transform_->free_space();
  auto grid = std::make_shared<SearchGrid>();
  grid->grid = CellGrid::with_cell_size(free.box(), params_.cell_km);
  const int n = grid->grid.cells();
  grid->blocked.assign(static_cast<std::size_t>(n), 0);
  for (int c = 0; c < n; ++c) grid->blocked[c] = free.contains(grid->grid.center(c)) ? 0 : 1;
  grid->prior = make_prior(grid->grid, grid->blocked, params_.prior, params_.target_means,
                           params_.sigma_km);
  grid->prepare();
  grid_ = grid;
  prior_peak_tp_ = grid->prior.empty() ? 0.0 : *std::max_element(grid->prior.begin(), grid->prior.end());
  const int side = params_.density_side > 0 ? params_.density_side
                                            : std::max(grid->grid.nx, grid->grid.ny);
  if (params_.quadrature == Quadrature::pullback)
    table_ = std::make_shared<ResamplingTable>(transform_->resampling_table(grid->grid, grid->blocked, side));
  else
    push_ = std::make_shared<PushforwardTable>(runtime::pushforward_table(*transform_, grid->grid, grid->blocked, side));
  if (params_.route == RouteMode::roadmap) {
    roadmap_ = std::make_shared<Roadmap>(free, params_.route_margin_km, params_.control.clearance_km);
  }
  probability_maps_.reserve(uavs_.size());
  for (std::size_t i = 0; i < uavs_.size(); ++i) {
    probability_maps_.emplace_back(*grid_, params_.probability_map);
    if (uavs_[i].stage != Stage::T1) probability_maps_.back().set_stage(uavs_[i].stage);
    uavs_[i].goal = uavs_[i].position;
  }
  declared_.assign(static_cast<std::size_t>(n), 0);
  plan_.tours.assign(uavs_.size(), {});
  if (params_.plan == GoalPlan::peaks && params_.pattern == CoveragePattern::spiral) build_pattern();
  pattern_tours_.assign(uavs_.size(), {});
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
  if (outcomes.size() != uavs_.size())
    throw Error(printf_string("Swarm::step: %zu outcome lists for %zu UAVs", outcomes.size(), uavs_.size()));
  for (std::size_t i = 0; i < uavs_.size(); ++i)
    if (const std::size_t seen = view(static_cast<int>(i)).size(); outcomes[i].size() != seen)
      throw Error(printf_string("Swarm::step: UAV %zu: %zu outcomes for the %zu cells it sees", i, outcomes[i].size(),
                                seen));
  return step([&](int i, Span<const FovCell>, Span<std::uint8_t> out) {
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
  if (desired_km_s.size() != uavs_.size())
    throw Error(printf_string("Swarm::step_with_velocities: %zu velocities for %zu UAVs", desired_km_s.size(),
                              uavs_.size()));
  for (std::size_t i = 0; i < desired_km_s.size(); ++i)
    if (!desired_km_s[i].allFinite())
      throw Error(printf_string("Swarm::step_with_velocities: UAV %zu: velocity (%g, %g) km/s is not finite", i,
                                desired_km_s[i].x(), desired_km_s[i].y()));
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
    const UpdateResult r = probability_maps_[i].update(Span<const FovCell>(cells.data(), cells.size()),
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
  if (params_.fusion == FusionRule::consensus) fuse_consensus(neighbours);
  else fuse_observations(neighbours);
  return report;
}

void Swarm::fuse_consensus(const std::vector<std::vector<int>>& neighbours) {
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
        double v = w_self * probability_maps_[i].tp()[c];
        std::uint8_t f = probability_maps_[i].flags()[c];
        for (int j : neighbours[i]) {
          v += inv_n * probability_maps_[j].tp()[c];
          f |= probability_maps_[j].flags()[c];
        }
        f &= static_cast<std::uint8_t>(cell_flags::kObserved | cell_flags::kFound | cell_flags::kCleared);
        if (f & cell_flags::kCleared) v = 0.0;
        p.cell.push_back(c);
        p.tp.push_back(v);
        p.flags.push_back(f);
      }
    };
    visit(probability_maps_[i]);
    for (int j : neighbours[i]) visit(probability_maps_[j]);
  }
  for (int i = 0; i < n; ++i) {
    const Pending& p = pending_[i];
    for (std::size_t k = 0; k < p.cell.size(); ++k) probability_maps_[i].assign(p.cell[k], p.tp[k], p.flags[k]);
  }
}

void Swarm::fuse_observations(const std::vector<std::vector<int>>& neighbours) {
  const int n = size();
  // Found lists from the start of the exchange.
  const std::vector<std::vector<std::int32_t>> found = found_;
  for (int i = 0; i < n; ++i) {
    for (int j : neighbours[i]) {
      probability_maps_[i].absorb(Span<const FovCell>(seen_[j].data(), seen_[j].size()),
                      Span<const std::uint8_t>(outcomes_[j].data(), outcomes_[j].size()), params_.sensor);
      for (std::int32_t c : found[j])
        if (!(probability_maps_[i].flags()[c] & cell_flags::kFound)) {
          probability_maps_[i].declare(c);
          found_[i].push_back(c);
        }
    }
  }
}

Swarm::Flight Swarm::fly(int i, const Vector2& desired, StepReport& report) {
  UavState& u = uavs_[i];
  const ControlParams& cp = params_.control;
  const double theta_max = cp.max_turn_rad;
  Vector2 cmd = saturate_speed(desired, cp.v_max_km_s);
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

Swarm::Target Swarm::pick_target(int i, const CellMoments& mom) const {
  const UavState& u = uavs_[i];
  Target t{mom.centroid, std::nullopt, u.goal_node};
  if (params_.pick != GoalPick::greedy || !(mom.peak_density > 0.0)) return t;
  const float* density = probability_maps_[i].density().data();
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
  t.node = node;
  if (push_) {
    t.q = push_->image[static_cast<std::size_t>(node)];
    t.p = grid_->grid.center(cell_of_sample(node));
  } else {
    t.q = table_->nodes.center(static_cast<int>(node));
  }
  return t;
}

std::optional<Swarm::Target> Swarm::planned_target(int i) const {
  if (params_.plan != GoalPlan::peaks || plan_.tours[i].empty())
    return std::nullopt;
  const Point2 p = plan_.peaks[static_cast<std::size_t>(plan_.tours[i].front())];
  const std::optional<Point2> q = transform_->phi(p);
  if (!q) return std::nullopt;
  return Target{*q, p, -1};
}

void Swarm::build_pattern() {
  const FreeSpace& free = transform_->free_space();
  const CellGrid& grid = grid_->grid;
  const auto in_free = [&](const Point2& p) {
    const std::optional<std::int32_t> c = grid.cell_of(p);
    return c && !grid_->blocked[*c] && free.contains(p);
  };
  SpiralShape shape;
  shape.radius_km = params_.pattern_radius_sigma * params_.sigma_km;
  shape.lane_km = 2.0 * fov_.dy;
  shape.spacing_km = Swarm::kPatternSpacingCells * params_.cell_km;
  shape.chunk_km = params_.pattern_chunk_km;
  chunks_ = spiral_chunks(params_.target_means, shape, in_free);
  chunk_cells_.clear();
  for (const PatternChunk& chunk : chunks_) {
    std::vector<std::int32_t> cells;
    for (const Point2& p : chunk.points) cells.push_back(*grid.cell_of(p));
    chunk_cells_.push_back(std::move(cells));
  }
}

bool Swarm::pattern_seen(int chunk, std::size_t k) const {
  const std::int32_t c = chunk_cells_[static_cast<std::size_t>(chunk)][k];
  return std::any_of(probability_maps_.begin(), probability_maps_.end(),
                     [c](const ProbabilityMap& m) { return (m.flags()[c] & cell_flags::kObserved) != 0; });
}

std::optional<Point2> Swarm::pattern_point(int i) const {
  if (chunks_.empty() || !plan_.tours[i].empty() || pattern_tours_[i].empty()) return std::nullopt;
  const int j = pattern_tours_[i].front();
  const UavState& u = uavs_[i];
  const std::vector<Point2>& points = chunks_[static_cast<std::size_t>(j)].points;
  const auto k = pattern_goal(points, [&](std::size_t k) { return pattern_seen(j, k); }, u.position, u.heading_rad,
                              fov_.dx2);
  if (!k) return std::nullopt;
  return points[*k];
}

std::vector<Swarm::OpenChunk> Swarm::open_chunks() const {
  const double step_km = params_.control.v_max_km_s * params_.control.dt_s;
  const double share = 1.0 / static_cast<double>(probability_maps_.size());
  std::vector<OpenChunk> open;
  for (int j = 0; j < static_cast<int>(chunks_.size()); ++j) {
    const std::vector<Point2>& points = chunks_[static_cast<std::size_t>(j)].points;
    OpenChunk o{j, {}, 0.0, 0.0};
    int unseen = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
      if (pattern_seen(j, k)) continue;
      if (unseen++ == 0) o.first = points[k];
      const std::int32_t c = chunk_cells_[static_cast<std::size_t>(j)][k];
      for (const ProbabilityMap& m : probability_maps_) o.mass += share * m.tp()[c];
    }
    if (unseen == 0) continue;
    o.arc_steps = unseen * Swarm::kPatternSpacingCells * params_.cell_km / step_km;
    open.push_back(o);
  }
  return open;
}

std::vector<std::vector<int>> Swarm::assign_chunks(const std::vector<std::vector<int>>& current) const {
  const double step_km = params_.control.v_max_km_s * params_.control.dt_s;
  const std::vector<OpenChunk> open = open_chunks();
  std::vector<std::vector<int>> tours(uavs_.size());
  std::vector<std::uint8_t> taken(open.size(), 0);
  // Every UAV keeps the chunk it flies (or was flying before a peak took it) while it is open.
  for (std::size_t u = 0; u < tours.size(); ++u) {
    if (current[u].empty()) continue;
    for (std::size_t j = 0; j < open.size(); ++j)
      if (open[j].chunk == current[u].front() && !taken[j]) {
        taken[j] = 1;
        tours[u].push_back(open[j].chunk);
      }
  }
  // The others, best pair first: the chunk whose unseen belief mass per step of travel and
  // flight is largest.
  for (;;) {
    double best_rate = 0.0;
    std::size_t best_u = tours.size(), best_j = open.size();
    for (std::size_t u = 0; u < tours.size(); ++u) {
      if (!tours[u].empty()) continue;
      for (std::size_t j = 0; j < open.size(); ++j) {
        if (taken[j]) continue;
        const double travel = (open[j].first - uavs_[u].position).norm() / step_km;
        const double rate = open[j].mass / (travel + open[j].arc_steps);
        if (rate > best_rate) best_rate = rate, best_u = u, best_j = j;
      }
    }
    if (best_u == tours.size()) break;
    taken[best_j] = 1;
    tours[best_u].push_back(open[best_j].chunk);
  }
  return tours;
}

void Swarm::update_pattern() {
  bool starved = false;
  for (std::size_t u = 0; u < uavs_.size(); ++u) {
    std::vector<int>& tour = pattern_tours_[u];
    tour.erase(std::remove_if(tour.begin(), tour.end(),
                              [&](int j) {
                                const std::size_t n = chunks_[static_cast<std::size_t>(j)].points.size();
                                for (std::size_t k = 0; k < n; ++k)
                                  if (!pattern_seen(j, k)) return false;
                                return true;
                              }),
               tour.end());
    starved = starved || tour.empty();
  }
  if (starved) pattern_tours_ = assign_chunks(pattern_tours_);
}

Vector2 Swarm::pattern_velocity(UavState& u, const Point2& point) const {
  const Vector2 leg = point - u.position;
  const Vector2 straight = leg.norm() > 0.0 ? Vector2(params_.control.v_max_km_s * leg.normalized()) : Vector2(0.0, 0.0);
  if (!roadmap_) return straight;
  const Route r = route(u, point, straight);
  u.detour = r.detour;
  return r.desired;
}

std::vector<std::int32_t> Swarm::plan_peak_cells() const {
  const std::vector<double> fused = fused_tp(*grid_, probability_maps_);
  const auto peaks_at = [&](double reference_tp) {
    return belief_peaks(grid_->grid, fused, params_.peak_share * reference_tp, params_.peak_separation_km,
                        params_.plan_max_peaks);
  };
  std::vector<std::int32_t> cells = peaks_at(prior_peak_tp_);
  if (!chunks_.empty() && cells.empty()) return looked_peak(fused);
  if (params_.peak_reference == PeakReference::prior || !cells.empty()) return cells;
  return peaks_at(fused_top_tp(fused));
}

std::vector<std::int32_t> Swarm::looked_peak(const std::vector<double>& fused) const {
  const double level_tp = params_.peak_share * prior_peak_tp_;
  std::vector<double> looked(fused.size(), -1.0);
  for (std::size_t c = 0; c < fused.size(); ++c)
    if (fused[c] >= 0.0 && grid_->prior[c] >= level_tp && std::any_of(probability_maps_.begin(), probability_maps_.end(), [&](const ProbabilityMap& m) {
          return (m.flags()[c] & cell_flags::kObserved) != 0;
        }))
      looked[c] = fused[c];
  const double top = fused_top_tp(looked);
  if (!(top >= kLookedPeakFloor * prior_peak_tp_)) return {};
  return belief_peaks(grid_->grid, looked, params_.peak_share * top, params_.peak_separation_km, 1);
}

void Swarm::update_plan() {
  const std::vector<std::int32_t> cells = plan_peak_cells();
  std::vector<Point2> fresh;
  fresh.reserve(cells.size());
  for (std::int32_t c : cells) fresh.push_back(grid_->grid.center(c));
  const std::vector<int> match = match_peaks(plan_.peaks, fresh, params_.peak_separation_km);
  const bool due = plan_.planned_step < 0 || (step_ - plan_.planned_step) * params_.control.dt_s >= params_.replan_s;
  if (same_peaks(match, fresh.size()) && !due) {
    // The same peaks, perhaps a few cells on: follow them.
    for (std::size_t k = 0; k < match.size(); ++k) plan_.peaks[k] = fresh[static_cast<std::size_t>(match[k])];
    return;
  }
  plan_ = replan(fresh, match);
}

PeakPlan Swarm::replan(const std::vector<Point2>& fresh, const std::vector<int>& match) const {
  const TourCosts costs = plan_costs(fresh);
  std::vector<std::vector<int>> kept(uavs_.size());
  std::vector<std::uint8_t> planned(fresh.size(), 0);
  for (std::size_t u = 0; u < kept.size(); ++u)
    for (int k : plan_.tours[u])
      if (const int j = match[static_cast<std::size_t>(k)]; j >= 0) {
        kept[u].push_back(j);
        planned[static_cast<std::size_t>(j)] = 1;
      }
  std::vector<int> unplanned;
  for (std::size_t j = 0; j < fresh.size(); ++j)
    if (!planned[j]) unplanned.push_back(static_cast<int>(j));
  const MakespanPlan carried = extend_greedily(costs, std::move(kept), unplanned);
  const MakespanPlan best = min_makespan(costs);
  const bool first = plan_.planned_step < 0;
  const bool better = best.makespan < (1.0 - params_.plan_hysteresis) * carried.makespan;
  return PeakPlan{fresh, first || better ? best.tours : carried.tours, step_};
}

TourCosts Swarm::plan_costs(const std::vector<Point2>& peaks) const {
  const std::size_t n = peaks.size(), uavs = uavs_.size();
  const double step_km = params_.control.v_max_km_s * params_.control.dt_s;
  std::vector<Point2> from;  // the UAVs, then the peaks
  from.reserve(uavs + n);
  for (const UavState& u : uavs_) from.push_back(u.position);
  from.insert(from.end(), peaks.begin(), peaks.end());
  const std::vector<std::vector<double>> km = travel_km(from, peaks);
  TourCosts c;
  c.from_start.assign(uavs, std::vector<double>(n, 0.0));
  for (std::size_t u = 0; u < uavs; ++u)
    for (std::size_t j = 0; j < n; ++j) c.from_start[u][j] = km[u][j] / step_km;
  c.between.assign(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) c.between[i][j] = c.between[j][i] = km[uavs + i][j] / step_km;
  // The looks a declaration takes at the peak: one past P_max plus the confirmation looks.
  c.declare.assign(n, static_cast<double>(params_.probability_map.confirm_looks + 1));
  return c;
}

std::vector<std::vector<double>> Swarm::travel_km(const std::vector<Point2>& from,
                                                  const std::vector<Point2>& to) const {
  std::vector<std::vector<double>> km =
      roadmap_ ? roadmap_->path_lengths(from, to)
               : std::vector<std::vector<double>>(from.size(), std::vector<double>(to.size(), std::numeric_limits<double>::infinity()));
  for (std::size_t i = 0; i < from.size(); ++i)
    for (std::size_t j = 0; j < to.size(); ++j)
      if (!std::isfinite(km[i][j])) km[i][j] = (to[j] - from[i]).norm();  // no route: straight
  return km;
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

Swarm::Route Swarm::route(const UavState& u, const Point2& aim_p, const Vector2& law_velocity) const {
  // The airframe's aim: the goal, or in footprint mode the stand-off point.
  const bool hidden = !roadmap_->visible(u.position, aim_p);
  Route r{law_velocity, u.detour};
  if (hidden) r.detour = true;
  else if ((aim_p - u.position).norm() < params_.route_release_km) r.detour = false;
  if (r.detour) {
    // In sight, the aim itself (what waypoint() would return after testing it again).
    const Point2 w = hidden ? roadmap_->waypoint(u.position, aim_p) : aim_p;
    const Vector2 leg = w - u.position;
    if (leg.norm() > 0.0) r.desired = params_.control.v_max_km_s * leg.normalized();
  }
  return r;
}

bool Swarm::looks_at_goal(const UavState& u, const Flight& f, bool have_goal) const {
  // Footprint mode: a UAV that (almost) hovers within the footprint's reach of its goal yaws
  // towards it, so that its sensor, which looks ahead, comes to bear on it. Closer than the near
  // edge it does not: it flies its loop back to the stand-off point.
  const double to_goal = (u.goal - u.position).norm();
  return !f.yawed && params_.goal == GoalMode::footprint && have_goal &&
         f.applied.norm() < params_.look_speed_fraction * params_.control.v_max_km_s && to_goal >= fov_.dx1 &&
         to_goal <= fov_.dx2;
}

Swarm::StageCheck Swarm::stage_check(const UavState& u, bool have_goal) const {
  // Stage switch T1 → T2 (eq. 8).
  StageCheck c{false, u.still_steps};
  if (params_.stage_switch == StageSwitch::position) {
    Point2 looked_at = u.position;  // the footprint centre in footprint mode
    if (params_.goal == GoalMode::footprint) looked_at += fov_.center_offset() * heading_vector(u.heading_rad);
    if (have_goal && (looked_at - u.goal).norm() < params_.stop_tolerance_km) ++c.still_steps;
    else c.still_steps = 0;
    c.switch_now = c.still_steps >= params_.stop_steps;
  } else {
    double s = 0.0;
    for (double change : u.recent_change) s += change;
    c.switch_now = !u.recent_change.empty() && s < params_.stagnation_change;
  }
  return c;
}

void Swarm::control(const std::vector<std::vector<int>>& neighbours, StepReport& report) {
  const ControlParams& cp = params_.control;
  // Generators q_j = φ(p_j), from the positions at the start of the step.
  const Generators g = generators();
  if (params_.plan == GoalPlan::peaks) update_plan();
  if (!chunks_.empty()) update_pattern();
  for (int i = 0; i < size(); ++i) {
    UavState& u = uavs_[i];
    const CellMoments mom = cell_moments(i, g.q, neighbours[i]);
    u.cell_mass = mom.mass;
    const std::optional<Target> planned = planned_target(i);
    const std::optional<Point2> lane = planned ? std::nullopt : pattern_point(i);
    const bool have_goal = lane || (g.valid[i] && (planned || mom.mass > 0.0));
    const Target target = planned ? *planned : pick_target(i, mom);
    u.goal_node = lane ? -1 : target.node;
    Vector2 desired(0.0, 0.0);
    if (lane) {
      u.goal = *lane;
      desired = pattern_velocity(u, *lane);
    } else if (have_goal) {
      const Point2 previous_goal = u.goal;
      if (target.p) u.goal = *target.p;
      else if (const auto goal = transform_->phi_inv(target.q)) u.goal = *goal;
      Aim aim{target.q, u.goal};  // the airframe steers for aim.p, in F
      if (params_.goal == GoalMode::footprint) {
        const FootprintAim f = footprint_aim(u, previous_goal);
        u.approach = f.approach;
        if (f.aim) aim = *f.aim;
      }
      desired = control_velocity(g.jacobian[i], g.q[i], aim.q, cp.gain);
      if (!desired.allFinite()) desired.setZero();
      // Detour (RouteMode::roadmap): fly the roadmap's first leg in F at full speed.
      if (roadmap_) {
        const Route r = route(u, aim.p, desired);
        u.detour = r.detour;
        desired = r.desired;
      }
    } else {
      u.goal = u.position;
    }
    const Flight f = fly(i, desired, report);
    if (roadmap_ && f.action != SafetyAction::none) u.detour = true;
    if (looks_at_goal(u, f, have_goal)) yaw_towards(u, f.heading_before, u.goal - u.position, cp.max_turn_rad);
    if (u.stage == Stage::T1) {
      const StageCheck c = stage_check(u, have_goal);
      u.still_steps = c.still_steps;
      if (c.switch_now) {
        u.stage = Stage::T2;
        probability_maps_[i].set_stage(Stage::T2);
      }
    }
  }
}

}  // namespace diffeomap::runtime
