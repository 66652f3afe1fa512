#!/bin/sh
# Issue 20's measuring set: cond(Jφ) p99 against the puncture estimate on the four samples and the
# first COUNT (default 20) environments of each acceptance tier (seed 1), with the construction
# options given as arguments (e.g. --point-profile root). Builds cond_ratio in BUILD (default
# build/) first. Output: Markdown on stdout (docs/transformation.md, "Attempts").
set -eu
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${BUILD:-$ROOT/build}
COUNT=${COUNT:-20}
cmake --build "$BUILD" -j2 --target cond_ratio >&2
exec "$BUILD/samples/envgen/cond_ratio" --out "$ROOT/out/cond_ratio" --count "$COUNT" \
  "$ROOT/samples/scenario1.geojson" "$ROOT/samples/scenario2.geojson" \
  "$ROOT/samples/searchsim/scenarios/scenario3.geojson" "$ROOT/samples/searchsim/scenarios/scenario4.geojson" "$@"
