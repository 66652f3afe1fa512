#!/usr/bin/env bash
# Regenerates the numbers and pictures of docs/results.md.
# Usage: bash samples/searchsim/results.sh BUILD_DIR [RUNS]
#   writes out/results/*.json, out/results/tables.md and docs/img/results/*.png
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${1:-$ROOT/build}
RUNS=${2:-50}
SIM=$BUILD/samples/searchsim/searchsim
export DIFFEOMAP_MAPCOMPILER=${DIFFEOMAP_MAPCOMPILER:-$BUILD/mapcompiler/mapcompiler}
OUT=$ROOT/out/results
IMG=$ROOT/docs/img/results
SC=$ROOT/samples/searchsim/scenarios
mkdir -p "$OUT" "$IMG"
rm -f "$IMG"/*.png
: > "$OUT/tables.md"

bench() {  # bench NAME SCENARIO [extra args]
  local name=$1 scenario=$2; shift 2
  echo "== $name" >&2
  "$SIM" bench "$scenario" --runs "$RUNS" --threads 2 --out "$OUT/$name" "$@" --markdown | tee -a "$OUT/tables.md"
  echo >> "$OUT/tables.md"
  cp "$OUT/$name/"*_bench_found.png "$IMG/${name}_found.png"
}

bench scenario1_mean "$ROOT/samples/scenario1.json"
bench scenario1_sampled "$SC/scenario1_sampled.json"
bench scenario2_mean "$ROOT/samples/scenario2.json"
bench scenario2_sampled "$SC/scenario2_sampled.json"
bench scenario1_random20 "$SC/scenario1_random20.json"
bench scenario2_random20 "$SC/scenario2_random20.json"
bench scenario3_mean "$SC/scenario3.json"
bench scenario4_mean "$SC/scenario4.json"
# Baselines beyond the horizon: how long they need to find all six (for the 1/5 comparison).
bench scenario1_long "$ROOT/samples/scenario1.json" --algorithms sweep,random --horizon 3000
bench scenario2_long "$ROOT/samples/scenario2.json" --algorithms sweep,random --horizon 3000

# Ablation: the engineered defaults with one change each, and the paper's preset (scenario1; the
# options that matter most next to the comb also on scenario2).
ABLATE_ON=$ROOT/samples/scenario1.json
ablate() {  # ablate NAME --set ...
  local name=$1; shift
  echo "== ablation $name" >&2
  printf '%s ' "$name" >> "$OUT/ablation.md"
  "$SIM" bench "$ABLATE_ON" --runs "$RUNS" --threads 2 --algorithms coverage "$@" --markdown \
    | grep "^| coverage " >> "$OUT/ablation.md"
}
: > "$OUT/ablation.md"
ablate engineered
ablate quadrature=pullback --set coverage.quadrature=pullback
ablate confirm_looks=2 --set coverage.confirm_looks=2
ablate paper-preset --set coverage.preset=paper
ablate gain=1 --set coverage.gain=1
ablate goal=airframe --set coverage.goal=airframe
ablate route=direct --set coverage.route=direct
ablate candidate_tp=0 --set coverage.candidate_tp=0
ablate gain=0.1 --set coverage.gain=0.1
ablate pick=centroid --set coverage.pick=centroid
ablate fusion=consensus --set coverage.fusion=consensus
ablate stage_switch=position --set coverage.stage_switch=position
ablate confirm_looks=0 --set coverage.confirm_looks=0
ablate found_clear_radius=0 --set coverage.found_clear_radius_km=0
ablate prior=mass --set targets.prior=mass
ablate update=fov --set sensor.update=fov
ablate plan=voronoi --set coverage.plan=voronoi
ablate pattern=none --set coverage.pattern=none
ABLATE_ON=$ROOT/samples/scenario2.json
echo >> "$OUT/ablation.md"
ablate scenario2:engineered
ablate scenario2:quadrature=pullback --set coverage.quadrature=pullback
ablate scenario2:confirm_looks=2 --set coverage.confirm_looks=2
ablate scenario2:route=direct --set coverage.route=direct

# Pictures of one run per scenario (Fig. 7-10): seed 1, the cooperative search.
for s in "$ROOT/samples/scenario1.json" "$ROOT/samples/scenario2.json"; do
  n=$(basename "$s" .json)
  rm -rf "$OUT/$n-run"
  "$SIM" run "$s" --seed 1 --out "$OUT/$n-run" >&2
  for f in "$OUT/$n-run/"*.png; do cp "$f" "$IMG/"; done
done
# The unseen scenario4, seed 1: the last trajectory pictures (original and transformed domain).
rm -rf "$OUT/scenario4-run"
"$SIM" run "$SC/scenario4.json" --seed 1 --out "$OUT/scenario4-run" >&2
last=$(ls "$OUT/scenario4-run/"scenario4_coverage_traj_t*.png | sed 's/.*_t\([0-9]*\)\.png/\1/' | sort -n | tail -1)
cp "$OUT/scenario4-run/scenario4_coverage_traj_t$last.png" "$IMG/scenario4_coverage_traj_last.png"
cp "$OUT/scenario4-run/scenario4_coverage_transformed_t$last.png" "$IMG/scenario4_coverage_transformed_last.png"
rm -rf "$OUT/scenario1-sweep" "$OUT/scenario1-random"
"$SIM" run "$ROOT/samples/scenario1.json" --algorithm sweep --seed 1 --out "$OUT/scenario1-sweep" >&2
cp "$OUT/scenario1-sweep/scenario1_sweep_traj_t500.png" "$IMG/"
"$SIM" run "$ROOT/samples/scenario1.json" --algorithm random --seed 1 --out "$OUT/scenario1-random" >&2
cp "$OUT/scenario1-random/scenario1_random_traj_t500.png" "$IMG/"
echo "tables: $OUT/tables.md, $OUT/ablation.md, pictures: $IMG" >&2
