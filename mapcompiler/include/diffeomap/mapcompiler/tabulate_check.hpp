#pragma once
/// @file tabulate_check.hpp
/// The validation report of a compiled map: every property of the contract (design notes
/// transformation.md §6), measured on fixed-seed samples, with pass or fail. `mapcompiler check`
/// prints it and exits 1 on a fail.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "diffeomap/contract.hpp"
#include "diffeomap/formats/dmap.hpp"

namespace diffeomap::mapcompiler {

/// One measured property.
struct CheckMetric {
  std::string id;        ///< contract item, e.g. "2.forward" or "3.phi.max"
  std::string name;      ///< human-readable name
  double value = 0.0;    ///< measured value (unit given in `name`)
  double limit = 0.0;    ///< bound the value is compared with (value ≤ limit passes)
  bool pass = true;      ///< value within its limit
  bool informational = false;  ///< reported, never fails the check (contract item 8)
  std::string detail;    ///< worst sample or further numbers, one line
  /// A point of F to blame the failure on: the worst sample, for metrics measured on points of F;
  /// for items 1, 2.backward, 3.inv and 6.cover, the first bad sample or the worst sample's
  /// preimage (6.cover: the first finite preimage of an uncovered sample).
  std::optional<Point2> where;
  /// Items 1, 2, 3, 4.det and 6.cover: every failing sample of F (or preimage; item 3: every
  /// sample over the p99 limit), the first kMaxFailingPoints, for a caller that repairs every
  /// place at once.
  std::vector<Point2> failing;
};

/// CheckMetric::failing keeps at most this many points.
inline constexpr std::size_t kMaxFailingPoints = 256;

/// p50, p99 and max of a distribution (dimensionless here).
struct Quantiles {
  double p50 = 0.0;  ///< median
  double p99 = 0.0;  ///< 99th percentile
  double p999 = 0.0; ///< 99.9th percentile: the thin layers next to the pieces that a p99 misses
  double max = 0.0;  ///< largest value
  int samples = 0;   ///< how many values
};

/// cond(Jφ) beside the puncture estimate of transformation.md §6 item 8: a map that turns an
/// obstacle of perimeter L into a point has cond ≳ L / (4π·d) at distance d from it. Per sample
/// p of F the estimate is max(1, max over interior obstacles i of L_i / (4π·d_i(p))); bays are
/// left out, since they collapse onto hull edges, not to points.
struct ConditionReport {
  /// The samples whose estimate one obstacle sets (the arg max above).
  struct Obstacle {
    int obstacle = -1;      ///< index into DmapFile::obstacles
    double perimeter = 0.0; ///< L, map unit
    Quantiles measured;     ///< cond(Jφ) at those samples
    Quantiles estimate;     ///< the estimate at those samples
    double p99_ratio = 0.0; ///< measured.p99 / estimate.p99
  };
  /// One elementary map, by how often it is the most ill-conditioned factor of Jφ at the worst
  /// samples (the top 1 % by cond(Jφ)).
  struct Contributor {
    int step = -1;          ///< index of the elementary map in the chain
    int obstacle = -1;      ///< its obstacle (or -1 for a bay)
    int bay = -1;           ///< its bay (or -1)
    int piece_index = -1;   ///< its piece in the polygon's decomposition
    int worst_samples = 0;  ///< at how many of the worst samples it has the largest own cond
    double max_cond = 0.0;  ///< the largest cond of its own Jacobian there
  };
  Quantiles measured;        ///< cond(Jφ) over the uniform samples of F
  Quantiles estimate;        ///< the estimate at the same samples
  double p99_ratio = 0.0;    ///< measured.p99 / estimate.p99
  std::vector<Obstacle> obstacles;        ///< per obstacle that sets the estimate somewhere
  std::vector<Contributor> contributors;  ///< most frequent first
  int worst_samples = 0;                  ///< the size of the top 1 %
};

/// The whole report.
struct CheckReport {
  std::vector<CheckMetric> metrics;  ///< in contract order
  ConditionReport condition;         ///< contract item 8 in detail
  int free_samples = 0;              ///< sampled points of F
  int target_samples = 0;            ///< sampled points of conv(Q) \ K
  /// True when every non-informational metric passes.
  bool passed() const {
    for (const auto& m : metrics)
      if (!m.pass && !m.informational) return false;
    return true;
  }
};

/// Which of the contract's items a check measures.
enum class CheckScope {
  all,     ///< every item
  exact,   ///< the items of the exact maps (all but 3.* and 6.table): a map without tables will do
  tables,  ///< only the items of the tables (3.* and 6.table)
};

/// Sampling parameters.
struct CheckOptions {
  int samples_per_side = 160;  ///< jittered sample grid over the bounding box (per side)
  int quadrature_n = 500;      ///< midpoint rule for ∫|det Jφ⁻¹| (cells per side)
  std::uint32_t seed = 1;      ///< fixed seed of the jitter
  CheckScope scope = CheckScope::all;  ///< the items measured
  /// Worker threads for the samples' exact images, item 4's Jacobians and item 6's quadrature;
  /// the report does not depend on it (each sample is evaluated alone, the reductions run in
  /// sample order).
  int threads = 1;
  /// For a caller that only needs the failures (compile's retries): when item 1, 2 or 5 fails,
  /// the costly items 4, 6.area and 8 (and 6.table) are not measured; the report holds the rest. The
  /// metrics measured are the same as without it.
  bool skip_costly_after_failure = false;
};

/// Whether contract item `id` ("3.phi.max", "6.table", …) is one of the tables'.
inline bool is_table_item(const std::string& id) { return id.rfind("3.", 0) == 0 || id == "6.table"; }

/// The perimeter of each of the map's obstacles (map unit), in DmapFile::obstacles order.
std::vector<double> obstacle_perimeters(const formats::DmapFile& map);

/// The puncture estimate at p (ConditionReport): max(1, max over the obstacles i of
/// L_i / (4π·d_i(p))), d_i the distance from p to obstacle i's boundary.
/// @param perimeters obstacle_perimeters(map)
/// @param obstacle if not null, receives the arg max (-1 where the estimate is the floor 1)
double puncture_estimate(const formats::DmapFile& map, const std::vector<double>& perimeters,
                         const Point2& p, int* obstacle = nullptr);

/// Measures every property of the contract on a loaded map.
/// @param map the compiled map
/// @param options sample counts, and the items measured (CheckScope::exact needs no tables)
/// @return the report (never throws for a bad map: a bad map fails metrics)
CheckReport check_map(const formats::DmapFile& map, const CheckOptions& options = {});

struct CheckMemoryState;  // mapcompiler/src/check_internal.hpp

/// What a check of the exact maps measured at each of its samples and probes, kept for
/// recheck_map by a caller that checks one map after another of the same environment and
/// partition that differ in a few elementary maps (compile's local rebuilds).
struct CheckMemory {
  CheckMemory() = default;
  CheckMemory(const CheckMemory&) = delete;  ///< a recheck carries the state over: one owner
  CheckMemory& operator=(const CheckMemory&) = delete;
  CheckMemory(CheckMemory&&) = default;
  CheckMemory& operator=(CheckMemory&&) = default;
  std::shared_ptr<CheckMemoryState> state;  ///< null until a check fills it
};

/// check_map, which also keeps in `memory` what it measured (unless options.scope is tables).
CheckReport check_map(const formats::DmapFile& map, const CheckOptions& options, CheckMemory& memory);

/// Items 1, 2, 5, 6.cover and 7 of `map`, measured again only where they may differ from the
/// map `memory` holds: at the samples and probes in or next to the cells of the elementary maps
/// that changed (or whose remembered images lie there), around new collapse points, across new
/// cells, and wherever a remembered measure fails. The rest is taken from memory, which then
/// holds this recheck's measures, for the next. options.scope is not read: these are items of the
/// exact maps.
///
/// A fast answer to "does this try still fail", not the contract's verdict: a sample whose path
/// reaches a changed map from beyond its neighbours keeps its old measure, so a map that passes
/// is checked again with check_map. A failure it reports is measured on this map, but it may be
/// another item, or another first sample, than check_map's first (a failure a recheck carried
/// over unmeasured reads as a pass).
/// @return nullopt (memory untouched) when memory is empty, holds another environment, partition
///         or sample options, or when more than a quarter of the steps changed
std::optional<CheckReport> recheck_map(const formats::DmapFile& map, const CheckOptions& options, CheckMemory& memory);

}  // namespace diffeomap::mapcompiler
