#!/usr/bin/env python3
"""Exits 0 when two searchsim results (bench, merge, diffeomap.bench.run) are the same run for run:
equal JSON once what differs between executions is left out (timings, thread counts, where the
shard came from). Otherwise prints the first difference and exits 1.
   same_results.py EXPECTED.json GOT.json"""
import json
import sys

# Wall times and thread counts of the machine that ran them, and the shard bookkeeping that the
# merged result no longer has.
VARYING = {"cpu_s", "elapsed_s", "threads", "shard", "shards", "total_runs", "cell", "label", "study"}


def comparable(value):
    if isinstance(value, dict):
        return {k: comparable(v) for k, v in value.items() if k not in VARYING}
    if isinstance(value, list):
        return [comparable(v) for v in value]
    return value


def first_difference(a, b, where="$"):
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key not in a or key not in b:
                return f"{where}.{key}: only in {'the second' if key in b else 'the first'}"
            found = first_difference(a[key], b[key], f"{where}.{key}")
            if found:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} items vs {len(b)}"
        for k, (x, y) in enumerate(zip(a, b)):
            found = first_difference(x, y, f"{where}[{k}]")
            if found:
                return found
        return None
    return None if a == b else f"{where}: {a!r} vs {b!r}"


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1]) as f:
        expected = comparable(json.load(f))
    with open(argv[2]) as f:
        got = comparable(json.load(f))
    runs = sum(len(a["per_run"]) for a in expected["algorithms"].values())
    difference = first_difference(expected, got)
    if difference:
        print(f"same_results: {argv[2]} differs from {argv[1]}: {difference}", file=sys.stderr)
        return 1
    print(f"same_results: equal, {runs} runs compared")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
