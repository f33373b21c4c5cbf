#!/bin/bash
# Cardiac-cycle benchmark: builds mesh-from-image and the bench_cycle driver
# (scripts/bench/bench_cycle.cpp) in a proheart build folder, meshes the sample label image into
# the biventricular heart model exactly as scripts/run_sample.sh does (into a temporary folder),
# runs one heartbeat per integrator x time step and writes scripts/bench/results/cycle.md
# (+ cycle.csv, cycle.png: wall time against the LV volume curve's error).
#   Usage: scripts/bench/bench_cycle.sh [BUILD_DIR]      (default: build)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="${1:-$src/build}"
cmake --build "$build" --target mesh-from-image bench_cycle -j2 >/dev/null
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
source "$here/sample_heart.sh"
mesh_sample_heart "$build" "$work"
machine="$(machine_line "$build")"
mkdir -p "$here/results"
BENCH_REF="${BENCH_REF:-houbolt:0.5:corot}" "$build/bin/bench_cycle" "$work/sample/heart.h5" "$here/results/cycle.md" "$machine"
/usr/bin/python3 - "$here/results/cycle.csv" "$here/results/cycle.png" <<'PY'
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
rows = [r for r in csv.DictReader(open(sys.argv[1]))]
fig, ax = plt.subplots(figsize=(6.4, 4.4))
for key in sorted({(r["integrator"], r["corotational"]) for r in rows}):
    rs = sorted([r for r in rows if (r["integrator"], r["corotational"]) == key], key=lambda r: float(r["dt_ms"]))
    ax.plot([float(r["wall_s"]) for r in rs], [max(float(r["rms_ml"]), 1e-4) for r in rs], "o-",
            label=key[0] + (" corotational" if key[1] == "1" else " linear"))
    for r in rs:
        ax.annotate("dt %s" % r["dt_ms"], (float(r["wall_s"]), max(float(r["rms_ml"]), 1e-4)), fontsize=7)
ax.set_xlabel("wall time of one heartbeat (s)")
ax.set_ylabel("LV volume RMS error against the reference (mL)")
ax.set_yscale("log")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)
PY
echo "wrote $here/results/cycle.md"
