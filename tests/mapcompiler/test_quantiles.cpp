// quantiles.hpp: the sorted multiset the composed edge score asks after each candidate map
// (issue 31 item 3) answers as sorting everything again would.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "diffeomap/mapcompiler/quantiles.hpp"

using namespace diffeomap::mapcompiler;

namespace {
/// The answer by definition: the multiset with `removed` replaced by `added`, sorted in full.
UpperQuantiles by_definition(std::vector<double> members, const std::vector<double>& removed,
                             const std::vector<double>& added, double q_tail, double q_at) {
  for (double r : removed) members.erase(std::find(members.begin(), members.end(), r));
  members.insert(members.end(), added.begin(), added.end());
  std::sort(members.begin(), members.end());
  const std::size_t n = members.size(), tail = quantile_rank(n, q_tail);
  UpperQuantiles out;
  out.at = members[quantile_rank(n, q_at)];
  std::vector<double> top(members.begin() + static_cast<std::ptrdiff_t>(tail), members.end());
  std::sort(top.begin(), top.end(), std::greater<>());  // the order SortedValues sums in
  out.tail_mean = std::accumulate(top.begin(), top.end(), 0.0) / static_cast<double>(top.size());
  return out;
}
}  // namespace

TEST_CASE("SortedValues: upper quantiles after replacing members match a full sort", "[quantiles]") {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 400; ++trial) {
    const std::size_t n = 1 + rng() % 600;
    // Few distinct values make ties (and removals of one of several equal members) common.
    const bool coarse = trial % 3 == 0;
    std::uniform_real_distribution<double> u(1.0, 50.0);
    auto draw = [&] {
      const double v = coarse ? std::floor(u(rng) / 10.0) : u(rng);
      return rng() % 97 == 0 ? std::numeric_limits<double>::infinity() : v;
    };
    std::vector<double> members(n);
    for (double& v : members) v = draw();
    std::vector<double> pool = members;
    std::shuffle(pool.begin(), pool.end(), rng);
    const std::size_t k = rng() % (std::min<std::size_t>(n, 40) + 1);
    std::vector<double> removed(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(k)), added(k);
    for (double& v : added) v = draw();
    const double q_tail = trial % 2 ? 0.98 : 0.5, q_at = trial % 5 ? 0.99 : q_tail;

    const SortedValues sorted(members);
    std::vector<double> r = removed, a = added;
    const UpperQuantiles got = sorted.upper_quantiles(r, a, q_tail, q_at);
    const UpperQuantiles want = by_definition(members, removed, added, q_tail, q_at);
    INFO("trial " << trial << ", n " << n << ", k " << k);
    CHECK(got.at == want.at);
    if (std::isinf(want.tail_mean)) {
      CHECK(std::isinf(got.tail_mean));
    } else {
      CHECK(got.tail_mean == Approx(want.tail_mean).epsilon(1e-12));
    }
  }
}

TEST_CASE("SortedValues: replacing members keeps the multiset a full sort would give", "[quantiles]") {
  std::mt19937 rng(32);
  std::uniform_real_distribution<double> u(0.0, 5.0);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> members(1 + rng() % 300);
    for (double& v : members) v = std::floor(u(rng) * (trial % 2 ? 1.0 : 100.0));
    SortedValues sorted(members);
    std::vector<double> pool = members;
    std::shuffle(pool.begin(), pool.end(), rng);
    const std::size_t k = rng() % (members.size() + 1);
    std::vector<double> removed(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(k)), added(k);
    for (double& v : added) v = std::floor(u(rng) * 100.0);
    sorted.replace(removed, added);
    for (double r : removed) members.erase(std::find(members.begin(), members.end(), r));
    members.insert(members.end(), added.begin(), added.end());
    // The replaced multiset answers every quantile as one sorted from scratch.
    std::vector<double> none;
    for (double q : {0.0, 0.5, 0.98, 1.0}) {
      INFO("trial " << trial << ", q " << q);
      CHECK(sorted.upper_quantiles(none, none, q, q).at == SortedValues(members).upper_quantiles(none, none, q, q).at);
    }
    CHECK(sorted.size() == members.size());
  }
}

TEST_CASE("SortedValues: an empty multiset answers zero, an unchanged one its own quantiles", "[quantiles]") {
  std::vector<double> none;
  CHECK(SortedValues().upper_quantiles(none, none, 0.98, 0.99).at == 0.0);
  std::vector<double> v(101);
  std::iota(v.begin(), v.end(), 0.0);  // 0 … 100
  const UpperQuantiles q = SortedValues(v).upper_quantiles(none, none, 0.98, 0.99);
  CHECK(q.at == 99.0);
  CHECK(q.tail_mean == Approx(99.0));  // ranks 98, 99, 100
  CHECK(quantile(v, 0.99) == 99.0);
}
