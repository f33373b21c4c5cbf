#!/bin/bash
# Electrophysiology benchmark: builds mesh-from-image and the bench_ep driver
# (scripts/bench/bench_ep.cpp) in a proheart build folder, meshes the sample label image into
# the biventricular heart model (as scripts/run_sample.sh does, into a temporary folder), runs
# the benchmark on it and writes scripts/bench/results/ep.md.
#   Usage: scripts/bench/bench_ep.sh [BUILD_DIR]      (default: build)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="${1:-$src/build}"
cmake --build "$build" --target mesh-from-image bench_ep -j2 >/dev/null
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$build/bin/mesh-from-image" "$src/sample_data/static/labels.nii.gz" --labels 1 --out "$work/sample" >"$work/mesh.log" 2>&1 \
  || { cat "$work/mesh.log"; exit 1; }
tail -n 1 "$work/mesh.log" >&2
cpu="$(lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -n 1)"
machine="Machine: $cpu, $(nproc) cores (shared with other jobs: load average $(cut -d' ' -f1-3 /proc/loadavg) when this started; wall times are upper bounds); date $(date -u '+%Y-%m-%d %H:%M UTC'); build $(basename "$build") ($(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$build/CMakeCache.txt"))."
mkdir -p "$here/results"
"$build/bin/bench_ep" "$work/sample/heart.h5" "$here/results/ep.md" "$machine"
