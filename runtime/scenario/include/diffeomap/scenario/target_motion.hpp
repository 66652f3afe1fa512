#pragma once
/// @file target_motion.hpp
/// The true targets' motion of a scenario (`targets.motion`, docs/scenarios.md): every dt each
/// target moves by its drift·dt plus a Brownian step N(0, 2·D·dt) per axis, drawn from the run's
/// motion stream (RunStreams::motion) in target order. A step that would leave F is reflected off
/// the wall it meets (mirrored about the wall's tangent, then about either axis); when no
/// reflection stays in F the target stays where it is, so a target never enters an obstacle nor
/// leaves the region. Lengths in the scenario's unit (metres for geographic scenarios).

#include <random>
#include <vector>

#include "diffeomap/formats/scenario.hpp"
#include "diffeomap/runtime/free_space.hpp"

namespace diffeomap::scenario {

/// Where a target at p (in F) ends a step of displacement d: p + d when the segment stays in F,
/// else its reflection off the wall it meets when both legs and the segment from p stay in F,
/// else the first of d mirrored about either axis or reversed that does, else p.
Point2 reflected_step(const runtime::FreeSpace& free, const Point2& p, const Vector2& d);

/// One step of every target's motion (see the file comment).
/// @param targets the positions, moved in place; @param rng the run's motion stream
void move_targets(const formats::TargetMotion& motion, const runtime::FreeSpace& free, double dt_s,
                  std::vector<Point2>& targets, std::mt19937_64& rng);

/// The targets' positions at every step 0..steps (index 0: `start`), from a copy of the motion
/// stream: what searchsim's oracle and bound know. A ScenarioSearch draws the same steps one at a
/// time (move_targets on the same stream), so its truth passes through the same positions.
std::vector<std::vector<Point2>> target_paths(const formats::TargetMotion& motion, const runtime::FreeSpace& free,
                                              double dt_s, int steps, std::vector<Point2> start,
                                              std::mt19937_64 rng);

}  // namespace diffeomap::scenario
