#!/usr/bin/env bash
# A searchsim study on Slurm (docs/cluster.md): one array task per job of the manifest that
# `searchsim study SPEC.json --dir DIR` wrote, then `searchsim merge` once they all succeeded.
#   SEARCHSIM=$PWD/build/samples/searchsim/searchsim bash samples/cluster/study.sbatch DIR/manifest.json
# Tables and DIR/results/study.json appear in DIR/merge.log and DIR/results/. Extra sbatch
# options: SBATCH_ARGS. Large studies: Slurm's MaxArraySize (1001 by default) bounds the jobs.
#SBATCH --job-name=searchsim-study
#SBATCH --cpus-per-task=1
set -euo pipefail
searchsim=${SEARCHSIM:-searchsim}
manifest=${1:?usage: study.sbatch DIR/manifest.json}
if [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
  exec "$searchsim" job "$manifest" "$SLURM_ARRAY_TASK_ID"  # writes its shard atomically
fi
dir=$(cd "$(dirname "$manifest")" && pwd)
manifest=$dir/$(basename "$manifest")
jobs=$(wc -l < "$dir/jobs.txt")
export SEARCHSIM="$searchsim"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array=0-$((jobs - 1)) --output="$dir/shards/job-%a.log" "$0" "$manifest")
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --job-name=searchsim-merge --dependency=afterok:"$array" \
  --kill-on-invalid-dep=yes --output="$dir/merge.log" \
  --wrap "\"$searchsim\" merge \"$manifest\" --out \"$dir/results\"")
echo "array job $array ($jobs jobs), merge job $merge: tables in $dir/merge.log"
