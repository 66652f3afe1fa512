#include "diffeomap/runtime/fusion.hpp"

#include <algorithm>
#include <limits>

namespace diffeomap::runtime {

void ConsensusFusion::gather(const std::vector<ProbabilityMap>& maps, int i, const std::vector<int>& neighbours) {
  const double inv_n = 1.0 / static_cast<double>(maps.size());
  Pending& p = pending_[static_cast<std::size_t>(i)];
  if (stamp_counter_ == std::numeric_limits<int>::max()) {
    std::fill(stamp_.begin(), stamp_.end(), 0);
    stamp_counter_ = 0;
  }
  const int mark = ++stamp_counter_;
  const double w_self = 1.0 - static_cast<double>(neighbours.size()) * inv_n;
  const ProbabilityMap& own = maps[static_cast<std::size_t>(i)];
  const auto visit = [&](const ProbabilityMap& m) {
    for (std::int32_t c : m.touched()) {
      if (stamp_[c] == mark) continue;
      stamp_[c] = mark;
      double v = w_self * own.tp()[c];
      std::uint8_t f = own.flags()[c];
      for (int j : neighbours) {
        v += inv_n * maps[static_cast<std::size_t>(j)].tp()[c];
        f |= maps[static_cast<std::size_t>(j)].flags()[c];
      }
      f &= static_cast<std::uint8_t>(cell_flags::kObserved | cell_flags::kFound | cell_flags::kCleared);
      if (f & cell_flags::kCleared) v = 0.0;
      p.cell.push_back(c);
      p.tp.push_back(v);
      p.flags.push_back(f);
    }
  };
  visit(own);
  for (int j : neighbours) visit(maps[static_cast<std::size_t>(j)]);
}

void ConsensusFusion::fuse(std::vector<ProbabilityMap>& maps, std::vector<std::vector<std::int32_t>>&,
                           const Exchange& exchange) {
  const std::size_t n = maps.size();
  if (n == 0) return;
  pending_.resize(n);
  stamp_.resize(maps.front().tp().size(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    Pending& p = pending_[i];
    p.cell.clear();
    p.tp.clear();
    p.flags.clear();
    if (!exchange.neighbours[i].empty()) gather(maps, static_cast<int>(i), exchange.neighbours[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Pending& p = pending_[i];
    for (std::size_t k = 0; k < p.cell.size(); ++k) maps[i].assign(p.cell[k], p.tp[k], p.flags[k]);
  }
}

void ObservationFusion::fuse(std::vector<ProbabilityMap>& maps, std::vector<std::vector<std::int32_t>>& found,
                             const Exchange& exchange) {
  // Found lists from the start of the exchange.
  const std::vector<std::vector<std::int32_t>> found_before = found;
  for (std::size_t i = 0; i < maps.size(); ++i) {
    for (int j : exchange.neighbours[i]) {
      const auto& seen = exchange.seen[static_cast<std::size_t>(j)];
      const auto& outcomes = exchange.outcomes[static_cast<std::size_t>(j)];
      maps[i].absorb(Span<const FovCell>(seen.data(), seen.size()),
                     Span<const std::uint8_t>(outcomes.data(), outcomes.size()), exchange.sensor);
      for (std::int32_t c : found_before[static_cast<std::size_t>(j)])
        if (!(maps[i].flags()[c] & cell_flags::kFound)) {
          maps[i].declare(c);
          found[i].push_back(c);
        }
    }
  }
}

}  // namespace diffeomap::runtime
