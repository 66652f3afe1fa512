#pragma once
/// @file tabulate_check.hpp
/// The validation report of a compiled map: every property of the contract (design notes
/// transformation.md §6), measured on fixed-seed samples, with pass or fail. `mapcompiler check`
/// prints it and exits 1 on a fail.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "diffeomap/formats/dmap.hpp"

namespace diffeomap::mapcompiler {

/// The bounds of contract item 2 (transformation.md §6, revised 2026-12-16), as fractions of
/// diam(Q). Next to an obstacle that ends as a puncture cond(Jφ) grows like 1/dist, and φ⁻¹
/// amplifies the rounding of φ(p) by that factor: the bounds ask for what double precision can give.
namespace contract {
/// 2a: the backward error |φ(φ⁻¹(q)) − q| is bounded by this fraction of diam(Q) …
inline constexpr double kBackwardLimit = 1e-10;
/// … at sampled q of conv(Q) at least this fraction of diam(Q) from every collapse point.
inline constexpr double kBackwardMinDistance = 1e-6;
/// 2b: the forward round trip |φ⁻¹(φ(p)) − p| is bounded by this fraction of diam(Q) …
inline constexpr double kForwardLimit = 1e-9;
/// … where dist(p, ∂F) is at least this fraction of diam(Q);
inline constexpr double kForwardFarDistance = 1e-4;
/// closer to ∂F, by this fraction of dist(p, ∂F), and φ⁻¹(φ(p)) must lie in F.
inline constexpr double kForwardNearFraction = 0.5;
/// 2b's bound on |φ⁻¹(φ(p)) − p| for a point at `dist_to_boundary` = dist(p, ∂F) (unit) in a
/// map of diameter `diam` (unit).
inline constexpr double forward_bound(double dist_to_boundary, double diam) {
  return dist_to_boundary >= kForwardFarDistance * diam ? kForwardLimit * diam
                                                        : kForwardNearFraction * dist_to_boundary;
}
}  // namespace contract

/// One measured property.
struct CheckMetric {
  std::string id;        ///< contract item, e.g. "2.forward" or "3.phi.max"
  std::string name;      ///< human-readable name
  double value = 0.0;    ///< measured value (unit given in `name`)
  double limit = 0.0;    ///< bound the value is compared with (value ≤ limit passes)
  bool pass = true;      ///< value within its limit
  bool informational = false;  ///< reported, never fails the check (contract item 8)
  std::string detail;    ///< worst sample or further numbers, one line
  std::optional<Point2> where;  ///< the worst sample in F, for metrics measured on points of F
};

/// The whole report.
struct CheckReport {
  std::vector<CheckMetric> metrics;  ///< in contract order
  int free_samples = 0;              ///< sampled points of F
  int target_samples = 0;            ///< sampled points of conv(Q) \ K
  /// True when every non-informational metric passes.
  bool passed() const {
    for (const auto& m : metrics)
      if (!m.pass && !m.informational) return false;
    return true;
  }
};

/// Sampling parameters.
struct CheckOptions {
  int samples_per_side = 160;  ///< jittered sample grid over the bounding box (per side)
  int quadrature_n = 500;      ///< midpoint rule for ∫|det Jφ⁻¹| (cells per side)
  std::uint32_t seed = 1;      ///< fixed seed of the jitter
};

/// Measures every property of the contract on a loaded map.
/// @param map the compiled map
/// @param options sample counts
/// @return the report (never throws for a bad map: a bad map fails metrics)
CheckReport check_map(const formats::DmapFile& map, const CheckOptions& options = {});

}  // namespace diffeomap::mapcompiler
