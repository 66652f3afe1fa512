// The oracle (see oracle.hpp).
#include "oracle.hpp"

#include <cmath>
#include <limits>

#include "bounds.hpp"
#include "diffeomap/geometry.hpp"

namespace searchsim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// How far out the oracle flies for another look, in far reaches of the field of view: far
/// enough that the turn back (θ_max per step) ends with the cell ahead.
constexpr double kGoRoundReaches = 2.5;
/// Directions tried for that point, starting straight ahead.
constexpr int kGoRoundDirections = 8;

/// Length of the polyline from a through `path` (the straight line when there is none).
double path_length(const std::optional<std::vector<Point2>>& path, const Point2& a, const Point2& b) {
  if (!path) return (b - a).norm();
  double l = 0.0;
  Point2 at = a;
  for (const Point2& q : *path) l += (q - at).norm(), at = q;
  return l;
}

/// The grid cell holding p, −1 outside the grid.
int cell_index(const diffeomap::runtime::CellGrid& grid, const Point2& p) {
  const std::optional<int> c = grid.cell_of(p);
  return c ? *c : -1;
}

}  // namespace

/// The tour costs the oracle plans with: path lengths at v_max in steps, one step to declare.
TourCosts OracleMover::costs(const GroundTruth& truth) const {
  const World& w = world_;
  const std::vector<Point2>& aim = aim_;
  const double step = w.limits.speed * w.limits.dt;
  const int n = static_cast<int>(aim.size()), uavs = static_cast<int>(truth.start.size());
  TourCosts c;
  c.declare.assign(n, 1.0);
  c.from_start.assign(uavs, std::vector<double>(n));
  for (int u = 0; u < uavs; ++u)
    for (int j = 0; j < n; ++j) {
      const Point2& from = truth.start[u].position;
      c.from_start[u][j] = std::ceil(path_length(path(from, aim[j]), from, aim[j]) / step);
    }
  c.between.assign(n, std::vector<double>(n, 0.0));
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      c.between[i][j] = c.between[j][i] = std::ceil(path_length(path(aim[i], aim[j]), aim[i], aim[j]) / step);
  return c;
}

std::optional<std::vector<Point2>> OracleMover::path(const Point2& a, const Point2& b) const {
  if (auto p = world_.planner->path(a, b)) return p;
  return world_.fallback_planner().path(a, b);
}

OracleMover::OracleMover(const World& w, const GroundTruth& truth)
    : world_(w), truth_(truth) {
  const int uavs = static_cast<int>(truth.start.size());
  for (const Point2& t : truth.targets) {
    cell_.push_back(cell_index(w.grid, t));
    aim_.push_back(cell_.back() >= 0 ? w.grid.center(cell_.back()) : t);
  }
  done_.assign(aim_.size(), 0);
  tours_ = min_makespan(costs(truth)).tours;
  next_.assign(uavs, 0);
  heading_for_.assign(uavs, -1);
  aimed_cell_.assign(uavs, -1);
  follow_.resize(uavs);
}

void OracleMover::follow_moving_targets() {
  const std::vector<Point2>& now = truth_.targets_at(step_);
  for (size_t j = 0; j < now.size(); ++j) cell_[j] = cell_index(world_.grid, now[j]);
}

bool OracleMover::intercept(int uav, const Point2& at, int j) {
  const double speed = world_.limits.speed * world_.limits.dt;
  const int eta = static_cast<int>(std::ceil((truth_.targets_at(step_)[j] - at).norm() / speed));
  const Point2& then = truth_.targets_at(step_ + eta)[j];
  const int c = cell_index(world_.grid, then);
  aim_[j] = c >= 0 ? world_.grid.center(c) : then;
  return c != aimed_cell_[uav];
}

void OracleMover::declared(const std::vector<int>& cells) {
  for (int c : cells)
    for (size_t j = 0; j < cell_.size(); ++j)
      if (cell_[j] == c) done_[j] = 1;
}

int OracleMover::current_target(int uav, const Point2& at) {
  std::vector<int>& tour = tours_[uav];
  while (next_[uav] < tour.size() && done_[tour[next_[uav]]]) ++next_[uav];
  if (next_[uav] < tour.size()) return tour[next_[uav]];
  int nearest = -1;  // its own tour is done: the nearest undeclared target
  double best = kInf;
  for (size_t j = 0; j < aim_.size(); ++j)
    if (!done_[j] && (aim_[j] - at).norm() < best) best = (aim_[j] - at).norm(), nearest = static_cast<int>(j);
  return nearest;
}

void OracleMover::head_for(int uav, const Point2& at, int j) {
  const auto p = path(at, aim_[j]);
  follow_[uav].waypoints.clear();
  if (p) follow_[uav].waypoints.assign(p->begin(), p->end());
  else follow_[uav].waypoints.push_back(aim_[j]);
  heading_for_[uav] = j;
  aimed_cell_[uav] = cell_index(world_.grid, aim_[j]);
}

void OracleMover::go_round(int uav, const Pose2& pose, int j) {
  const double out = kGoRoundReaches * fov_far_reach(world_.fov);
  for (int k = 0; k < kGoRoundDirections; ++k) {
    const double a = pose.heading_rad + 2.0 * diffeomap::kPi * k / kGoRoundDirections;
    const Point2 p = aim_[j] + out * Vector2(std::cos(a), std::sin(a));
    if (!world_.free.contains(p, world_.margin)) continue;
    const auto there = path(pose.position, p);
    const auto back = path(p, aim_[j]);
    if (!there || !back) continue;
    follow_[uav].waypoints.assign(there->begin(), there->end());
    follow_[uav].waypoints.insert(follow_[uav].waypoints.end(), back->begin(), back->end());
    heading_for_[uav] = j;
    return;
  }
  head_for(uav, pose.position, j);
}

std::vector<Pose2> OracleMover::step(const std::vector<Pose2>& poses) {
  std::vector<Pose2> next(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    const int uav = static_cast<int>(i);
    const int j = current_target(uav, poses[i].position);
    if (j < 0) {
      next[i] = poses[i];
      continue;
    }
    const bool moved = !truth_.paths.empty() && intercept(uav, poses[i].position, j);
    if (heading_for_[uav] != j || moved) head_for(uav, poses[i].position, j);
    else if (follow_[uav].done()) go_round(uav, poses[i], j);
    next[i] = follow_[uav].step(poses[i], world_.limits, world_.free);
  }
  ++step_;
  if (!truth_.paths.empty()) follow_moving_targets();
  return next;
}

}  // namespace searchsim
