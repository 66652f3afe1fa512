#!/usr/bin/env bash
# CTest demo_long_path (issue 18): samples/demo.sh, what `./run demo` runs once it has built, from
# a checkout-like folder whose path is over 120 characters with a space in a folder name: the
# samples and the two built tools are copied there, the demo runs with its quick settings
# (DIFFEOMAP_DEMO_QUICK=1), and every file it reports must be there, below that folder.
# Usage: demo_long_path.sh SOURCE_DIR MAPCOMPILER SEARCHSIM WORK_DIR
set -euo pipefail
src=$1 mc=$2 sim=$3 work=$4
long="a folder name long enough that the path of a checkout below it is well over one hundred and twenty characters"
root="$work/demo long path/$long/diffeomap"
[ ${#root} -gt 120 ] || { echo "demo_long_path: $root is not over 120 characters" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$root/samples" "$root/build/mapcompiler" "$root/build/samples/searchsim"
cp "$src/samples/demo.sh" "$src/samples/"scenario[12].geojson "$src/samples/"scenario[12].json \
   "$src/samples/"bled.geojson "$src/samples/"bled.json "$root/samples/"
mkdir -p "$root/samples/real"
cp "$src/samples/real/krems_old_town.geojson" "$src/samples/real/krems.json" "$root/samples/real/"
cp "$mc" "$root/build/mapcompiler/mapcompiler"
cp "$sim" "$root/build/samples/searchsim/searchsim"

log="$work/demo.log"
if ! DIFFEOMAP_DEMO_QUICK=1 bash "$root/samples/demo.sh" "$root/build" > "$log" 2>&1; then
  cat "$log"
  echo "demo_long_path: samples/demo.sh failed below $root" >&2
  exit 1
fi

out="$root/out/demo"
missing=0
for f in "$out/"{scenario1.normalised.geojson,scenario1.summary.json,scenario1.decomposition.json} \
         "$out/"{scenario1-decomposition.png,scenario2-decomposition.png,scenario1.dmap,scenario1.inspect.txt} \
         "$out/"{scenario1.check.json,scenario1-phi.png,scenario1.query.txt} \
         "$out/search/"{scenario1_bench.json,scenario1_bench_found.png} \
         "$out/"{bled.summary.json,bled.dmap,bled-phi.png,bled.query.txt} \
         "$out/search/"{bled_coverage_metrics.json,bled_coverage_trajectories.geojson,bled_coverage_uav0.plan} \
         "$out/"{krems.prepare.txt,krems-prepared.png} "$out/search/krems_coverage_metrics.json" \
         "$root/samples/real/krems.prepared.geojson" "$root/samples/real/krems.prepared.dmap" \
         "$root/samples/scenario1.dmap" "$root/samples/bled.dmap"; do
  if [ ! -s "$f" ]; then
    echo "demo_long_path: missing or empty: $f" >&2
    missing=1
  fi
done
# The run's pictures: at least one trajectory picture in the search folder.
if ! compgen -G "$out/search/*traj*.png" > /dev/null; then
  echo "demo_long_path: no trajectory picture in $out/search" >&2
  missing=1
fi
# What the demo prints names the long folder whole.
if ! grep -qF "summary: $out/scenario1.summary.json" "$log"; then
  echo "demo_long_path: the demo did not report $out" >&2
  missing=1
fi
if [ $missing -ne 0 ]; then
  cat "$log"
  exit 1
fi
echo "demo_long_path: ok below $root (${#root} characters)"
