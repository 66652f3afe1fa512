// One way to spread independent work over threads inside the compiler: rows of a table, candidate
// maps of an edge collapse. Internal header.
#pragma once

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace diffeomap::mapcompiler {

/// Runs fn(i) for every i in [0, n) on up to `threads` threads (the calling thread is one of
/// them), handing out indices in order; after each, the calling thread alone calls
/// on_done(done_count) for the items it finished. fn must be safe to call concurrently for
/// distinct i.
template <class Fn, class Done>
void parallel_for(int n, int threads, Fn&& fn, Done&& on_done) {
  std::atomic<int> next{0}, done{0};
  auto worker = [&](bool caller) {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= n) break;
      fn(i);
      const int d = done.fetch_add(1) + 1;
      if (caller) on_done(d);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(std::max(1, threads), n); ++t) pool.emplace_back(worker, false);
  worker(true);
  for (auto& t : pool) t.join();
}

/// parallel_for without progress.
template <class Fn>
void parallel_for(int n, int threads, Fn&& fn) {
  parallel_for(n, threads, std::forward<Fn>(fn), [](int) {});
}

}  // namespace diffeomap::mapcompiler
