// check's internals shared by check.cpp (the full check) and recheck.cpp (recheck_map): the
// samples, item 5's probes and the metrics measured on them. Internal header.
#pragma once

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <random>
#include <vector>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/runtime/elementary.hpp"
#include "map_domain.hpp"

namespace diffeomap::mapcompiler::check_detail {

/// What `check` measures on a map: the evaluator, the exact chain, the domain tests and the
/// length scale, all read-only.
struct Measured {
  const formats::DmapFile& map;
  const MapEvaluator& ev;
  const runtime::MapChain& chain;
  const MapDomain& domain;
  double diam;  ///< diam(Q), unit: the scale of every relative error
};

/// The jittered samples of F and of conv(Q) \ K, and the exact images every item needs.
struct Samples {
  std::vector<Point2> free, target;  ///< points of F; points of conv(Q) \ K
  std::size_t uniform_free = 0;      ///< free[0, uniform_free) are uniform (the cond distribution)
  std::vector<int> target_collapse;  ///< per target sample: the collapse point it was drawn around, or -1
  std::vector<double> clearance;     ///< per free sample: dist(p, ∂F) (unit), which no map changes
  std::vector<Point2> phi_free, inv_target;    ///< φ(free), φ⁻¹(target)
  std::vector<Point2> back_free, back_target;  ///< φ⁻¹(φ(free)), φ(φ⁻¹(target))
};

/// Which samples a metric found failing (by index into Samples::free and Samples::target), for
/// recheck_map, which measures a stale failing sample again before it reports it.
struct FailedSamples {
  std::vector<char> free;    ///< per free sample: 1 when a metric found it failing
  std::vector<char> target;  ///< per target sample: 1 when a metric found it failing
  explicit FailedSamples(const Samples& s) : free(s.free.size(), 0), target(s.target.size(), 0) {}
};

/// One of item 5's probes: a pair of points kContinuityGap·diam apart across a cell edge (or at
/// random), and what was measured there.
struct Probe {
  Point2 at{0.0, 0.0};      ///< midpoint of the pair (unit)
  Vector2 normal{1.0, 0.0}; ///< unit direction from one point to the other
  bool tested = false;      ///< both points lie in F
  double ratio = 0.0;       ///< |φ(a) − φ(b)| / ((kContinuitySafety·L + kLipschitzFloor)·|a − b|)
  double lipschitz = 0.0;   ///< the local Lipschitz bound max σmax(Jφ) at the pair
};

/// Item 5's pair spacing, a fraction of diam(Q).
constexpr double kContinuityGap = 1e-7;
/// Added to item 5's local Lipschitz bound (unit/unit): where φ barely moves a pair, rounding
/// alone must not read as a jump.
constexpr double kLipschitzFloor = 1e-3;

/// What check's samples draw, shared with recheck_map's replay of the stream: the jittered grid
/// has grid_side(per_side)² cells of kGridDraws draws each; every collapse point gets
/// kCollapseCirclePoints samples on each circle of kCollapseRadii (fractions of diam(Q)), one draw
/// each, kept or not.
constexpr int kGridDraws = 4;
constexpr double kCollapseRadii[] = {1e-7, 1e-5, 1e-3, 1e-2};
constexpr int kCollapseCirclePoints = 64;
constexpr int kCollapseDraws = static_cast<int>(std::size(kCollapseRadii)) * kCollapseCirclePoints;
inline int grid_side(int per_side) { return std::max(8, per_side); }

/// diam(Q) of a map: its stats, or its hull's bounding-box diagonal for a map without them.
double map_diameter(const formats::DmapFile& map);

/// Target samples on circles around collapse point k, where φ⁻¹ blows up (appended to s.target,
/// with their collapse point). Draws kCollapseDraws numbers from `rng`, whatever it keeps.
void collapse_samples(const Measured& m, int k, std::mt19937& rng, Samples& s);

/// Item 5's probes: across every edge of every elementary map's cell and of the partition's
/// cells, and at random in bbox(Q). Draws from `rng`; measures nothing.
std::vector<Probe> draw_probes(const Measured& m, std::mt19937& rng);
/// Measures the probes `which` (indices into probes) on `threads` threads.
void measure_probes(const Measured& m, std::vector<Probe>& probes, const std::vector<std::size_t>& which, int threads);

/// The exact maps' items 1, 2.backward and 2.forward of the samples, appended in contract order.
/// @param failed if not null, the samples found failing are marked there
void round_trip_items(const Measured& m, const Samples& s, CheckReport& rep, FailedSamples* failed = nullptr);
/// Item 5 from measured probes.
CheckMetric continuity(const Measured& m, const std::vector<Probe>& probes);
/// Item 6.cover. @param failed as for round_trip_items
CheckMetric coverage(const Measured& m, const Samples& s, FailedSamples* failed = nullptr);
/// Item 7: φ is the identity on ∂Q ∩ ∂conv(Q).
CheckMetric boundary_identity(const Measured& m);

/// Keeps in `memory` what the check of `map` with options `o` measured (recheck.cpp).
void remember(const formats::DmapFile& map, const CheckOptions& o, Samples samples, std::vector<Probe> probes,
              CheckMemory& memory);

}  // namespace diffeomap::mapcompiler::check_detail

namespace diffeomap::mapcompiler {

/// The samples and probes a check measured and the map they were measured on: what
/// recheck_map carries to the next map.
struct CheckMemoryState {
  std::uint32_t seed = 0;                ///< CheckOptions::seed of the samples
  int samples_per_side = 0;              ///< CheckOptions::samples_per_side of the samples
  Ring region, hull;                     ///< Q and conv(Q) of the map measured
  std::vector<Ring> obstacles, cells;    ///< its obstacles and partition cells (rings)
  std::vector<Point2> collapse_points;   ///< its K
  std::vector<formats::MapStep> steps;   ///< its elementary maps, in chain order
  check_detail::Samples samples;         ///< the samples with their exact images
  std::vector<check_detail::Probe> probes;  ///< item 5's probes with their measures
};

}  // namespace diffeomap::mapcompiler
