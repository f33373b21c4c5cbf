#!/bin/bash
# EP spatial error: builds the bench_ep_spatial driver (scripts/bench/bench_ep_spatial.cpp) and
# runs it: Aliev-Panfilov activation maps of coarse unstructured slabs (mean edge 2, 3, 4 mm,
# calibrated on cables and on a slab) against a resolved structured reference (h 0.2 mm).
# Writes scripts/bench/results/ep_spatial.md.
#   Usage: scripts/bench/bench_ep_spatial.sh [BUILD_DIR] [H_REF]      (defaults: build, 0.2)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="${1:-$src/build}"
cmake --build "$build" --target bench_ep_spatial -j2 >/dev/null
source "$here/sample_heart.sh"
machine="$(machine_line "$build")"
mkdir -p "$here/results"
"$build/bin/bench_ep_spatial" "$here/results/ep_spatial.md" "$machine" "${2:-0.2}"
echo "wrote $here/results/ep_spatial.md"
