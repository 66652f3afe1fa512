// Checkpoints of the whole search state with Boost.Serialization (binary archive inside a small
// checksummed envelope, so that a damaged file is rejected before the archive is parsed).

#include <algorithm>
#include <boost/archive/binary_iarchive.hpp>
#include <boost/archive/binary_oarchive.hpp>
#include <boost/serialization/binary_object.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/swarm.hpp"

namespace diffeomap::runtime {

namespace {
constexpr char kMagic[8] = {'D', 'M', 'C', 'K', 'P', 'T', '0', '1'};
constexpr std::uint32_t kVersion = Swarm::kCheckpointVersion;

using formats::fnv1a64;

/// A string or a vector of trivially copyable elements as (count, raw bytes). On load a count whose
/// bytes exceed `limit` (the payload's size: a crafted count with a valid checksum) is refused
/// before anything is allocated.
template <class Ar, class C>
void seq(Ar& ar, C& v, std::size_t limit) {
  using T = typename C::value_type;
  static_assert(std::is_trivially_copyable_v<T>, "raw sequences only");
  std::uint64_t n = v.size();
  ar& n;
  if constexpr (Ar::is_loading::value) {
    if (n > limit / sizeof(T)) throw Error("checkpoint: implausible sequence length " + std::to_string(n));
    v.resize(static_cast<std::size_t>(n));
  }
  if (n > 0) ar& boost::serialization::make_binary_object(&v[0], static_cast<std::size_t>(n) * sizeof(T));
}
/// A bool as one byte; on load anything but 0 or 1 is refused (loading it into a bool is UB).
template <class Ar>
void flag(Ar& ar, bool& b) {
  std::uint8_t v = b ? 1 : 0;
  ar& v;
  if (v > 1) throw Error("checkpoint: flag value " + std::to_string(v) + " is not 0 or 1");
  b = v == 1;
}
template <class Ar>
void point(Ar& ar, Point2& p) {
  double x = p.x(), y = p.y();
  ar& x& y;
  p = Point2(x, y);
}
/// An enumeration as an int; on load a value past `last` (a crafted or damaged archive whose
/// checksum still matches) is refused rather than cast into an enumerator that does not exist.
template <class Ar, class E>
void enumv(Ar& ar, E& e, E last, E first = E{}) {
  int v = static_cast<int>(e);
  ar& v;
  if (v < static_cast<int>(first) || v > static_cast<int>(last))
    throw Error("checkpoint: enumeration value " + std::to_string(v) + " out of range");
  e = static_cast<E>(v);
}
/// Points as (count, x y ...); on load a count past what `limit` bytes can hold is refused.
template <class Ar>
void points(Ar& ar, std::vector<Point2>& v, std::size_t limit) {
  std::uint64_t n = v.size();
  ar& n;
  if constexpr (Ar::is_loading::value) {
    if (n > limit / 16) throw Error("checkpoint: implausible point count " + std::to_string(n));
    v.resize(static_cast<std::size_t>(n));
  }
  for (Point2& p : v) point(ar, p);
}
/// The run's extras (version 7; 8: a scenario's moving truth): their kind, then what that kind keeps.
template <class Ar>
void run_extras(Ar& ar, RunExtras& e, std::size_t limit) {
  enumv(ar, e.kind, RunExtras::Kind::scenario);
  if (e.kind == RunExtras::Kind::none) return;
  points(ar, e.targets, limit);
  if (e.kind != RunExtras::Kind::scenario) return;
  points(ar, e.means, limit);
  points(ar, e.start_positions, limit);
  seq(ar, e.start_headings_rad, limit);
  seq(ar, e.sensing_state, limit);
  if constexpr (Ar::is_loading::value)
    if (e.start_headings_rad.size() != e.start_positions.size())
      throw Error("checkpoint: the run's start positions and headings differ in count");
  flag(ar, e.moving);
  if (!e.moving) return;
  points(ar, e.target_drifts, limit);
  ar& e.target_diffusion;
  seq(ar, e.motion_state, limit);
  if constexpr (Ar::is_loading::value) {
    if (e.target_drifts.size() != 1 && e.target_drifts.size() != e.targets.size())
      throw Error("checkpoint: the run's target drifts are neither one nor one per target");
    for (const Point2& d : e.target_drifts)
      if (!d.allFinite()) throw Error("checkpoint: a target drift is not finite");
    if (!(e.target_diffusion >= 0.0) || !std::isfinite(e.target_diffusion))
      throw Error("checkpoint: the run's target diffusion is not a finite number >= 0");
  }
}
template <class Ar>
void params(Ar& ar, SwarmParams& p, std::size_t limit) {
  SensorParams& s = p.sensor;
  ar& s.height& s.alpha_rad& s.beta_rad& s.gamma_rad& s.p0& s.false_alarm& s.lambda& s.p_max;
  enumv(ar, s.orientation, FovOrientation::axis);
  enumv(ar, p.probability_map.rule, UpdateRule::fov);
  ar& p.probability_map.confirm_looks& p.probability_map.found_clear_radius& p.probability_map.candidate_tp;
  ControlParams& c = p.control;
  ar& c.gain& c.dt_s& c.v_max& c.max_turn_rad& c.clearance& c.reaim_directions;
  ar& p.cell_size& p.density_side& p.comm_range;
  enumv(ar, p.fusion, FusionRule::observations);
  enumv(ar, p.prior, PriorKind::mass);
  std::uint64_t n = p.target_means.size();
  ar& n;
  if (n > limit / (2 * sizeof(double))) throw Error("checkpoint: implausible target count");
  p.target_means.resize(static_cast<std::size_t>(n));
  for (Point2& m : p.target_means) point(ar, m);
  ar& p.sigma;
  enumv(ar, p.stage_switch, StageSwitch::information);
  ar& p.stage.stop_tolerance& p.stage.stop_steps& p.stage.stagnation_change& p.stage.stagnation_steps;
  enumv(ar, p.goal, GoalMode::footprint);
  ar& p.footprint.look_speed_fraction;
  enumv(ar, p.pick, GoalPick::greedy);
  ar& p.greedy.commit_ratio;
  enumv(ar, p.route, RouteMode::roadmap);
  enumv(ar, p.quadrature, Quadrature::pullback);
  ar& p.roadmap.margin& p.roadmap.release;
  enumv(ar, p.plan, GoalPlan::peaks);
  enumv(ar, p.peaks.reference, PeakReference::exhausted);
  ar& p.peaks.share& p.peaks.separation& p.peaks.max_peaks& p.peaks.replan_s& p.peaks.hysteresis;
  enumv(ar, p.pattern, CoveragePattern::spiral);
  ar& p.spiral.radius_sigma& p.spiral.chunk_length;
  point(ar, p.motion.drift);
  ar& p.motion.diffusion;
  flag(ar, p.prediction.on);
  ar& p.prediction.every_steps;
  ar& p.seed;
}
/// The belief-peak plan; on load every tour entry must name one of its peaks.
template <class Ar>
void peak_plan(Ar& ar, PeakPlan& plan, std::size_t uavs, std::size_t limit) {
  std::uint64_t n = plan.peaks.size();
  ar& n;
  if (n > limit / (2 * sizeof(double))) throw Error("checkpoint: implausible peak count");
  plan.peaks.resize(static_cast<std::size_t>(n));
  for (Point2& p : plan.peaks) {
    point(ar, p);
    if (!p.allFinite()) throw Error("checkpoint: implausible peak");
  }
  plan.tours.resize(uavs);
  for (std::vector<int>& t : plan.tours) {
    seq(ar, t, limit);
    for (int k : t)
      if (k < 0 || static_cast<std::uint64_t>(k) >= n) throw Error("checkpoint: bad peak index");
  }
  ar& plan.planned_step;
}
template <class Ar>
void uav(Ar& ar, UavState& u, std::size_t limit) {
  point(ar, u.position);
  ar& u.heading_rad;
  Point2 v = u.velocity;
  point(ar, v);
  u.velocity = v;
  enumv(ar, u.stage, Stage::T2, Stage::T1);
  ar& u.still_steps;
  point(ar, u.goal);
  flag(ar, u.detour);
  ar& u.goal_node;
  point(ar, u.approach);
  ar& u.cell_mass;
  seq(ar, u.recent_change, limit);
}
}  // namespace

/// Private access for the checkpoint code (declared friend in swarm.hpp / probability_map.hpp).
struct CheckpointAccess {
  template <class Ar>
  static void map_state(Ar& ar, ProbabilityMap& m, std::size_t limit) {
    enumv(ar, m.stage_, Stage::T2, Stage::T1);
    seq(ar, m.tp_, limit);
    seq(ar, m.flags_, limit);
    seq(ar, m.confirm_, limit);
    seq(ar, m.touched_, limit);
  }
  static void save(const Swarm& s, std::ostream& out, const RunExtras& extras);
  /// The belief-peak plan and the pattern's tours of a restored swarm (a swarm without them
  /// takes only their empty values).
  static void restore_goal_state(Swarm& s, PeakPlan plan, std::vector<std::vector<int>> tours) {
    BeliefPeakGoal* planner = s.parts_.peak_plan.get();
    const bool empty_plan = plan.planned_step < 0 && plan.peaks.empty();
    if (!planner && !empty_plan) throw Error("checkpoint: a belief-peak plan for a swarm without one");
    SpiralGoal* pattern = planner ? planner->pattern() : nullptr;
    const bool empty_tours = std::all_of(tours.begin(), tours.end(), [](const auto& t) { return t.empty(); });
    if (!pattern && !empty_tours) throw Error("checkpoint: pattern tours for a swarm without a pattern");
    if (pattern && !pattern->set_tours(std::move(tours))) throw Error("checkpoint: bad pattern chunk index");
    if (planner) planner->set_plan(std::move(plan));
  }
  static Swarm restore(std::shared_ptr<const Transform> map, std::istream& in, RunExtras* extras,
                       const Composer& composer);
  /// The parameters, step, generator and UAV states, checked, as a swarm built on `map`.
  template <class Ar>
  static Swarm restore_swarm(Ar& ar, std::shared_ptr<const Transform> map, std::size_t limit,
                             const Composer& composer);
  /// Every UAV's map and found list.
  template <class Ar>
  static void restore_maps(Ar& ar, Swarm& s, std::size_t limit);
  /// The swarm's declarations.
  template <class Ar>
  static void restore_declarations(Ar& ar, Swarm& s);
};

void CheckpointAccess::save(const Swarm& s, std::ostream& out, const RunExtras& extras) {
  std::ostringstream payload;
  {
    boost::archive::binary_oarchive ar(payload, boost::archive::no_header);
    constexpr std::size_t kAny = std::numeric_limits<std::size_t>::max();
    std::string fp = s.transform_->fingerprint();
    seq(ar, fp, kAny);
    SwarmParams p = s.params_;
    params(ar, p, kAny);
    int step = s.step_;
    ar& step;
    std::ostringstream rng;
    rng << s.rng_;
    std::string rs = rng.str();
    seq(ar, rs, kAny);
    std::size_t n = s.uavs_.size();
    ar& n;
    for (UavState u : s.uavs_) uav(ar, u, kAny);
    for (const ProbabilityMap& m : s.probability_maps_) map_state(ar, const_cast<ProbabilityMap&>(m), kAny);
    for (std::vector<std::int32_t> f : s.found_) seq(ar, f, kAny);
    std::size_t nd = s.declarations_.size();
    ar& nd;
    for (Declaration d : s.declarations_) {
      ar& d.step& d.uav& d.cell;
      point(ar, d.position);
    }
    PeakPlan plan = s.peak_plan();
    peak_plan(ar, plan, s.uavs_.size(), kAny);
    for (std::vector<int> t : s.pattern_tours()) seq(ar, t, kAny);
    RunExtras e = extras;
    run_extras(ar, e, kAny);
  }
  const std::string bytes = payload.str();
  const std::uint64_t size = bytes.size(), sum = fnv1a64(bytes);
  out.write(kMagic, sizeof kMagic);
  out.write(reinterpret_cast<const char*>(&kVersion), sizeof kVersion);
  out.write(reinterpret_cast<const char*>(&size), sizeof size);
  out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

namespace {

/// Most spiral points a restored swarm may build (about 100 MB of points and cells).
constexpr double kMaxPatternPoints = 1e7;

[[noreturn]] void implausible(const std::string& what) { throw Error("checkpoint: implausible " + what); }

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

/// check_restored's sensor and probability-map parameters.
void check_restored_sensing(const SwarmParams& p) {
  const SensorParams& s = p.sensor;
  for (double v : {s.height, s.alpha_rad, s.beta_rad, s.gamma_rad, s.lambda})
    if (!std::isfinite(v)) implausible("sensor parameter");
  // The field of view must be a finite rectangle no larger than the map's unit can index.
  const FovShape fov = FovShape::from(s);
  for (double v : {fov.dx1, fov.dx2, fov.dy})
    if (!(std::isfinite(v) && std::abs(v) <= 1e6)) implausible("sensor geometry");
  for (double v : {s.p0, s.false_alarm, s.p_max})
    if (!(v >= 0.0 && v <= 1.0)) implausible("sensor probability");
  const MapParams& m = p.probability_map;
  if (!(m.confirm_looks >= 0 && m.confirm_looks <= 250)) implausible("confirmation look count");
  if (!(m.found_clear_radius >= 0.0 && m.found_clear_radius < 1e6)) implausible("clear radius");
  if (!(m.candidate_tp >= 0.0 && m.candidate_tp <= 1.0)) implausible("candidate_tp");
}

/// check_restored's control parameters.
void check_restored_control(const ControlParams& c) {
  if (!finite_positive(c.gain) || !finite_positive(c.dt_s) || !finite_positive(c.v_max))
    implausible("control gain, time step or speed");
  if (!(std::isfinite(c.max_turn_rad) && c.max_turn_rad >= 0.0)) implausible("turn limit");
  if (!(c.clearance >= 0.0 && c.clearance < 1e6)) implausible("clearance");
  if (!(c.reaim_directions >= 0 && c.reaim_directions <= 10000)) implausible("re-aim direction count");
}

/// check_restored's grids: the probability grid bounded by the payload, the density grid by it.
void check_restored_grids(const SwarmParams& p, std::size_t uav_count, const Transform& map, std::size_t payload) {
  if (!finite_positive(p.cell_size) || !finite_positive(p.sigma)) implausible("cell size or sigma");
  const Vector2 e = map.free_space().box().extent();
  // Every UAV's map stores TP (8 bytes), flags and a confirmation counter (1 byte each) per cell,
  // so the payload bounds the grid before any of it is allocated.
  if (!((e.x() / p.cell_size + 1.0) * (e.y() / p.cell_size + 1.0) <= 1e8)) implausible("grid size");
  const double cells = CellGrid::with_cell_size(map.free_space().box(), p.cell_size).cells();
  if (!(cells * 10.0 * static_cast<double>(uav_count) <= static_cast<double>(payload)))
    implausible("grid size for the payload");
  // The density grid is not stored: bound it by the probability grid (which the payload bounds),
  // with room for any density grid up to 4096² and for one 8× finer per side than the cells.
  if (p.density_side > 0 &&
      !(static_cast<double>(p.density_side) * p.density_side <= std::max(64.0 * cells, 4096.0 * 4096.0)))
    implausible("density side");
  if (!(p.comm_range >= 0.0)) implausible("communication range");
  if (p.target_means.size() > 1000000) implausible("target count");
  for (const Point2& m : p.target_means)
    if (!m.allFinite()) implausible("target mean");
}

/// check_restored's options of the swarm's parts (stage switch, goal sources, routing).
void check_restored_parts(const SwarmParams& p) {
  if (!(p.stage.stop_tolerance >= 0.0) || p.stage.stop_steps < 0 || !(p.stage.stagnation_change >= 0.0) ||
      p.stage.stagnation_steps < 0 || p.stage.stagnation_steps > 1000000)
    implausible("stage switch parameter");
  if (!(std::isfinite(p.footprint.look_speed_fraction) && p.footprint.look_speed_fraction >= 0.0))
    implausible("look speed fraction");
  if (!std::isfinite(p.greedy.commit_ratio)) implausible("commit ratio");
  if (p.route == RouteMode::roadmap && !(p.roadmap.margin > p.control.clearance && p.roadmap.margin < 1e6))
    implausible("roadmap margin");
  if (!(p.roadmap.release >= 0.0)) implausible("roadmap release distance");
  if (!(p.peaks.share > 0.0 && p.peaks.share <= 1.0) || !(p.peaks.separation >= 0.0 && p.peaks.separation < 1e6) ||
      p.peaks.max_peaks < 0 || p.peaks.max_peaks > 1000000 || !finite_positive(p.peaks.replan_s) ||
      !(p.peaks.hysteresis >= 0.0 && p.peaks.hysteresis < 1.0))
    implausible("belief-peak plan parameter");
  if (!(p.spiral.radius_sigma > 0.0 && p.spiral.radius_sigma < 1e3) ||
      !(p.spiral.chunk_length > 0.0 && p.spiral.chunk_length < 1e6))
    implausible("coverage pattern parameter");
  if (p.plan == GoalPlan::peaks && p.pattern == CoveragePattern::spiral) {
    // The spirals' points: area / (lane × spacing) per mean, with the swarm's lane and spacing.
    const double radius = p.spiral.radius_sigma * p.sigma, lane = 2.0 * FovShape::from(p.sensor).dy;
    const double points = static_cast<double>(p.target_means.size()) * kPi * radius * radius /
                          (lane * Swarm::kPatternSpacingCells * p.cell_size);
    if (!(lane > 0.0) || !(points < kMaxPatternPoints)) implausible("coverage pattern size");
  }
}

/// Refuses, with diffeomap::Error, a restored state that the Swarm constructor or a later step
/// would only assert on: the archive's checksum guards against damage, not against a crafted file.
void check_restored(const SwarmParams& p, const std::vector<UavState>& uavs, const Transform& map,
                    std::size_t payload) {
  check_restored_sensing(p);
  check_restored_control(p.control);
  check_restored_grids(p, uavs.size(), map, payload);
  check_restored_parts(p);
  for (const UavState& u : uavs) {
    if (!u.position.allFinite() || !map.free_space().contains(u.position)) implausible("UAV position");
    if (u.still_steps < 0 || u.still_steps > 1000000000) implausible("UAV step counter");
    if (!std::isfinite(u.heading_rad) || !u.velocity.allFinite() || !u.goal.allFinite() ||
        !u.approach.allFinite())
      implausible("UAV state");
  }
}

}  // namespace

namespace {
/// The payload of a checkpoint envelope (magic, version, size, checksum), checked before any of
/// it is parsed; never allocates more than the stream holds.
std::string read_envelope(std::istream& in) {
  char magic[8] = {};
  std::uint32_t version = 0;
  std::uint64_t size = 0, sum = 0;
  in.read(magic, sizeof magic);
  if (!in || !std::equal(magic, magic + 8, kMagic))
    throw Error("checkpoint: byte 0: not a diffeomap checkpoint (bad magic)");
  in.read(reinterpret_cast<char*>(&version), sizeof version);
  if (!in || version != kVersion)
    throw Error("checkpoint: byte 8: unsupported version " + std::to_string(version) +
                " (this library reads " + std::to_string(kVersion) + ")");
  in.read(reinterpret_cast<char*>(&size), sizeof size);
  in.read(reinterpret_cast<char*>(&sum), sizeof sum);
  if (!in) throw Error("checkpoint: byte 12: truncated header");
  const auto here = in.tellg();
  in.seekg(0, std::ios::end);
  const auto end = in.tellg();
  in.seekg(here);
  if (here < 0 || end < here || static_cast<std::uint64_t>(end - here) < size)
    throw Error("checkpoint: byte 28: truncated payload (header says " + std::to_string(size) + " bytes)");
  std::string bytes(size, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (!in || fnv1a64(bytes) != sum) throw Error("checkpoint: byte 28: checksum mismatch (damaged file)");
  return bytes;
}
}  // namespace

Swarm CheckpointAccess::restore(std::shared_ptr<const Transform> map, std::istream& in, RunExtras* extras,
                               const Composer& composer) {
  const std::string bytes = read_envelope(in);
  try {
    std::istringstream payload(bytes);
    boost::archive::binary_iarchive ar(payload, boost::archive::no_header);
    const std::size_t limit = bytes.size();
    Swarm s = restore_swarm(ar, std::move(map), limit, composer);
    restore_maps(ar, s, limit);
    restore_declarations(ar, s);
    PeakPlan plan;
    peak_plan(ar, plan, s.uavs_.size(), limit);
    if (plan.planned_step > s.step_) throw Error("checkpoint: implausible plan step");
    std::vector<std::vector<int>> tours(s.uavs_.size());
    for (std::vector<int>& t : tours) seq(ar, t, limit);
    restore_goal_state(s, std::move(plan), std::move(tours));
    RunExtras e;
    run_extras(ar, e, limit);
    if (payload.peek() != std::char_traits<char>::eof()) throw Error("checkpoint: trailing bytes after the run's extras");
    if (extras) *extras = std::move(e);
    return s;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(std::string("checkpoint: damaged archive: ") + e.what());
  }
}

template <class Ar>
Swarm CheckpointAccess::restore_swarm(Ar& ar, std::shared_ptr<const Transform> map, std::size_t limit,
                                      const Composer& composer) {
  std::string fp;
  seq(ar, fp, limit);
  if (fp != map->fingerprint())
    throw Error("checkpoint: saved on map '" + fp + "', not on '" + map->fingerprint() + "'");
  SwarmParams p;
  params(ar, p, limit);
  int step = 0;
  ar& step;
  std::string rs;
  seq(ar, rs, limit);
  std::size_t n = 0;
  ar& n;
  if (n == 0 || n > 1000000 || n > limit / 64)  // a UAV state takes more than 64 bytes
    throw Error("checkpoint: implausible UAV count " + std::to_string(n));
  std::vector<UavState> uavs(n);
  for (UavState& u : uavs) uav(ar, u, limit);
  check_restored(p, uavs, *map, limit);
  if (step < 0 || step > 1000000000) throw Error("checkpoint: implausible step count");
  // Construct with T1 stages, then overwrite every piece of state.
  std::vector<UavState> init = uavs;
  for (UavState& u : init) u.stage = Stage::T1;
  Swarm s(map, p, init, composer);
  s.uavs_ = uavs;
  s.step_ = step;
  std::istringstream rng(rs);
  rng >> s.rng_;
  return s;
}

template <class Ar>
void CheckpointAccess::restore_maps(Ar& ar, Swarm& s, std::size_t limit) {
  const std::size_t cells = static_cast<std::size_t>(s.grid_->grid.cells());
  const auto check_cells = [cells](const std::vector<std::int32_t>& list) {
    for (std::int32_t c : list)
      if (c < 0 || static_cast<std::size_t>(c) >= cells) throw Error("checkpoint: bad cell index");
  };
  for (ProbabilityMap& m : s.probability_maps_) {
    map_state(ar, m, limit);
    if (m.tp_.size() != cells || m.flags_.size() != cells || m.confirm_.size() != cells)
      throw Error("checkpoint: map size does not match the grid");
    check_cells(m.touched_);
    m.set_stage(m.stage_);  // recompute γ from TP, flags and stage
  }
  s.found_.assign(s.uavs_.size(), {});
  for (std::vector<std::int32_t>& f : s.found_) seq(ar, f, limit);
  for (const auto& f : s.found_) check_cells(f);
}

template <class Ar>
void CheckpointAccess::restore_declarations(Ar& ar, Swarm& s) {
  const std::size_t cells = static_cast<std::size_t>(s.grid_->grid.cells());
  std::size_t nd = 0;
  ar& nd;
  if (nd > cells) throw Error("checkpoint: implausible declaration count");
  s.declarations_.resize(nd);
  for (Declaration& d : s.declarations_) {
    ar& d.step& d.uav& d.cell;
    point(ar, d.position);
    if (d.cell < 0 || static_cast<std::size_t>(d.cell) >= cells) throw Error("checkpoint: bad cell index");
    s.declared_[d.cell] = 1;
  }
}

void Swarm::save(std::ostream& out, const RunExtras& extras) const { CheckpointAccess::save(*this, out, extras); }

std::uint64_t Swarm::checkpoint_checksum(const std::string& payload) { return fnv1a64(payload); }

Swarm Swarm::restore(std::shared_ptr<const Transform> map, std::istream& in, RunExtras* extras,
                     const Composer& composer) {
  return CheckpointAccess::restore(std::move(map), in, extras, composer);
}

void Swarm::save_file(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path + ": cannot write checkpoint");
    save(out);
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw Error(path + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot rename checkpoint into place: " + ec.message());
  }
}

Swarm Swarm::restore_file(std::shared_ptr<const Transform> map, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open checkpoint");
  try {
    return restore(std::move(map), in);
  } catch (const Error& e) {
    std::string m = e.what();
    if (m.rfind("checkpoint:", 0) == 0) m = path + m.substr(10);
    throw Error(m);
  }
}

}  // namespace diffeomap::runtime
