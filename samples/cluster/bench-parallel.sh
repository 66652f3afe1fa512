#!/usr/bin/env bash
# A searchsim bench cut into SHARDS shards run side by side by GNU parallel, then merged
# (docs/cluster.md). The shards are exact: the merged result is the unsharded bench's, run for run.
#   SEARCHSIM=build/samples/searchsim/searchsim \
#     samples/cluster/bench-parallel.sh SHARDS OUT_DIR SCENARIO.json --runs 400 [bench options...]
# Writes OUT_DIR/shard-I/NAME_bench.json (one per shard, written atomically by bench --out) and
# OUT_DIR/NAME_bench.json (merged). JOBS (default: SHARDS) shards run at once; on a shared
# machine, give fewer.
set -euo pipefail
shards=${1:?usage: bench-parallel.sh SHARDS OUT_DIR SCENARIO.json BENCH-OPTIONS...}
out=${2:?usage: bench-parallel.sh SHARDS OUT_DIR SCENARIO.json BENCH-OPTIONS...}
shift 2
searchsim=${SEARCHSIM:-searchsim}
mkdir -p "$out"
# The one-liner: shard i writes shard-i/; --halt stops at the first failure, so that merge never
# sees a half set (merge would refuse it anyway, naming the missing shards); -q keeps arguments
# with spaces whole.
parallel -q --halt now,fail=1 -j "${JOBS:-$shards}" \
  "$searchsim" bench "$@" --shard {}/"$shards" --threads 1 --quiet --out "$out"/shard-{} \
  ::: $(seq 0 $((shards - 1))) > /dev/null &&
  "$searchsim" merge "$out"/shard-*/*_bench.json --out "$out"
