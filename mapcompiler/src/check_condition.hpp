// Contract item 8 in detail: cond(Jφ) beside the puncture estimate. See tabulate_check.hpp.
#pragma once

#include <algorithm>
#include <vector>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/runtime/elementary.hpp"

namespace diffeomap::mapcompiler {

/// The rank of the q-quantile among n > 0 sorted values: ⌊q·(n − 1)⌋, at most n − 1.
inline std::size_t quantile_rank(std::size_t n, double q) {
  return std::min(n - 1, static_cast<std::size_t>(q * static_cast<double>(n - 1)));
}

/// The q-quantile of v (the element of rank quantile_rank); 0 for an empty v.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = quantile_rank(v.size(), q);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// The condition report of `check`.
/// @param samples uniform samples of F (map unit)
/// @param conds cond(Jφ) at each sample (same order)
ConditionReport condition_report(const formats::DmapFile& map, const runtime::MapChain& chain,
                                 const std::vector<Point2>& samples, const std::vector<double>& conds);

}  // namespace diffeomap::mapcompiler
