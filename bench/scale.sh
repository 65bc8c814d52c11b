#!/usr/bin/env bash
# bench_scale at 10^5 ... 10^7 observations, one process per size and stage,
# as CSV (docs/benchmarks.md, "Scale"). BUILD_DIR defaults to ./build.
set -euo pipefail
bin="${BUILD_DIR:-build}/bench/bench_scale"
sizes="${SIZES:-100000 300000 1000000 3000000 10000000}"
first=1
for stage in ba bilinear; do
  for n in $sizes; do
    if [ $first -eq 1 ]; then "$bin" --stage "$stage" --observations "$n" "$@"; first=0
    else "$bin" --stage "$stage" --observations "$n" "$@" | tail -n 1; fi
  done
done
