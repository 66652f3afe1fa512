// recheck_map: the exact maps' quick items of a map measured again only where its elementary
// maps differ from the map a CheckMemory holds (compile's local rebuilds).
#include <algorithm>
#include <array>
#include <map>
#include <functional>
#include <memory>
#include <unordered_map>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/box_grid.hpp"
#include "check_internal.hpp"
#include "parallel.hpp"

namespace diffeomap::mapcompiler {
namespace check_detail {
namespace {

/// recheck_map's margin around the changed maps' cell boxes, a fraction of diam(Q): ten times
/// item 5's pair spacing, so a probe with either point in a changed cell is measured, and far
/// wider than the evaluation's box tolerance, so a sample on a box's edge is too. The cell boxes
/// of the maps next to a changed one are taken where the margins meet.
constexpr double kRecheckMargin = 10.0 * kContinuityGap;
/// recheck_map declines (nullopt) when more than this share of the steps, both chains together,
/// changed: a whole new stage, which check_map measures as fast.
constexpr double kMaxRecheckedShare = 0.25;

std::vector<Ring> cell_rings(const formats::DmapFile& map) {
  std::vector<Ring> out;
  out.reserve(map.cells.size());
  for (const auto& c : map.cells) out.push_back(c.ring);
  return out;
}

/// Whether `memory` was measured on the environment and partition of `map` with the samples of `o`:
/// then its samples are `map`'s, and only the elementary maps may differ.
bool same_environment(const CheckMemoryState& st, const formats::DmapFile& map, const CheckOptions& o) {
  return st.seed == o.seed && st.samples_per_side == o.samples_per_side && st.region == map.region &&
         st.hull == map.hull && st.obstacles == map.obstacles && st.cells == cell_rings(map);
}

/// Two elementary maps that evaluate alike (their record's bookkeeping aside).
bool same_map(const formats::MapStep& a, const formats::MapStep& b) {
  return a.kind == b.kind && a.centre == b.centre && a.direction == b.direction && a.cell == b.cell &&
         a.piece == b.piece && a.concentration == b.concentration && a.root_core_fraction == b.root_core_fraction;
}

std::size_t step_hash(const formats::MapStep& s) {
  std::size_t h = std::hash<int>()(static_cast<int>(s.kind));
  const auto mix = [&h](double v) { h = h * 1000003u ^ std::hash<double>()(v); };
  mix(s.centre.x());
  mix(s.centre.y());
  mix(s.concentration);
  for (const Point2& p : s.cell) mix(p.x() + 3.0 * p.y());
  for (const Point2& p : s.piece) mix(p.x() + 3.0 * p.y());
  return h;
}

/// Which elementary maps two chains share.
struct StepMatch {
  std::vector<int> new_of_old;  ///< per step before: its equal after, or -1
  std::vector<int> old_of_new;  ///< per step after: its equal before, or -1
  std::size_t changed = 0;      ///< steps without an equal, both sides
};

StepMatch match_steps(const std::vector<formats::MapStep>& before, const std::vector<formats::MapStep>& after) {
  StepMatch out;
  out.new_of_old.assign(before.size(), -1);
  out.old_of_new.assign(after.size(), -1);
  std::unordered_multimap<std::size_t, int> by_hash;
  for (std::size_t i = 0; i < before.size(); ++i) by_hash.emplace(step_hash(before[i]), static_cast<int>(i));
  for (std::size_t j = 0; j < after.size(); ++j) {
    const auto [lo, hi] = by_hash.equal_range(step_hash(after[j]));
    for (auto it = lo; it != hi; ++it) {
      const auto i = static_cast<std::size_t>(it->second);
      if (out.new_of_old[i] >= 0 || !same_map(before[i], after[j])) continue;
      out.new_of_old[i] = static_cast<int>(j);
      out.old_of_new[j] = static_cast<int>(i);
      break;
    }
  }
  out.changed = static_cast<std::size_t>(std::count(out.new_of_old.begin(), out.new_of_old.end(), -1) +
                                         std::count(out.old_of_new.begin(), out.old_of_new.end(), -1));
  return out;
}

/// Boxes, indexed for the point queries of every sample.
class BoxSet {
 public:
  explicit BoxSet(std::vector<Box2> boxes) : boxes_(std::move(boxes)), index_(boxes_) {}
  bool empty() const { return boxes_.empty(); }
  bool contains(const Point2& p) const {
    for (const std::int32_t i : index_.at(p))
      if (boxes_[static_cast<std::size_t>(i)].contains(p)) return true;
    return false;
  }

 private:
  std::vector<Box2> boxes_;
  runtime::BoxGrid index_;
};

/// Where a sample's measure may have changed: the cell boxes of the maps that changed, before and
/// after, and of the maps whose cell boxes meet those (a point such a map moves can enter a
/// changed cell), inflated by kRecheckMargin·diam.
BoxSet changed_region(const std::vector<formats::MapStep>& before, const std::vector<formats::MapStep>& after,
                                 const StepMatch& match, double diam) {
  const double margin = kRecheckMargin * diam;
  std::vector<Box2> changed;
  for (std::size_t i = 0; i < before.size(); ++i)
    if (match.new_of_old[i] < 0) changed.push_back(inflated(bounding_box(before[i].cell), margin));
  for (std::size_t j = 0; j < after.size(); ++j)
    if (match.old_of_new[j] < 0) changed.push_back(inflated(bounding_box(after[j].cell), margin));
  std::vector<Box2> region = changed;
  for (std::size_t j = 0; j < after.size(); ++j) {
    if (match.old_of_new[j] < 0) continue;
    const Box2 b = inflated(bounding_box(after[j].cell), margin);
    if (std::any_of(changed.begin(), changed.end(), [&b](const Box2& c) { return box_distance(b, c) <= 0.0; }))
      region.push_back(b);
  }
  return BoxSet(std::move(region));
}



/// The samples to measure again, by index.
struct Stale {
  std::vector<std::size_t> free, target;
};

/// Advances `rng` past draw_samples' jittered grid.
void skip_grid_draws(int per_side, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const long n = grid_side(per_side);
  for (long k = 0; k < kGridDraws * n * n; ++k) U(rng);
}

/// Advances `rng` past collapse_samples' draws for one point.
void skip_collapse_draws(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < kCollapseDraws; ++k) U(rng);
}

/// The remembered samples carried to a map with other collapse points, in check_map's order: the
/// free samples; the grid's target samples; then, point by point, the samples of a collapse
/// point the map keeps at its index, or, around a point that is new or renumbered, new samples
/// drawn at check_map's place in `rng`'s stream (so the ones check_map would draw, from a stream
/// at the end of the grid's draws), which join `stale`.
Samples carry_samples(const Measured& m, Samples old, const std::vector<Point2>& old_points, std::mt19937& rng,
                      Stale& stale) {
  const std::vector<Point2>& points = m.map.collapse_points;
  Samples s;
  s.free = std::move(old.free);
  s.uniform_free = old.uniform_free;
  s.clearance = std::move(old.clearance);
  s.phi_free = std::move(old.phi_free);
  s.back_free = std::move(old.back_free);
  const auto carry = [&](std::size_t j) {
    s.target.push_back(old.target[j]);
    s.target_collapse.push_back(old.target_collapse[j]);
    s.inv_target.push_back(old.inv_target[j]);
    s.back_target.push_back(old.back_target[j]);
  };
  std::vector<std::vector<std::size_t>> around(old_points.size());  // old target samples by collapse point
  for (std::size_t j = 0; j < old.target.size(); ++j) {
    const int k = old.target_collapse[j];
    if (k < 0) {
      carry(j);
    } else {
      around[static_cast<std::size_t>(k)].push_back(j);
    }
  }
  const Point2 unmeasured(0.0, 0.0);
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (k < old_points.size() && old_points[k] == points[k]) {
      for (const std::size_t j : around[k]) carry(j);
      skip_collapse_draws(rng);
      continue;
    }
    const std::size_t first = s.target.size();
    collapse_samples(m, static_cast<int>(k), rng, s);
    s.inv_target.resize(s.target.size(), unmeasured);
    s.back_target.resize(s.target.size(), unmeasured);
    for (std::size_t j = first; j < s.target.size(); ++j) stale.target.push_back(j);
  }
  return s;
}

/// Adds to `stale` the samples in `region`, or whose remembered image lies there (each once).
void stale_in_region(const Samples& s, const BoxSet& region, Stale& stale) {
  std::vector<char> listed(s.target.size(), 0);
  for (std::size_t j : stale.target) listed[j] = 1;
  if (region.empty()) return;
  for (std::size_t i = 0; i < s.free.size(); ++i)
    if (region.contains(s.free[i]) || region.contains(s.phi_free[i])) stale.free.push_back(i);
  for (std::size_t j = 0; j < s.target.size(); ++j)
    if (!listed[j] && (region.contains(s.target[j]) || region.contains(s.inv_target[j]))) stale.target.push_back(j);
}

/// The exact images of the samples `which`, on `threads` threads.
void measure_samples(const Measured& m, Samples& s, const Stale& which, int threads) {
  parallel_for(static_cast<int>(which.free.size()), threads, [&](int k) {
    const std::size_t i = which.free[static_cast<std::size_t>(k)];
    s.phi_free[i] = m.chain.phi(s.free[i]);
    s.back_free[i] = m.chain.phi_inv(s.phi_free[i]);
  });
  parallel_for(static_cast<int>(which.target.size()), threads, [&](int k) {
    const std::size_t j = which.target[static_cast<std::size_t>(k)];
    s.inv_target[j] = m.chain.phi_inv(s.target[j]);
    s.back_target[j] = m.chain.phi(s.inv_target[j]);
  });
}

/// Item 5's probes of the new chain, drawn as check_map draws them (from `rng`, at the end of the
/// samples' draws): a probe at the place and in the direction of a remembered one, outside
/// `region`, keeps its measure; the others are listed in `stale`.
std::vector<Probe> carry_probes(const Measured& m, const std::vector<Probe>& old, const BoxSet& region,
                                std::mt19937& rng, std::vector<std::size_t>& stale) {
  std::map<std::array<double, 4>, const Probe*> remembered;
  for (const Probe& p : old) remembered.emplace(std::array<double, 4>{p.at.x(), p.at.y(), p.normal.x(), p.normal.y()}, &p);
  std::vector<Probe> probes = draw_probes(m, rng);
  for (std::size_t k = 0; k < probes.size(); ++k) {
    Probe& p = probes[k];
    const auto it = remembered.find({p.at.x(), p.at.y(), p.normal.x(), p.normal.y()});
    if (it == remembered.end() || region.contains(p.at)) {
      stale.push_back(k);
      continue;
    }
    p.tested = it->second->tested;
    p.ratio = it->second->ratio;
    p.lipschitz = it->second->lipschitz;
  }
  return probes;
}

/// Marks what `stale` lists as measured this time.
struct Measuredness {
  std::vector<char> free, target, probes;
  Measuredness(const Samples& s, const std::vector<Probe>& p, const Stale& stale, const std::vector<std::size_t>& probed)
      : free(s.free.size(), 0), target(s.target.size(), 0), probes(p.size(), 0) {
    for (std::size_t i : stale.free) free[i] = 1;
    for (std::size_t j : stale.target) target[j] = 1;
    for (std::size_t k : probed) probes[k] = 1;
  }
};

/// The quick items of a recheck: items 1, 2, 5, 6.cover and 7, in check_map's order.
CheckReport quick_items(const Measured& m, const Samples& s, const std::vector<Probe>& probes, FailedSamples* failed) {
  CheckReport rep;
  rep.free_samples = static_cast<int>(s.free.size());
  rep.target_samples = static_cast<int>(s.target.size());
  round_trip_items(m, s, rep, failed);
  rep.metrics.push_back(continuity(m, probes));
  rep.metrics.push_back(coverage(m, s, failed));
  rep.metrics.push_back(boundary_identity(m));
  return rep;
}

/// The failing samples and probes a recheck took from memory: measured again before they count.
bool stale_failures(const FailedSamples& failed, const std::vector<Probe>& probes, const Measuredness& done,
                    Stale& again, std::vector<std::size_t>& probe_again) {
  for (std::size_t i = 0; i < failed.free.size(); ++i)
    if (failed.free[i] && !done.free[i]) again.free.push_back(i);
  for (std::size_t j = 0; j < failed.target.size(); ++j)
    if (failed.target[j] && !done.target[j]) again.target.push_back(j);
  for (std::size_t k = 0; k < probes.size(); ++k)
    if (probes[k].tested && !(probes[k].ratio <= contract::kContinuityRatio) && !done.probes[k]) probe_again.push_back(k);
  return !again.free.empty() || !again.target.empty() || !probe_again.empty();
}

}  // namespace

void remember(const formats::DmapFile& map, const CheckOptions& o, Samples samples, std::vector<Probe> probes,
              CheckMemory& memory) {
  auto st = std::make_shared<CheckMemoryState>();
  st->seed = o.seed;
  st->samples_per_side = o.samples_per_side;
  st->region = map.region;
  st->hull = map.hull;
  st->obstacles = map.obstacles;
  st->cells = cell_rings(map);
  st->collapse_points = map.collapse_points;
  st->steps = map.steps;
  st->samples = std::move(samples);
  st->probes = std::move(probes);
  memory.state = std::move(st);
}

}  // namespace check_detail

using namespace check_detail;

std::optional<CheckReport> recheck_map(const formats::DmapFile& map, const CheckOptions& o, CheckMemory& memory) {
  if (!memory.state || !same_environment(*memory.state, map, o)) return std::nullopt;
  const StepMatch match = match_steps(memory.state->steps, map.steps);
  if (static_cast<double>(match.changed) >
      kMaxRecheckedShare * static_cast<double>(map.steps.size() + memory.state->steps.size()))
    return std::nullopt;
  // Taken out, so that a memory left by an exception is empty, never half carried over.
  const std::shared_ptr<CheckMemoryState> taken = std::move(memory.state);
  CheckMemoryState& st = *taken;
  const MapEvaluator ev(map);
  const MapDomain domain(map);
  const Measured m{map, ev, ev.chain(), domain, map_diameter(map)};
  const BoxSet region = changed_region(st.steps, map.steps, match, m.diam);
  // The stream check_map draws from, replayed: the same samples and probes.
  std::mt19937 rng(o.seed);
  skip_grid_draws(o.samples_per_side, rng);
  Stale stale;
  Samples s = carry_samples(m, std::move(st.samples), st.collapse_points, rng, stale);
  stale_in_region(s, region, stale);
  std::vector<std::size_t> probed;
  std::vector<Probe> probes = carry_probes(m, st.probes, region, rng, probed);
  measure_samples(m, s, stale, o.threads);
  measure_probes(m, probes, probed, o.threads);
  const Measuredness done(s, probes, stale, probed);
  FailedSamples failed(s);
  CheckReport rep = quick_items(m, s, probes, &failed);
  Stale again;
  std::vector<std::size_t> probe_again;
  if (stale_failures(failed, probes, done, again, probe_again)) {
    measure_samples(m, s, again, o.threads);
    measure_probes(m, probes, probe_again, o.threads);
    rep = quick_items(m, s, probes, nullptr);
  }
  remember(map, o, std::move(s), std::move(probes), memory);
  return rep;
}

}  // namespace diffeomap::mapcompiler
