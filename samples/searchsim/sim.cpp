// The run loop (see sim.hpp).
#include "sim.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/text.hpp"
#include "bounds.hpp"
#include "diffeomap/scenario/target_motion.hpp"
#include "oracle.hpp"

namespace searchsim {

namespace rt = diffeomap::runtime;

const char* to_string(AlgorithmKind a) {
  switch (a) {
    case AlgorithmKind::coverage: return "coverage";
    case AlgorithmKind::sweep: return "sweep";
    case AlgorithmKind::random: return "random";
    case AlgorithmKind::oracle: return "oracle";
  }
  return "?";
}

std::optional<AlgorithmKind> parse_algorithm(const std::string& name) {
  if (name == "coverage") return AlgorithmKind::coverage;
  if (name == "sweep") return AlgorithmKind::sweep;
  if (name == "random") return AlgorithmKind::random;
  if (name == "oracle") return AlgorithmKind::oracle;
  return std::nullopt;
}

std::unique_ptr<World> make_world(const Scenario& scenario, std::shared_ptr<const rt::Transform> map,
                                  const std::string& map_path) {
  auto w = std::make_unique<World>();
  w->scenario = scenario;
  const rt::FreeSpace& fs = map->free_space();
  w->free = FreeSpace(fs.region(), fs.obstacles());
  w->map = std::move(map);
  w->map_path = map_path;
  diffeomap::scenario::check_cell_count(scenario, w->free.bbox());  // before anything is allocated
  w->grid = rt::CellGrid::with_cell_size(w->free.bbox(), scenario.cell);
  w->blocked = blocked_cells(w->grid, w->free);
  w->limits.speed = scenario.speed;
  w->limits.max_turn = scenario.max_turn_rad;
  w->limits.dt = scenario.dt_s;
  w->sensor = sensor_params(scenario);
  w->fov = rt::FovShape::from(w->sensor);
  // Baselines keep 1.5 steps from obstacles (enough for a 60° turn-limited corner), and at least
  // the coverage search's safety margin δ (20 m by default in geographic scenarios).
  w->margin = std::max(1.5 * scenario.speed * scenario.dt_s, scenario.coverage.clearance.value_or(0.0));
  w->planner = std::make_unique<PathPlanner>(w->free, w->margin);
  // Sweep lanes: the FoV (|η| ≤ d_y) sees the cells whose centre is within d_y of the lane, so a
  // lane placed symmetrically between k = ⌊2·d_y / cell⌋ + 1 cell rows sees all k rows; lanes k
  // rows apart then leave no row unseen (Table 1: 2·d_y = 164 m, 100 m cells → 2 rows, 200 m).
  const int rows = std::max(1, static_cast<int>(std::floor(2.0 * w->fov.dy / w->grid.dy + 1e-9)) + 1);
  w->lane_width = rows * w->grid.dy;
  return w;
}

const PathPlanner& World::fallback_planner() const {
  std::call_once(fallback_once_, [&] { fallback_ = std::make_unique<PathPlanner>(free, margin * kFallbackMarginShare); });
  return *fallback_;
}

namespace {

/// The run's truth; targets that move get their paths over the horizon (what the oracle and the
/// bound know).
GroundTruth draw_run_truth(const World& world, const RunOptions& opt, RunStreams& streams) {
  const Scenario& s = world.scenario;
  GroundTruth truth = draw_truth(s, world.map->free_space(), streams.truth);
  if (!s.motion) return truth;
  const int steps = static_cast<int>(std::floor((opt.horizon_s >= 0 ? opt.horizon_s : s.horizon_s) / s.dt_s + 1e-9));
  const double positions = (steps + 1.0) * static_cast<double>(truth.targets.size());
  if (positions > kMaxPathPositions)
    throw diffeomap::Error(diffeomap::printf_string("%s: targets.motion: %d steps of %zu targets would record %.3g positions "
                                         "(at most %.3g): shorten the horizon or use fewer targets",
                                         s.name.c_str(), steps, truth.targets.size(), positions, kMaxPathPositions));
  truth.paths = diffeomap::scenario::target_paths(*s.motion, world.map->free_space(), s.dt_s, steps, truth.targets,
                                                  streams.motion);
  return truth;
}

/// The algorithm of a run, on the run's truth and streams.
std::unique_ptr<Algorithm> make_algorithm(const World& world, AlgorithmKind algorithm, const GroundTruth& truth,
                                          RunStreams& streams) {
  switch (algorithm) {
    case AlgorithmKind::coverage: return make_coverage(world, truth, streams);
    case AlgorithmKind::sweep:
      return make_baseline(world, truth,
                           std::make_unique<SweepMover>(world.free, *world.planner, world.limits, world.lane_width,
                                                        world.margin, truth.start));
    case AlgorithmKind::random:
      return make_baseline(world, truth,
                           std::make_unique<RandomMover>(world.free, *world.planner, world.limits, world.margin,
                                                         5.0 * world.fov.dx2, streams.planner,
                                                         static_cast<int>(truth.start.size())));
    case AlgorithmKind::oracle: return make_baseline(world, truth, std::make_unique<OracleMover>(world, truth));
  }
  return nullptr;
}

/// Targets that move: their positions at step k + 1 go to the sensor, the referee and the
/// explanation.
void move_truth(const GroundTruth& truth, int k, Sensor& sensor, Referee& referee, ExplainRecorder* explain) {
  const std::vector<Point2>& now = truth.targets_at(k + 1);
  sensor.move_targets(now);
  referee.move_targets(truth.targets_at(k), now, sensor.target_cells());
  if (explain) explain->move_targets(now, sensor.target_cells());
}

/// One step of the run's trace, and the snapshots due by t (every one left at the last step).
void trace_step(Trace& tr, double t, const std::vector<Pose2>& poses, int found, const std::vector<int>& declared,
                const std::vector<double>& snaps, size_t& next_snapshot, bool last, const Algorithm& algo) {
  tr.t_s.push_back(t);
  tr.poses.push_back(poses);
  tr.found.push_back(found);
  tr.declared.push_back(declared);
  while (next_snapshot < snaps.size() && (snaps[next_snapshot] <= t + 1e-9 || last)) {
    tr.snapshot_t_s.push_back(t);
    tr.snapshots.push_back(algo.snapshot());
    ++next_snapshot;
  }
}

}  // namespace

RunResult run_once(const World& world, AlgorithmKind algorithm, std::uint64_t seed, const RunOptions& opt) {
  const Scenario& s = world.scenario;
  RunStreams streams(seed);
  RunResult res;
  res.algorithm = algorithm;
  res.seed = seed;
  res.truth = draw_run_truth(world, opt, streams);
  Sensor sensor(s, world.grid, world.blocked, res.truth.targets);
  Referee referee(s, world.free, world.grid, sensor.target_cells());

  std::unique_ptr<Algorithm> algo = make_algorithm(world, algorithm, res.truth, streams);

  DIFFEOMAP_ASSERT(opt.frame_every_steps >= 1, "frame_every_steps must be at least 1");
  const double horizon = opt.horizon_s >= 0 ? opt.horizon_s : s.horizon_s;
  const int steps = static_cast<int>(std::floor(horizon / s.dt_s + 1e-9));
  res.horizon_s = horizon;
  if (opt.trace) res.trace.emplace();
  std::optional<ExplainRecorder> explain;
  if (opt.explain)
    explain.emplace(fov_far_reach(world.fov), s.dt_s, static_cast<int>(res.truth.start.size()), res.truth.targets,
                    sensor.target_cells(), world.grid);
  size_t next_snapshot = 0;
  std::vector<double> snaps = opt.snapshot_times;
  std::sort(snaps.begin(), snaps.end());

  std::vector<Pose2> poses = res.truth.start;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * s.dt_s;
    StepOutput out = algo->step(poses, sensor, streams.sensing);
    referee.observe(out.readings);
    referee.declare(out.declared, t);
    for (const UavStepNote& note : out.notes) res.held_uav_steps += note.held ? 1 : 0;
    if (explain) explain->record(t, poses, out.readings, out.notes, referee.metrics().found_time_s);
    res.steps = k;
    const bool all = referee.metrics().time_all_s.has_value();
    const bool last = k == steps || (all && opt.stop_when_all_found);
    if (res.trace) trace_step(*res.trace, t, poses, referee.metrics().found(), out.declared, snaps, next_snapshot, last, *algo);
    if (opt.on_frame && (k % opt.frame_every_steps == 0 || last)) {
      const std::vector<double> probability = algo->snapshot();
      opt.on_frame(FrameState{k, t, poses, probability, referee.metrics(), res.truth,
                              res.trace ? &*res.trace : nullptr});
    }
    if (last) break;
    referee.move(poses, out.next);
    poses = std::move(out.next);
    if (!res.truth.paths.empty()) move_truth(res.truth, k, sensor, referee, explain ? &*explain : nullptr);
  }
  res.metrics = referee.metrics();
  if (explain) res.explanation = explain->result();
  return res;
}

}  // namespace searchsim
