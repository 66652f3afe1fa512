"""φ of 10^6 free points from numpy (diffeomap.Map.phi) against the C++ batch call
(bench_runtime's BM_PhiBatchMillion, runtime::Map::phi(Span, Span)) on the same map. Prints both costs
per point and their ratio; the target is a ratio of at most 1.5 (docs/performance.md).

usage: bench_phi.py BENCH_RUNTIME DMAP   (the `bench_python` target passes both)
"""
import json
import os
import subprocess
import sys
import time

import numpy as np

import diffeomap


def free_points(m, n, seed):
    """n uniform random points of F (rejection in bbox(Q)), fixed seed."""
    rng = np.random.default_rng(seed)
    lo, hi = m.box
    out = np.empty((0, 2))
    while len(out) < n:
        p = rng.uniform(lo, hi, size=(2 * n, 2))
        out = np.concatenate([out, p[m.contains(p)]])
    return np.ascontiguousarray(out[:n])


def main():
    bench, dmap = sys.argv[1], sys.argv[2]
    cpp = subprocess.run([bench, "--benchmark_filter=BM_PhiBatchMillion$", "--benchmark_format=json",
                          "--benchmark_repetitions=5", "--benchmark_report_aggregates_only=true"],
                         capture_output=True, text=True, check=True, env=dict(os.environ, DIFFEOMAP_BENCH_MAP=dmap))
    runs = json.loads(cpp.stdout)["benchmarks"]
    median = next(b for b in runs if b.get("aggregate_name") == "median")
    cpp_ns = 1e9 / median["items_per_second"]
    m = diffeomap.Map.load(dmap)
    pts = free_points(m, 1_000_000, seed=1)
    m.phi(pts)  # warm-up
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        m.phi(pts)
        times.append(time.perf_counter() - t0)
    py_ns = np.median(times) / len(pts) * 1e9
    ratio = py_ns / cpp_ns
    print(f"phi of 10^6 free points: Python {py_ns:.1f} ns/point (median of 7), "
          f"C++ batch {cpp_ns:.1f} ns/point (BM_PhiBatchMillion median of 5), ratio {ratio:.2f} (target <= 1.5)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
