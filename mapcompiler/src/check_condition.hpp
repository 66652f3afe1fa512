// Contract item 8 in detail: cond(Jφ) beside the puncture estimate. See tabulate_check.hpp.
#pragma once

#include <algorithm>
#include <vector>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/quantiles.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/runtime/elementary.hpp"

namespace diffeomap::mapcompiler {

/// The condition report of `check`.
/// @param samples uniform samples of F (map unit)
/// @param conds cond(Jφ) at each sample (same order)
ConditionReport condition_report(const formats::DmapFile& map, const runtime::MapChain& chain,
                                 const std::vector<Point2>& samples, const std::vector<double>& conds);

}  // namespace diffeomap::mapcompiler
