#!/usr/bin/env bash
# The speed-up table of docs/cluster.md: one bench (scenario1 on the golden map, RUNS runs of
# every algorithm) cut into W shards run by W GNU parallel workers, W = 1, 2, 4, each REPEAT
# times; prints the best wall time, the CPU time (user + sys of all the processes) and the
# speed-up over 1 worker as a Markdown table. On a shared machine the wall times vary with the
# other jobs; the CPU time says how much work was done, whatever the load.
#   SEARCHSIM=build/samples/searchsim/searchsim samples/cluster/speedup.sh [RUNS] [REPEAT]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
runs=${1:-400} repeat=${2:-3}
export SEARCHSIM=${SEARCHSIM:-$root/build/samples/searchsim/searchsim}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "| workers | best wall (s) of $repeat | CPU user+sys (s) | speed-up (wall) | load average before |"
echo "|---|---|---|---|---|"
base=""
for w in 1 2 4; do
  best="" cpu=""
  load=$(cut -d' ' -f1 /proc/loadavg)
  for _ in $(seq 1 "$repeat"); do
    rm -rf "$work/out"
    /usr/bin/time -f "%e %U %S" -o "$work/time" env JOBS=$w "$root/samples/cluster/bench-parallel.sh" "$w" "$work/out" \
      "$root/samples/scenario1.json" --runs "$runs" --map "$root/tests/golden/scenario1-v1.dmap" > /dev/null
    read -r wall user sys < "$work/time"
    if [ -z "$best" ] || awk "BEGIN{exit !($wall < $best)}"; then best=$wall cpu=$(awk "BEGIN{print $user + $sys}"); fi
  done
  [ -z "$base" ] && base=$best
  echo "| $w | $best | $cpu | $(awk "BEGIN{printf \"%.2f\", $base / $best}") | $load |"
done
