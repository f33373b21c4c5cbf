#!/bin/bash
# Electrophysiology benchmark: builds the bench_ep driver (scripts/bench/bench_ep.cpp) in a
# proheart build folder and writes scripts/bench/results/ep.md.
#   Usage: scripts/bench/bench_ep.sh [BUILD_DIR]      (default: build)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="${1:-$src/build}"
cmake --build "$build" --target bench_ep -j2 >/dev/null
cpu="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
machine="Machine: $cpu, $(nproc) cores (shared with other jobs while this ran: wall times are upper bounds); date $(date -u '+%Y-%m-%d %H:%M UTC')."
mkdir -p "$here/results"
"$build/bin/bench_ep" "$here/results/ep.md" "$machine"
