// Baseline kinematics and planners (see motion.hpp).
#include "motion.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace searchsim {

Pose2 steer(const Pose2& pose, const Point2& goal, const Limits& lim, const FreeSpace& free) {
  const Vector2 d = goal - pose.position;
  const double dist = d.norm();
  if (dist < 1e-12) return pose;
  const double err = wrap_angle(std::atan2(d.y(), d.x()) - pose.heading_rad);
  const double turn = std::clamp(err, -lim.max_turn, lim.max_turn);
  const double heading = wrap_angle(pose.heading_rad + turn);
  const double residual = std::abs(err - turn);
  double step = std::min(lim.speed * lim.dt, dist) * std::max(0.0, std::cos(residual));
  const Vector2 dir(std::cos(heading), std::sin(heading));
  Point2 next = pose.position + step * dir;
  for (int i = 0; i < 12 && step > 0.0 && !free.segment_free(pose.position, next); ++i) {
    step *= 0.5;
    next = pose.position + step * dir;
  }
  if (!free.segment_free(pose.position, next)) next = pose.position;
  Pose2 out;
  out.position = next;
  out.heading_rad = heading;
  return out;
}

Pose2 PathFollower::step(const Pose2& pose, const Limits& lim, const FreeSpace& free) {
  const double accept = 0.5 * lim.speed * lim.dt;
  while (!waypoints.empty() && (waypoints.front() - pose.position).norm() < accept) waypoints.pop_front();
  if (waypoints.empty()) return pose;
  return steer(pose, waypoints.front(), lim, free);
}

std::vector<LaneRun> lane_runs(const FreeSpace& free, double y, double margin) {
  std::vector<double> xs;
  auto cut = [&](const Ring& r) {
    for (size_t i = 0; i < r.size(); ++i) {
      const Point2& a = r[i];
      const Point2& b = r[(i + 1) % r.size()];
      if ((a.y() > y) != (b.y() > y)) xs.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
    }
  };
  cut(free.region());
  for (const Ring& o : free.obstacles()) cut(o);
  std::sort(xs.begin(), xs.end());
  std::vector<LaneRun> runs;
  for (size_t i = 0; i + 1 < xs.size(); ++i) {
    const double x0 = xs[i] + margin, x1 = xs[i + 1] - margin;
    if (x1 <= x0) continue;
    if (!free.contains(Point2(0.5 * (xs[i] + xs[i + 1]), y))) continue;
    runs.push_back({Point2(x0, y), Point2(x1, y)});
  }
  return runs;
}

// ---- sweep ----

SweepMover::SweepMover(const FreeSpace& free, const PathPlanner& planner, const Limits& lim,
                       double lane_width, double margin, const std::vector<Pose2>& start)
    : free_(free), planner_(planner), lim_(lim) {
  const int uavs = static_cast<int>(start.size());
  const Box2& box = free.bbox();
  std::vector<std::vector<LaneRun>> lanes;
  std::vector<double> length;
  for (double y = box.min.y() + 0.5 * lane_width; y < box.max.y(); y += lane_width) {
    auto runs = lane_runs(free, y, margin);
    double l = 0.0;
    for (const auto& r : runs) l += (r.b - r.a).norm();
    if (runs.empty()) continue;
    lanes.push_back(std::move(runs));
    length.push_back(l);
  }
  const double total = std::accumulate(length.begin(), length.end(), 0.0);
  // Block boundaries: lane indices where the cumulative free length crosses k·total/uavs.
  std::vector<int> first(uavs + 1, static_cast<int>(lanes.size()));
  first[0] = 0;
  double cum = 0.0;
  int k = 1;
  for (size_t j = 0; j < lanes.size() && k < uavs; ++j) {
    cum += length[j];
    while (k < uavs && cum >= k * total / uavs - 0.5 * length[j]) first[k++] = static_cast<int>(j) + 1;
  }
  for (int b = 1; b <= uavs; ++b) first[b] = std::max(first[b], first[b - 1]);
  // Blocks go to UAVs in the order of their start y.
  std::vector<int> order(uavs);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return start[a].position.y() < start[b].position.y(); });
  plans_.assign(uavs, {});
  follow_.assign(uavs, {});
  pass_.assign(uavs, 0);
  for (int b = 0; b < uavs; ++b) {
    const int i = order[b];
    const int j0 = first[b], j1 = first[b + 1];
    if (j0 >= j1) continue;
    const Point2& p = start[i].position;
    // Start at the block's lane end nearest to the UAV.
    const LaneRun& lo = lanes[j0].front();
    const LaneRun& lo_r = lanes[j0].back();
    const LaneRun& hi = lanes[j1 - 1].front();
    const LaneRun& hi_r = lanes[j1 - 1].back();
    const double d[4] = {(lo.a - p).norm(), (lo_r.b - p).norm(), (hi.a - p).norm(), (hi_r.b - p).norm()};
    const int best = static_cast<int>(std::min_element(d, d + 4) - d);
    const bool upward = best < 2;
    bool rightward = best % 2 == 0;
    for (int s = 0; s < j1 - j0; ++s) {
      const int j = upward ? j0 + s : j1 - 1 - s;
      auto runs = lanes[j];
      if (!rightward) {
        std::reverse(runs.begin(), runs.end());
        for (auto& r : runs) std::swap(r.a, r.b);
      }
      plans_[i].insert(plans_[i].end(), runs.begin(), runs.end());
      rightward = !rightward;
    }
  }
  for (int i = 0; i < uavs; ++i) refill(i, start[i].position);
}

void SweepMover::refill(int i, const Point2& from) {
  std::vector<LaneRun> plan = plans_[i];
  if (plan.empty()) return;
  if (pass_[i] % 2 == 1) {
    std::reverse(plan.begin(), plan.end());
    for (auto& r : plan) std::swap(r.a, r.b);
  }
  ++pass_[i];
  Point2 prev = from;
  for (const LaneRun& r : plan) {
    if (auto path = planner_.path(prev, r.a)) {
      for (const Point2& w : *path) follow_[i].waypoints.push_back(w);
    } else {
      follow_[i].waypoints.push_back(r.a);
    }
    follow_[i].waypoints.push_back(r.b);
    prev = r.b;
  }
}

std::vector<Pose2> SweepMover::step(const std::vector<Pose2>& poses) {
  std::vector<Pose2> next(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    if (follow_[i].done()) refill(static_cast<int>(i), poses[i].position);
    next[i] = follow_[i].step(poses[i], lim_, free_);
  }
  return next;
}

// ---- random ----

RandomMover::RandomMover(const FreeSpace& free, const PathPlanner& planner, const Limits& lim,
                         double margin, double separation, std::mt19937_64& rng, int uavs)
    : free_(free), planner_(planner), lim_(lim), margin_(margin), separation_(separation), rng_(rng),
      goal_(uavs, Point2(std::nan(""), std::nan(""))), follow_(uavs), departure_(static_cast<std::size_t>(uavs)) {}

void RandomMover::pick(int i, const Point2& from) {
  std::optional<Departure>& start = departure_[static_cast<std::size_t>(i)];
  if (!start || start->from() != from) start.emplace(planner_, from);
  for (int tries = 0; tries < 64; ++tries) {
    const auto q = random_free_point(free_, rng_, margin_);
    if (!q) break;
    bool conflict = false;
    for (size_t j = 0; j < goal_.size(); ++j)
      if (static_cast<int>(j) != i && !std::isnan(goal_[j].x()) && (goal_[j] - *q).norm() < separation_)
        conflict = true;
    if (conflict) continue;
    const auto path = start->path_to(*q);
    if (!path) continue;
    goal_[i] = *q;
    follow_[i].waypoints.assign(path->begin(), path->end());
    return;
  }
}

std::vector<Pose2> RandomMover::step(const std::vector<Pose2>& poses) {
  std::vector<Pose2> next(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    if (follow_[i].done()) pick(static_cast<int>(i), poses[i].position);
    next[i] = follow_[i].step(poses[i], lim_, free_);
    if (next[i].position == poses[i].position && follow_[i].done()) goal_[i] = Point2(std::nan(""), std::nan(""));
  }
  return next;
}

}  // namespace searchsim
