// The explanation of a run (see explain.hpp).
#include "explain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "diffeomap/text.hpp"

namespace searchsim {

using diffeomap::printf_string;
using nlohmann::json;

namespace {

/// True while target k was not declared before the step at t_s (a target declared at this very
/// step was still undeclared when this step sensed it).
bool undeclared_at(double found_time_s, double t_s) { return std::isnan(found_time_s) || found_time_s >= t_s - 1e-9; }

bool sees_cell(const Reading& r, int cell) {
  return std::any_of(r.cells.begin(), r.cells.end(), [&](const diffeomap::runtime::FovCell& c) { return c.cell == cell; });
}

}  // namespace

ExplainRecorder::ExplainRecorder(double far_reach, double dt_s, int uavs, std::vector<Point2> targets,
                                 std::vector<int> target_cells, diffeomap::runtime::CellGrid grid)
    : grid_(grid), dt_s_(dt_s), targets_(std::move(targets)), target_cells_(std::move(target_cells)), last_goal_(uavs),
      last_detour_(uavs, false) {
  e_.near_distance = far_reach;
  e_.goal_switch_distance = kGoalSwitchReaches * far_reach;
  e_.uavs.resize(uavs);
  e_.targets.resize(targets_.size());
}

void ExplainRecorder::record(double t_s, const std::vector<Pose2>& poses, const std::vector<Reading>& readings,
                             const std::vector<UavStepNote>& notes, const std::vector<double>& found_time_s) {
  for (size_t k = 0; k < targets_.size(); ++k)
    if (!std::isnan(found_time_s[k])) e_.targets[k].declared_s = found_time_s[k];
  for (size_t i = 0; i < poses.size(); ++i) {
    UavExplanation& u = e_.uavs[i];
    bool near = false, in_view = false;
    for (size_t k = 0; k < targets_.size(); ++k) {
      if (!undeclared_at(found_time_s[k], t_s)) continue;
      const double d = (poses[i].position - targets_[k]).norm();
      TargetExplanation& te = e_.targets[k];
      if (te.closest_undeclared < 0 || d < te.closest_undeclared) te.closest_undeclared = d;
      const bool sees = i < readings.size() && target_cells_[k] >= 0 && sees_cell(readings[i], target_cells_[k]);
      if (sees) ++te.looks_undeclared;
      if (d <= e_.near_distance) {
        near = true;
        in_view = in_view || sees;
      }
    }
    if (near) u.near_undeclared_s += dt_s_;
    if (near && in_view) u.near_in_view_s += dt_s_;
    if (i >= notes.size()) continue;
    const UavStepNote& n = notes[i];
    if (n.goal) {
      e_.goals_reported = true;
      record_goal(u, *n.goal, i < readings.size() ? &readings[i] : nullptr, t_s, found_time_s);
      if (last_goal_[i] && (*n.goal - *last_goal_[i]).norm() > e_.goal_switch_distance) ++u.goal_switches;
      last_goal_[i] = n.goal;
    }
    if (n.held) ++u.held_steps;
    if (n.shortened) ++u.shortened_steps;
    if (n.detour) ++u.detour_steps;
    if (n.detour && !last_detour_[i]) ++u.detours;
    last_detour_[i] = n.detour;
  }
}

void ExplainRecorder::record_goal(UavExplanation& u, const Point2& goal, const Reading* reading, double t_s,
                                  const std::vector<double>& found_time_s) const {
  double nearest = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < targets_.size(); ++k)
    if (undeclared_at(found_time_s[k], t_s)) nearest = std::min(nearest, (goal - targets_[k]).norm());
  if (!std::isfinite(nearest)) return;
  ++u.goal_steps;
  if (u.goal_steps == 1) u.mean_goal_to_target = 0.0;
  u.mean_goal_to_target += (nearest - u.mean_goal_to_target) / u.goal_steps;
  const std::optional<int> cell = grid_.cell_of(goal);
  if (reading && cell && sees_cell(*reading, *cell)) u.goal_in_view_s += dt_s_;
}

json explanation_json(const Explanation& e) {
  json uavs = json::array(), targets = json::array();
  for (const UavExplanation& u : e.uavs)
    uavs.push_back({{"goal_switches", u.goal_switches},
                    {"held_steps", u.held_steps},
                    {"shortened_steps", u.shortened_steps},
                    {"detour_steps", u.detour_steps},
                    {"detours", u.detours},
                    {"near_undeclared_s", u.near_undeclared_s},
                    {"near_in_view_s", u.near_in_view_s},
                    {"goal_steps", u.goal_steps},
                    {"mean_goal_to_target", u.mean_goal_to_target < 0 ? json(nullptr) : json(u.mean_goal_to_target)},
                    {"goal_in_view_s", u.goal_in_view_s}});
  for (const TargetExplanation& t : e.targets)
    targets.push_back({{"declared_s", t.declared_s ? json(*t.declared_s) : json(nullptr)},
                       {"closest_undeclared", t.closest_undeclared < 0 ? json(nullptr) : json(t.closest_undeclared)},
                       {"looks_undeclared", t.looks_undeclared}});
  return {{"near_distance", e.near_distance},
          {"goal_switch_distance", e.goal_switch_distance},
          {"goals_reported", e.goals_reported},
          {"uavs", uavs},
          {"targets", targets}};
}

std::string explanation_table(const Explanation& e) {
  std::string s = printf_string("near = within %.3g of an undeclared target (the field of view's far reach); "
                                "goal switch = goal jump > %.3g\n",
                                e.near_distance, e.goal_switch_distance);
  s += "uav  goal switches  held steps  shortened  detours  detour steps  near undeclared (s)  of it in view (s)"
       "  goal to target  goal in view (s)\n";
  for (size_t i = 0; i < e.uavs.size(); ++i) {
    const UavExplanation& u = e.uavs[i];
    const std::string to_target = u.mean_goal_to_target < 0 ? "-" : printf_string("%.3f", u.mean_goal_to_target);
    s += printf_string("%3zu  %13s  %10d  %9d  %7d  %12d  %19.0f  %17.0f  %14s  %16s\n", i,
                       e.goals_reported ? std::to_string(u.goal_switches).c_str() : "-", u.held_steps,
                       u.shortened_steps, u.detours, u.detour_steps, u.near_undeclared_s, u.near_in_view_s,
                       to_target.c_str(), e.goals_reported ? printf_string("%.0f", u.goal_in_view_s).c_str() : "-");
  }
  s += "target  declared (s)  closest approach while undeclared  looks while undeclared\n";
  for (size_t k = 0; k < e.targets.size(); ++k) {
    const TargetExplanation& t = e.targets[k];
    s += printf_string("%6zu  %12s  %33s  %22d\n", k, t.declared_s ? printf_string("%.0f", *t.declared_s).c_str() : "never",
                       t.closest_undeclared < 0 ? "-" : printf_string("%.3f", t.closest_undeclared).c_str(),
                       t.looks_undeclared);
  }
  return s;
}

}  // namespace searchsim
