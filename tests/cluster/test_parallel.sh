#!/usr/bin/env bash
# GNU parallel: samples/cluster/bench-parallel.sh with 4 shards gives the unsharded bench, run for
# run. scenario1 on the golden map (no compilation), 8 runs of every algorithm, 150 s horizon.
#   test_parallel.sh SEARCHSIM SOURCE_DIR WORK_DIR
set -euo pipefail
searchsim=$1 source=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
bench=("$source/samples/scenario1.json" --runs 8 --horizon 150 --map "$source/tests/golden/scenario1-v1.dmap")
"$searchsim" bench "${bench[@]}" --threads 1 --quiet --out "$work/whole" > /dev/null
SEARCHSIM=$searchsim JOBS=2 "$source/samples/cluster/bench-parallel.sh" 4 "$work/parallel" "${bench[@]}"
ls "$work"/parallel/shard-{0,1,2,3}/scenario1_bench.json > /dev/null
python3 "$source/tests/cluster/same_results.py" "$work/whole/scenario1_bench.json" "$work/parallel/scenario1_bench.json"
