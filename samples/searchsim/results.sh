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

# Targets found at 100 / 250 / 500 s, per algorithm (from every bench's found_vs_time).
python3 - "$OUT" > "$OUT/found_at.md" <<'PY'
import bisect, json, sys, pathlib
out = pathlib.Path(sys.argv[1])
names = ["scenario1_mean", "scenario1_sampled", "scenario2_mean", "scenario2_sampled",
         "scenario1_random20", "scenario2_random20", "scenario3_mean", "scenario4_mean"]
algs = ["coverage", "oracle", "sweep", "random"]
print("| scenario | targets | " + " | ".join(algs) + " |")
print("|---|---|" + "---|" * len(algs))
for n in names:
    d = json.load(open(next((out / n).glob("*_bench.json"))))
    cells = []
    for a in algs:
        f = d["algorithms"][a]["found_vs_time"]
        at = lambda t: f["mean_found"][min(bisect.bisect_right(f["t_s"], t) - 1, len(f["t_s"]) - 1)]
        cells.append(" / ".join(f"{at(t):.2f}" for t in (100, 250, 500)))
    print(f"| {n.replace('_', ' ')} | {d['targets']} | " + " | ".join(cells) + " |")
PY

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

# The paper's own method (docs/results.md): why the literal preset finds little (10 seeds, per
# preset), the forward ablation from it to paper-min, and Table 2's rows for the three presets on
# both constructions of φ (compile's default, and the paper's Situation maps).
TRACE=$ROOT/samples/searchsim/trace_runs.py
: > "$OUT/trace.md"
for preset in paper paper-min engineered; do
  echo "== trace $preset" >&2
  printf '%s\n\n' "preset = $preset" >> "$OUT/trace.md"
  python3 "$TRACE" "$SIM" "$ROOT/samples/scenario1.json" "$ROOT/samples/scenario2.json" \
    --set coverage.preset=$preset >> "$OUT/trace.md"
  echo >> "$OUT/trace.md"
done
echo "== forward ablation" >&2
python3 "$ROOT/samples/searchsim/forward_ablation.py" "$SIM" "$ROOT/samples/scenario1.json" \
  "$ROOT/samples/scenario2.json" --out "$OUT" --runs "$RUNS" > /dev/null
: > "$OUT/presets.md"
for n in scenario1 scenario2; do
  "$DIFFEOMAP_MAPCOMPILER" compile "$ROOT/samples/$n.geojson" -o "$OUT/${n}_paper_phi.dmap" \
    --edge-score box --point-profile linear -q > /dev/null
  for preset in paper paper-min engineered; do
    for phi in default paper; do
      echo "== $n preset=$preset phi=$phi" >&2
      maparg=(); [ "$phi" = paper ] && maparg=(--map "$OUT/${n}_paper_phi.dmap")
      printf '%s ' "$n $preset phi=$phi" >> "$OUT/presets.md"
      "$SIM" bench "$ROOT/samples/$n.json" --runs "$RUNS" --threads 2 --algorithms coverage \
        --set coverage.preset=$preset "${maparg[@]}" --markdown | grep "^| coverage " >> "$OUT/presets.md"
    done
  done
done
# Fig. 11 for paper-min and the literal preset, beside the engineered one.
for preset in paper paper-min; do
  for n in scenario1 scenario2; do
    bench "${n}_${preset}" "$ROOT/samples/$n.json" --algorithms coverage --set coverage.preset=$preset
  done
done

last_snapshot() {  # last_snapshot RUN_DIR: the time of a run's last trajectory picture
  ls "$1/"*_traj_t*.png | sed 's/.*_t\([0-9]*\)\.png/\1/' | sort -n | tail -1
}

# Targets that move (docs/results.md): the frozen moving set in the paper's setting and in the
# search-and-rescue one, prediction on and off, the sweep and the oracle; and one map predicted
# past the U (one UAV far away, so that little is looked at).
for setting in paper sar; do
  python3 "$ROOT/samples/searchsim/moving_targets.py" "$SIM" "$ROOT/samples/searchsim/sets/moving" --runs "$RUNS" \
    --setting $setting --out "$OUT/moving-$setting" > "$OUT/moving_targets_$setting.md"
done
rm -rf "$OUT/moving-picture"
"$SIM" run "$ROOT/samples/scenario1.json" --seed 1 --full --set 'targets.motion={"drift":[0.005,0.002],"diffusion":2e-5}' \
  --set uavs.count=1 --set 'uavs.initial=[[9.5,0.5,90]]' --out "$OUT/moving-picture" >&2
for t in 125 375; do cp "$OUT/moving-picture/scenario1_coverage_prob_t$t.png" "$IMG/moving_prediction_t$t.png"; done
# The search-and-rescue setting on moving-001, walkers at 1 m/s: the maps at t = 600 s with the
# prediction on and off, with moving_targets.py's own overrides.
SAR_SCENARIO="$ROOT/samples/searchsim/sets/moving/moving-001.json"
SAR_SETS=()
while IFS= read -r s; do SAR_SETS+=(--set "$s"); done < <(python3 -c "import sys; sys.path.insert(0, sys.argv[1]);
import moving_targets; print('\n'.join(moving_targets.overrides('sar', sys.argv[2], 'walking')))" \
  "$ROOT/samples/searchsim" "$SAR_SCENARIO")
for predict in on off; do
  rm -rf "$OUT/moving-sar-$predict"
  "$SIM" run "$SAR_SCENARIO" --seed 1 --full "${SAR_SETS[@]}" \
    --set coverage.predict=$([ $predict = on ] && echo true || echo false) --out "$OUT/moving-sar-$predict" >&2
  cp "$OUT/moving-sar-$predict/moving-001_coverage_prob_t600.png" "$IMG/moving_sar_predict_${predict}_t600.png"
done

# Pictures of one run per scenario (Fig. 7-10): seed 1, the cooperative search.
for s in "$ROOT/samples/scenario1.json" "$ROOT/samples/scenario2.json"; do
  n=$(basename "$s" .json)
  rm -rf "$OUT/$n-run"
  "$SIM" run "$s" --seed 1 --out "$OUT/$n-run" >&2
  for f in "$OUT/$n-run/"*.png; do cp "$f" "$IMG/"; done
  # The same run with the paper's presets, their files named after the preset: every snapshot of
  # paper-min (Figs. 7-10), the last one of the literal preset.
  for preset in paper paper-min; do
    rm -rf "$OUT/$n-$preset-run"
    "$SIM" run "$s" --seed 1 --set coverage.preset=$preset --out "$OUT/$n-$preset-run" >&2
    pattern='*_t*.png'
    [ "$preset" = paper ] && pattern="*_t$(last_snapshot "$OUT/$n-$preset-run").png"
    for f in "$OUT/$n-$preset-run/"$pattern; do
      b=$(basename "$f"); cp "$f" "$IMG/${b/_coverage_/_${preset}_}"
    done
  done
done
# The unseen scenario4, seed 1: the last trajectory pictures (original and transformed domain).
rm -rf "$OUT/scenario4-run"
"$SIM" run "$SC/scenario4.json" --seed 1 --out "$OUT/scenario4-run" >&2
last=$(last_snapshot "$OUT/scenario4-run")
cp "$OUT/scenario4-run/scenario4_coverage_traj_t$last.png" "$IMG/scenario4_coverage_traj_last.png"
cp "$OUT/scenario4-run/scenario4_coverage_transformed_t$last.png" "$IMG/scenario4_coverage_transformed_last.png"
rm -rf "$OUT/scenario1-sweep" "$OUT/scenario1-random"
"$SIM" run "$ROOT/samples/scenario1.json" --algorithm sweep --seed 1 --out "$OUT/scenario1-sweep" >&2
cp "$OUT/scenario1-sweep/scenario1_sweep_traj_t500.png" "$IMG/"
"$SIM" run "$ROOT/samples/scenario1.json" --algorithm random --seed 1 --out "$OUT/scenario1-random" >&2
cp "$OUT/scenario1-random/scenario1_random_traj_t500.png" "$IMG/"
echo "tables: $OUT/tables.md, $OUT/ablation.md, $OUT/trace.md, $OUT/forward_ablation.md, $OUT/presets.md, $OUT/moving_targets_{paper,sar}.md, pictures: $IMG" >&2
