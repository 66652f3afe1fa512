#!/usr/bin/env bash
# Benches every scenario of the frozen robustness sets (samples/searchsim/sets/, issue 14) and
# prints one summary per set and algorithm: success rate, incursions, mean time to find all, mean
# ratio to the lower bound (over the successful runs), and the mean bound.
#
#   samples/searchsim/measure_sets.sh BUILD [SET...]
#
# BUILD is a CMake build folder with searchsim and mapcompiler; SET is a folder name under
# samples/searchsim/sets/ (default: tuning measuring) or a path to a set folder. The maps are
# compiled once into their caches beside the environments (NAME.dmap, not committed).
# Environment: RUNS (default 10), ALGORITHMS (default coverage,sweep,random,oracle), THREADS
# (default 2), OUT (the bench results, default BUILD/sets-results), SET (space-separated scenario
# overrides passed to bench as --set, e.g. SET="coverage.preset=paper coverage.confirm_looks=3"),
# COMPILE_OPTIONS (when set, even empty: every map is compiled afresh with `mapcompiler compile
# ENV -o OUT/SET/NAME.dmap $COMPILE_OPTIONS`, e.g. "--point-profile root --edge-score band", and
# benched with --map, so that the caches beside the environments keep the default maps).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:?usage: measure_sets.sh BUILD [SET...]}
shift
sets=("$@")
[ ${#sets[@]} -gt 0 ] || sets=(tuning measuring)
exe="$build/samples/searchsim/searchsim"
[ -x "$exe" ] || { echo "measure_sets.sh: $exe: not built (cmake --build $build --target searchsim)" >&2; exit 1; }
if [ -z "${DIFFEOMAP_MAPCOMPILER:-}" ] && [ -x "$build/mapcompiler/mapcompiler" ]; then
  export DIFFEOMAP_MAPCOMPILER="$build/mapcompiler/mapcompiler"
fi
runs=${RUNS:-10}
algorithms=${ALGORITHMS:-coverage,sweep,random,oracle}
threads=${THREADS:-2}
out=${OUT:-$build/sets-results}
overrides=()
for o in ${SET:-}; do overrides+=(--set "$o"); done

dirs=()
for s in "${sets[@]}"; do
  if [ -d "$s" ]; then d=$(cd "$s" && pwd); else d="$here/sets/$s"; fi
  [ -f "$d/set.json" ] || { echo "measure_sets.sh: $d: not a scenario set (no set.json)" >&2; exit 1; }
  dirs+=("$d")
  mkdir -p "$out/$(basename "$d")"
  for scenario in "$d"/*-[0-9][0-9][0-9].json; do
    result="$out/$(basename "$d")/$(basename "$scenario")"
    map_args=()
    if [ -n "${COMPILE_OPTIONS+set}" ]; then
      map="$out/$(basename "$d")/$(basename "$scenario" .json).dmap"
      # shellcheck disable=SC2086  # the options are words
      "${DIFFEOMAP_MAPCOMPILER:-mapcompiler}" compile "${scenario%.json}.geojson" -o "$map" -q $COMPILE_OPTIONS >/dev/null
      map_args=(--map "$map")
    fi
    "$exe" bench "$scenario" --runs "$runs" --algorithms "$algorithms" --threads "$threads" ${map_args[@]+"${map_args[@]}"} ${overrides[@]+"${overrides[@]}"} --json --quiet > "$result.tmp"
    mv "$result.tmp" "$result"
    printf '\r%s: %s' "$(basename "$d")" "$(basename "$scenario" .json)" >&2
  done
  printf '\n' >&2
done

python3 - "$out" "$runs" "${dirs[@]}" <<'PY'
import glob, json, math, os, sys
out, runs, dirs = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
print(f"| set | algorithm | scenarios | runs | success | incursions | kinematic violations | mean time to find all (s) | mean ratio to bound | mean bound (s) | held by the safety step per run (UAV s) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for d in dirs:
    name = os.path.basename(d)
    results = [json.load(open(f)) for f in sorted(glob.glob(os.path.join(out, name, "*.json")))]
    algs = list(results[0]["algorithms"].keys()) if results else []
    bounds = [r["bound_s"] for r in results if r.get("bound_s") is not None]
    mean_bound = sum(bounds) / len(bounds) if bounds else float("nan")
    for a in algs:
        n = ok = inc = kin = 0
        held = 0.0
        times, ratios = [], []
        for r in results:
            s = r["algorithms"][a]
            inc += s["incursions"]
            kin += s["kinematic_violations"]
            for run in s["per_run"]:
                n += 1
                held += run.get("held_s", 0.0)
                ft = run["found_time_s"]
                if ft and all(t is not None and t <= r["horizon_s"] + 1e-9 for t in ft):
                    ok += 1
                    times.append(max(ft))
                    if run.get("bound_s"):
                        ratios.append(max(ft) / run["bound_s"])
        mean = lambda v: f"{sum(v) / len(v):.1f}" if v else "N/A"
        ratio = f"{sum(ratios) / len(ratios):.2f}" if ratios else "N/A"
        print(f"| {name} | {a} | {len(results)} | {n} | {100.0 * ok / max(n, 1):.1f} % | {inc} | {kin} | {mean(times)} | {ratio} | {mean_bound:.1f} | {held / max(n, 1):.1f} |")
PY
