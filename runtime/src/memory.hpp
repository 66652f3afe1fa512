#pragma once
/// @file memory.hpp
/// Internal: backing large, randomly accessed arrays with transparent huge pages.

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace diffeomap::runtime {

/// Reserves room for n elements in an empty vector and, on Linux, asks the kernel to back the
/// whole 2 MiB pages inside that allocation with transparent huge pages (madvise MADV_HUGEPAGE;
/// effective when THP is `madvise` or `always`). Fewer TLB misses when the swarm's per-UAV maps
/// (N arrays of grid size) are read and written at scattered rows. A hint only: no effect on
/// values, silently nothing when the kernel declines. Call before the first write.
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t end = begin + v.capacity() * sizeof(T);
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t last = end & ~(kHuge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#endif
}

}  // namespace diffeomap::runtime
