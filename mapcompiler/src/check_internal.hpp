// check's internals shared by check.cpp (the full check) and recheck.cpp (recheck_map): the
// samples, item 5's probes and the metrics measured on them. Internal header.
#pragma once

#include <cstdint>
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
  std::vector<char> free, target;
  explicit FailedSamples(const Samples& s) : free(s.free.size(), 0), target(s.target.size(), 0) {}
};

/// One of item 5's probes: a pair of points kContinuityGap·diam apart across a cell edge (or at
/// random), and what was measured there.
struct Probe {
  Point2 at{0.0, 0.0};      ///< midpoint of the pair (unit)
  Vector2 normal{1.0, 0.0}; ///< unit direction from one point to the other
  bool tested = false;      ///< both points lie in F
  double ratio = 0.0;       ///< |φ(a) − φ(b)| / (L·|a − b|)
  double lipschitz = 0.0;   ///< the local Lipschitz bound max σmax(Jφ) at the pair
};

/// Item 5's pair spacing, a fraction of diam(Q).
constexpr double kContinuityGap = 1e-7;

/// diam(Q) of a map: its stats, or its hull's bounding-box diagonal for a map without them.
double map_diameter(const formats::DmapFile& map);

/// Target samples on circles around collapse point k, where φ⁻¹ blows up (appended to s.target,
/// with their collapse point). Draws 4 · 64 numbers from `rng`, whatever it keeps.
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
  std::uint32_t seed = 0;
  int samples_per_side = 0;
  Ring region, hull;
  std::vector<Ring> obstacles, cells;
  std::vector<Point2> collapse_points;
  std::vector<formats::MapStep> steps;
  check_detail::Samples samples;
  std::vector<check_detail::Probe> probes;
};

}  // namespace diffeomap::mapcompiler
