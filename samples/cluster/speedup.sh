#!/usr/bin/env bash
# The speed-up table of docs/cluster.md: one bench (scenario1 on the golden map, RUNS runs of
# every algorithm) cut into W shards run by W GNU parallel workers, W = 1, 2, 4, each REPEAT
# times; prints the best wall time, the CPU time (user + sys of all the processes) and the
# speed-up over 1 worker as a Markdown table. On a shared machine the wall times vary with the
# other jobs; the CPU time says how much work was done, whatever the load.
# ENGINE=dask: the same with diffeomap.bench.run on a LocalCluster of W worker processes (the
# wall time is run()'s alone, without the cluster's start; the CPU time includes Dask's own).
#   SEARCHSIM=build/samples/searchsim/searchsim [ENGINE=parallel|dask] samples/cluster/speedup.sh [RUNS] [REPEAT]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
runs=${1:-400} repeat=${2:-3}
engine=${ENGINE:-parallel}
python=${PYTHON:-$(command -v /usr/bin/python3 || command -v python3)}  # Debian's has Dask

# One measurement: "WALL USER SYS" of W workers on the bench.
measure() {
  local w=$1
  rm -rf "$work/out"
  if [ "$engine" = dask ]; then
    PYTHONPATH=${PYTHONPATH:-$root/build/python} /usr/bin/time -f "%U %S" -o "$work/time" "$python" -c '
import sys, time
from distributed import Client, LocalCluster
import diffeomap.bench
w, runs, root, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4]
with LocalCluster(n_workers=w, threads_per_worker=1, dashboard_address=None, silence_logs=40,
                  local_directory=out + "/dask") as cluster, Client(cluster) as client:
    t0 = time.monotonic()
    diffeomap.bench.run(root + "/samples/scenario1.json", runs, ["coverage", "sweep", "random"], client, searchsim=sys.argv[5],
                        map=root + "/tests/golden/scenario1-v1.dmap", workdir=out + "/study")
    print(f"{time.monotonic() - t0:.2f}", file=open(out + "/wall", "w"))
' "$w" "$runs" "$root" "$work/out" "$SEARCHSIM"
    echo "$(cat "$work/out/wall") $(cat "$work/time")"
  else
    /usr/bin/time -f "%e %U %S" -o "$work/time" env JOBS="$w" "$root/samples/cluster/bench-parallel.sh" "$w" \
      "$work/out" "$root/samples/scenario1.json" --runs "$runs" --map "$root/tests/golden/scenario1-v1.dmap" > /dev/null
    cat "$work/time"
  fi
}
export SEARCHSIM=${SEARCHSIM:-$root/build/samples/searchsim/searchsim}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "| $engine workers | best wall (s) of $repeat | CPU user+sys (s) | speed-up (wall) | load average before |"
echo "|---|---|---|---|---|"
base=""
for w in 1 2 4; do
  best="" cpu=""
  load=$(cut -d' ' -f1 /proc/loadavg)
  for _ in $(seq 1 "$repeat"); do
    read -r wall user sys < <(measure "$w")
    if [ -z "$best" ] || awk "BEGIN{exit !($wall < $best)}"; then best=$wall cpu=$(awk "BEGIN{print $user + $sys}"); fi
  done
  [ -z "$base" ] && base=$best
  echo "| $w | $best | $cpu | $(awk "BEGIN{printf \"%.2f\", $base / $best}") | $load |"
done
