#!/bin/bash
# Electrophysiology benchmark: builds mesh-from-image and the bench_ep driver
# (scripts/bench/bench_ep.cpp) in a proheart build folder, meshes the sample label image into
# the biventricular heart model exactly as scripts/run_sample.sh does (into a temporary folder), runs
# the benchmark on it and writes scripts/bench/results/ep.md (+ ep.csv, ep.png: time against error).
#   Usage: scripts/bench/bench_ep.sh [BUILD_DIR]      (default: build)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="${1:-$src/build}"
cmake --build "$build" --target mesh-from-image bench_ep -j2 >/dev/null
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
source "$here/sample_heart.sh"
mesh_sample_heart "$build" "$work"
machine="$(machine_line "$build")"
mkdir -p "$here/results"
"$build/bin/bench_ep" "$work/sample/heart.h5" "$here/results/ep.md" "$machine"
# Wall time against RMS activation error, one curve per scheme (Debian's matplotlib).
/usr/bin/python3 - "$here/results/ep.csv" "$here/results/ep.png" <<'PY'
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
rows = list(csv.DictReader(open(sys.argv[1])))
fig, ax = plt.subplots(figsize=(6.4, 4.4))
for key in sorted({(r["scheme"], r["solver"]) for r in rows}):
    pts = sorted((float(r["dt_ms"]), float(r["total_s"]), max(float(r["rms_activation_ms"]), 1e-4))
                 for r in rows if (r["scheme"], r["solver"]) == key)
    label = key[0] + ("" if key[1] == "-" else " (" + key[1] + ")")
    ax.loglog([p[1] for p in pts], [p[2] for p in pts], "o-", label=label)
    for dt, t, e in pts:
        ax.annotate("%.3g" % dt, (t, e), fontsize=7, textcoords="offset points", xytext=(3, 3))
ax.axhline(2.0, color="grey", ls="--", lw=0.8)
ax.axvline(5.0, color="grey", ls="--", lw=0.8)
ax.set_xlabel("wall time of one beat (s)")
ax.set_ylabel("RMS activation error (ms; 1e-4 = below)")
ax.set_title("EP on the sample heart: scheme x dt (labels: dt in ms)")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
PY
