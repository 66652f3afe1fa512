#!/usr/bin/env bash
# A searchsim bench on Slurm: a job array of shards and a merge job that waits for all of them
# (docs/cluster.md). Submit from a login node with the shared folder OUT:
#   SHARDS=16 OUT=$PWD/results SEARCHSIM=$PWD/build/samples/searchsim/searchsim \
#     bash samples/cluster/bench.sbatch samples/scenario1.json --runs 1000 [bench options...]
# It submits itself as the array (task i runs shard i/SHARDS into OUT/shard-i/NAME_bench.json) and
# then `searchsim merge` with --dependency=afterok on the array, which writes OUT/NAME_bench.json
# and prints the table into OUT/merge.log.
# Compile the map before (searchsim bench ... --runs 1, or pass --map FILE.dmap) so that the
# tasks do not all compile it at once. Extra sbatch options: SBATCH_ARGS (e.g. "-p short").
#SBATCH --job-name=searchsim-bench
#SBATCH --cpus-per-task=1
set -euo pipefail
searchsim=${SEARCHSIM:-searchsim}
if [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
  # One array task: one shard, one thread (the task has one CPU); --out writes atomically, so
  # that the merge never reads half a shard.
  exec "$searchsim" bench "$@" --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" --threads 1 --quiet \
    --out "$OUT/shard-$SLURM_ARRAY_TASK_ID"
fi
: "${SHARDS:?set SHARDS (shards = array tasks)}" "${OUT:?set OUT (a folder every node sees)}"
mkdir -p "$OUT"
export SHARDS OUT SEARCHSIM="$searchsim"
# shellcheck disable=SC2086  # SBATCH_ARGS is a list of options
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array=0-$((SHARDS - 1)) --output="$OUT/shard-%a.log" "$0" "$@")
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --job-name=searchsim-merge --dependency=afterok:"$array" \
  --kill-on-invalid-dep=yes --output="$OUT/merge.log" \
  --wrap "\"$searchsim\" merge \"$OUT\"/shard-*/*_bench.json --out \"$OUT\"")
echo "array job $array ($SHARDS shards), merge job $merge: results in $OUT"
