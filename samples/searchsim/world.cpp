// Ground truth, true sensor and referee (see world.hpp).
#include "world.hpp"

#include <cmath>
#include <limits>

#include "diffeomap/error.hpp"

namespace searchsim {

namespace rt = diffeomap::runtime;

std::vector<std::uint8_t> blocked_cells(const rt::CellGrid& grid, const FreeSpace& free) {
  std::vector<std::uint8_t> b(grid.cells(), 0);
  for (int c = 0; c < grid.cells(); ++c) b[c] = free.contains(grid.center(c)) ? 0 : 1;
  return b;
}

Sensor::Sensor(const Scenario& s, const rt::CellGrid& grid, std::vector<std::uint8_t> blocked,
               const std::vector<Point2>& targets)
    : params_(sensor_params(s)), fov_(rt::FovShape::from(params_)), grid_(grid),
      blocked_(std::move(blocked)), truth_(params_, grid, targets) {}

void Sensor::move_targets(const std::vector<Point2>& targets) { truth_ = rt::TrueTargetModel(params_, grid_, targets); }

Reading Sensor::read(const Pose2& pose, std::mt19937_64& rng) const {
  Reading r;
  rt::fov_cells(grid_, blocked_, params_, fov_, pose.position, pose.heading_rad, r.cells);
  r.detected.assign(r.cells.size(), 0);
  r.any = fire(pose, r.cells.data(), r.cells.size(), r.detected.data(), rng);
  return r;
}

bool Sensor::fire(const Pose2& pose, const rt::FovCell* cells, size_t n, std::uint8_t* outcomes,
                  std::mt19937_64& rng) const {
  return truth_.detect(pose.position, rt::Span<const rt::FovCell>(cells, n), rt::Span<std::uint8_t>(outcomes, n), rng);
}

int RunMetrics::found() const {
  int n = 0;
  for (double t : found_time_s) n += std::isnan(t) ? 0 : 1;
  return n;
}

Referee::Referee(const Scenario& s, const FreeSpace& free, const rt::CellGrid& grid,
                 std::vector<int> target_cells)
    : free_(free), max_step_(s.speed * s.dt_s), max_turn_(s.max_turn_rad),
      target_cells_(std::move(target_cells)), observed_(grid.cells(), 0), last_step_(grid.cells(), -1),
      last_uav_(grid.cells(), -1), judged_(grid.cells(), 0) {
  m_.found_time_s.assign(target_cells_.size(), std::numeric_limits<double>::quiet_NaN());
}

void Referee::observe(const std::vector<Reading>& readings) {
  for (size_t i = 0; i < readings.size(); ++i)
    for (const auto& fc : readings[i].cells) {
      const int c = fc.cell;
      ++m_.observations;
      if (observed_[c]) {
        ++m_.repeated;
        const bool own_previous_step = last_uav_[c] == static_cast<int>(i) && last_step_[c] == step_ - 1;
        if (!own_previous_step) ++m_.revisited;
      }
      observed_[c] = 1;
      last_step_[c] = step_;
      last_uav_[c] = static_cast<int>(i);
    }
  ++step_;
}

void Referee::move(const std::vector<Pose2>& from, const std::vector<Pose2>& to) {
  DIFFEOMAP_ASSERT(from.size() == to.size(), "one pose per UAV before and after the step");
  for (size_t i = 0; i < from.size(); ++i) {
    if (!free_.segment_free(from[i].position, to[i].position)) ++m_.incursions;
    const double step = (to[i].position - from[i].position).norm();
    const double turn = std::abs(wrap_angle(to[i].heading_rad - from[i].heading_rad));
    if (step > max_step_ * (1.0 + 1e-6) + 1e-12 || turn > max_turn_ + 1e-6) ++m_.kinematic_violations;
  }
}

void Referee::move_targets(const std::vector<Point2>& from, const std::vector<Point2>& to, std::vector<int> cells) {
  DIFFEOMAP_ASSERT(from.size() == to.size() && cells.size() == target_cells_.size(), "one position per target");
  for (size_t k = 0; k < from.size(); ++k)
    if (!free_.segment_free(from[k], to[k])) ++m_.target_incursions;
  target_cells_ = std::move(cells);
}

void Referee::declare(const std::vector<int>& cells, double t_s) {
  for (int c : cells) {
    if (c < 0 || c >= static_cast<int>(judged_.size()) || judged_[c]) continue;
    judged_[c] = 1;
    m_.declared_cells.push_back(c);
    bool hit = false;
    for (size_t k = 0; k < target_cells_.size(); ++k)
      if (target_cells_[k] == c) {
        hit = true;
        if (std::isnan(m_.found_time_s[k])) m_.found_time_s[k] = t_s;
      }
    if (!hit) ++m_.false_targets;
  }
  if (!m_.time_all_s && m_.found() == static_cast<int>(m_.found_time_s.size())) m_.time_all_s = t_s;
}

}  // namespace searchsim
