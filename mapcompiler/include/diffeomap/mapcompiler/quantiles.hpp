#pragma once
/// @file quantiles.hpp
/// Quantiles of dimensionless samples (cond(Jφ), errors / diam): one rank rule for `check` and the
/// transformation's composed score, and a sorted multiset that answers "what would the upper
/// quantiles be if these few values changed" without sorting everything again.

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <functional>
#include <vector>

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

/// The upper end of a distribution: its q_at-quantile and the mean of its values of rank at least
/// that of the q_tail-quantile (the tail the quantile alone cannot see move).
struct UpperQuantiles {
  double at = 0.0;         ///< the value of rank quantile_rank(n, q_at)
  double tail_mean = 0.0;  ///< mean of the values of rank ≥ quantile_rank(n, q_tail)
};

/// A multiset of values (no NaN; ±∞ allowed), sorted once and then asked for its UpperQuantiles as
/// they would be with a few members replaced: O(k log k + tail) a question instead of O(n).
class SortedValues {
 public:
  SortedValues() = default;
  /// @param values the members, in any order
  explicit SortedValues(std::vector<double> values) : desc_(std::move(values)) {
    std::sort(desc_.begin(), desc_.end(), std::greater<>());
  }

  /// How many members.
  std::size_t size() const { return desc_.size(); }

  /// The UpperQuantiles of the multiset with `removed` replaced by `added`.
  /// @param removed members to take out (each a member, counted with multiplicity); reordered and
  ///        cut here
  /// @param added as many values to put in; reordered and cut here
  /// @param q_tail quantile where the tail starts, ≤ q_at
  /// @param q_at quantile asked for
  /// @return {0, 0} for an empty multiset
  UpperQuantiles upper_quantiles(std::vector<double>& removed, std::vector<double>& added, double q_tail,
                                 double q_at) const {
    assert(removed.size() == added.size() && q_tail <= q_at);
    const std::size_t n = desc_.size();
    if (n == 0) return {};
    // Descending, the tail is the first n − rank(q_tail) values and the quantile sits at index
    // n − 1 − rank(q_at) of them; merge the kept members with the added values that far.
    const std::size_t tail = n - quantile_rank(n, q_tail), at = n - 1 - quantile_rank(n, q_at);
    // Only the largest `tail` added values can be taken, and the walk below visits no member past
    // index tail + k: removed values below that member are never met. Both sorts stay small.
    keep_largest(added, tail);
    const double lowest_met = desc_[std::min(n - 1, tail + removed.size())];
    removed.erase(std::remove_if(removed.begin(), removed.end(), [&](double v) { return v < lowest_met; }), removed.end());
    std::sort(removed.begin(), removed.end(), std::greater<>());
    std::size_t i = 0, j = 0, l = 0;
    UpperQuantiles out;
    double sum = 0.0;
    for (std::size_t taken = 0; taken < tail; ++taken) {
      while (i < n && j < removed.size() && desc_[i] == removed[j]) ++i, ++j;
      const bool from_members = l >= added.size() || (i < n && desc_[i] >= added[l]);
      assert(from_members ? i < n : l < added.size());
      const double v = from_members ? desc_[i++] : added[l++];
      if (taken == at) out.at = v;
      sum += v;
    }
    out.tail_mean = sum / static_cast<double>(tail);
    return out;
  }

  /// Replaces `removed` (each a member) by `added` (as many values): O(n + k log k).
  void replace(std::vector<double> removed, std::vector<double> added) {
    assert(removed.size() == added.size());
    if (removed.empty()) return;
    std::sort(removed.begin(), removed.end(), std::greater<>());
    std::sort(added.begin(), added.end(), std::greater<>());
    std::vector<double> kept;
    kept.reserve(desc_.size());
    std::size_t j = 0;
    for (double v : desc_) {
      if (j < removed.size() && v == removed[j]) {
        ++j;
        continue;
      }
      kept.push_back(v);
    }
    assert(j == removed.size());
    desc_.resize(kept.size() + added.size());
    std::merge(kept.begin(), kept.end(), added.begin(), added.end(), desc_.begin(), std::greater<>());
  }

 private:
  /// Leaves the largest min(count, size) values of v, largest first.
  static void keep_largest(std::vector<double>& v, std::size_t count) {
    if (v.size() > count) {
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(count), v.end(), std::greater<>());
      v.resize(count);
    }
    std::sort(v.begin(), v.end(), std::greater<>());
  }

  std::vector<double> desc_;  ///< the members, largest first
};

}  // namespace diffeomap::mapcompiler
