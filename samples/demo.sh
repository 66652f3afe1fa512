#!/usr/bin/env bash
# The demo behind `./run demo`: compile a sample environment and show what was done.
# Usage: bash samples/demo.sh BUILD_DIR   (./run demo builds first and passes build/)
# DIFFEOMAP_DEMO_QUICK=1: the same steps and files, smaller: φ at grid 129, searchsim runs of 100 s
# and 2 bench runs per algorithm (the test demo_long_path, tests/demo/).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${1:-$ROOT/build}
OUT=$ROOT/out/demo
MC=$BUILD/mapcompiler/mapcompiler
GRID=512 RUNS=10 SIM_ARGS=()
if [ "${DIFFEOMAP_DEMO_QUICK:-0}" = 1 ]; then
  GRID=129 RUNS=2 SIM_ARGS=(--horizon 100)
fi
mkdir -p "$OUT"

echo "== 1. validate and normalise samples/scenario1.geojson"
"$MC" validate "$ROOT/samples/scenario1.geojson" -o "$OUT/scenario1.normalised.geojson"
"$MC" validate "$ROOT/samples/scenario1.geojson" --json > "$OUT/scenario1.summary.json"
echo "   summary: $OUT/scenario1.summary.json"

echo "== 2. decompose: convex pieces, convex cells, Situations (paper method)"
"$MC" decompose "$ROOT/samples/scenario1.geojson"
"$MC" decompose "$ROOT/samples/scenario1.geojson" --json > "$OUT/scenario1.decomposition.json"
"$MC" render "$ROOT/samples/scenario1.geojson" -o "$OUT/scenario1-decomposition.png"
"$MC" render "$ROOT/samples/scenario2.geojson" -o "$OUT/scenario2-decomposition.png"
echo "   pictures: $OUT/scenario1-decomposition.png, $OUT/scenario2-decomposition.png"

echo "== 3. compile the transformation map φ (grid $GRID) and check it against the contract"
"$MC" compile "$ROOT/samples/scenario1.geojson" -o "$OUT/scenario1.dmap" --grid "$GRID"
"$MC" inspect "$OUT/scenario1.dmap" > "$OUT/scenario1.inspect.txt"
sed -n '1,25p' "$OUT/scenario1.inspect.txt"
"$MC" check "$OUT/scenario1.dmap" --json > "$OUT/scenario1.check.json"
echo "   contract report: $OUT/scenario1.check.json"
"$MC" render "$OUT/scenario1.dmap" -o "$OUT/scenario1-phi.png"
echo "   picture of φ (warped grid, points and their images, cond(Jφ)): $OUT/scenario1-phi.png"
printf '5 5\n3.5 5\n1 1\n' | "$MC" query "$OUT/scenario1.dmap" --fn phi > "$OUT/scenario1.query.txt"
echo "   φ of three points (one inside the obstacle prints its continuous extension): $OUT/scenario1.query.txt"

echo "== 4. a real place: samples/bled.geojson, Lake Bled drawn by hand in WGS84 lon/lat (no \"units\")"
# Projected to a local transverse Mercator frame in metres (docs/formats.md); the .dmap keeps it.
"$MC" validate "$ROOT/samples/bled.geojson" | sed -n '1,4p'
"$MC" validate "$ROOT/samples/bled.geojson" --json > "$OUT/bled.summary.json"
"$MC" compile "$ROOT/samples/bled.geojson" -o "$OUT/bled.dmap" --grid "$GRID" -q
"$MC" render "$OUT/bled.dmap" -o "$OUT/bled-phi.png"
# φ⁻¹ of the centre of Q̂ back to lon/lat, and φ of a point on the lake given in lon/lat.
printf '0 0\n' | "$MC" query "$OUT/bled.dmap" --fn phi-inv --lonlat > "$OUT/bled.query.txt"
printf '14.0850 46.3600\n' | "$MC" query "$OUT/bled.dmap" --fn phi --lonlat >> "$OUT/bled.query.txt"
echo "   summary (rings in local metres and in lon/lat): $OUT/bled.summary.json"
echo "   picture of φ: $OUT/bled-phi.png, lon/lat queries: $OUT/bled.query.txt"

echo "== 5. a real place from OpenStreetMap: prepare (clean for compile), compile, search"
# 58 buildings of Krems's old town (OSM, ODbL): shared walls, point touches and courtyards that
# prepare unites, closes and fills, so that compile accepts the result (docs/real-places.md).
"$MC" prepare "$ROOT/samples/real/krems_old_town.geojson" -o "$ROOT/samples/real/krems.prepared.geojson" \
  > "$OUT/krems.prepare.txt"
sed -n '1,12p' "$OUT/krems.prepare.txt"
"$MC" render "$ROOT/samples/real/krems.prepared.geojson" -o "$OUT/krems-prepared.png" --method paper \
  --layers region,obstacles,scale
# Compiled where searchsim's map cache looks for it (beside the environment, newer than it).
"$MC" compile "$ROOT/samples/real/krems.prepared.geojson" -o "$ROOT/samples/real/krems.prepared.dmap" --grid "$GRID" -q
echo "   prepare's report: $OUT/krems.prepare.txt, picture: $OUT/krems-prepared.png"

# ---- searchsim part (owned by samples/searchsim; keep it last) ----
SIM=$BUILD/samples/searchsim/searchsim
SEARCH=$OUT/search
rm -rf "$SEARCH"  # no stale pictures from an earlier run
mkdir -p "$SEARCH"
echo "== searchsim: compile samples/scenario1 (cached as samples/scenario1.dmap) and run one cooperative search"
# The map goes to the cache beside the environment; searchsim rebuilds it when the environment is newer.
DIFFEOMAP_MAPCOMPILER=$MC "$SIM" run "$ROOT/samples/scenario1.json" --algorithm coverage --seed 1 --out "$SEARCH" \
  "${SIM_ARGS[@]}"
echo "   pictures (trajectories in the original and transformed domain, probability maps, found vs time),"
echo "   per-step log (JSON, CSV) and metrics: $SEARCH/"
echo "== searchsim: the three algorithms, $RUNS runs each (Table 2 in small; docs/results.md has 50 runs)"
DIFFEOMAP_MAPCOMPILER=$MC "$SIM" bench "$ROOT/samples/scenario1.json" --runs "$RUNS" --out "$SEARCH" "${SIM_ARGS[@]}"
echo "   numbers: $SEARCH/scenario1_bench.json, picture: $SEARCH/scenario1_bench_found.png"
echo "== searchsim: a cooperative search over Lake Bled (positions in lon/lat, 20 m safety margin)"
DIFFEOMAP_MAPCOMPILER=$MC "$SIM" run "$ROOT/samples/bled.json" --algorithm coverage --seed 1 --out "$SEARCH" \
  "${SIM_ARGS[@]}"
echo "== searchsim: a cooperative search among Krems's buildings (prepared above; compiled into the cache)"
DIFFEOMAP_MAPCOMPILER=$MC "$SIM" run "$ROOT/samples/real/krems.json" --algorithm coverage --seed 1 --out "$SEARCH" \
  "${SIM_ARGS[@]}"
