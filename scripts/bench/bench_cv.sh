#!/bin/bash
# Conduction velocity on unstructured meshes: builds mesh-from-image and the bench_cv driver
# (scripts/bench/bench_cv.cpp) in a proheart build folder, makes slab label images (1 mm voxels,
# 80 x 80 x 16 mm, along the image axes and rotated by 30 degrees about z), meshes each with
# mesh-from-image --no-anatomy at three cell sizes (mean edge 4, 2.7 and 2 mm), and measures on
# each the planar-front velocities along and across uniform fibres with d0 and r calibrated for
# the default scene (0.6 / 0.3 mm/ms, Strang dt 0.5 ms) on Kuhn cables (the default calibration)
# and on an unstructured slab (calibration_mesh slab). Then the sample heart meshed at three cell
# sizes (3, 2, 1.5 mm; with the atlas, as scripts/run_sample.sh) and simulated with the default
# scene under either calibration and with the eikonal: total activation time, calibration time.
# Writes scripts/bench/results/cv.md (+ cv.csv, cv_heart.csv).
#   Usage: scripts/bench/bench_cv.sh [BUILD_DIR]      (default: build)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="${1:-$src/build}"
cmake --build "$build" --target mesh-from-image simulate-heart bench_cv -j2 >/dev/null
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
source "$here/sample_heart.sh"
machine="$(machine_line "$build")"
csv="$here/results/cv.csv"
mkdir -p "$here/results"
echo "mean_edge_mm,tets,angle_deg,calibration,calibration_tets,d0,r,calibration_s,runs,cv_along,cv_across" >"$csv"
for angle in 0 30; do
  "$build/bin/bench_cv" slab-image "$work/slab$angle.nii.gz" 80 80 16 "$angle"
  for cell in 3 2 1.5; do
    # --decimate-faces 0: the faces are planes, which the decimation keeps (Hausdorff 1e-13 mm)
    # at ~10 s a slab; rotated, the staircase of the voxels is the domain's surface.
    "$build/bin/mesh-from-image" "$work/slab$angle.nii.gz" --labels 1 --no-anatomy --cell-size "$cell" \
      --decimate-faces 0 --out "$work/m$angle-$cell" -q >/dev/null
    "$build/bin/bench_cv" measure "$work/m$angle-$cell/heart.h5" "$angle" cable slab | tee -a "$csv"
  done
done
hcsv="$here/results/cv_heart.csv"
echo "cell_mm,mean_edge_mm,tets,run,calibration_d0,calibration_r,calibration_s,total_activation_ms" >"$hcsv"
echo '{"calibration_mesh": "cable", "duration_ms": 320, "outputs": {"save_interval_ms": 0}}' >"$work/cable.json"
echo '{"calibration_mesh": "slab", "duration_ms": 320, "outputs": {"save_interval_ms": 0}}' >"$work/slab.json"
echo '{"ep_model": "eikonal"}' >"$work/eikonal.json"
for cell in 3 2 1.5; do
  "$build/bin/mesh-from-image" "$src/sample_data/static/labels.nii.gz" --labels 1 \
    --atlas "$src/sample_data/atlas/atlas_zones.nii.gz" --cell-size "$cell" --facet-size "$cell" \
    --out "$work/h$cell" -q >/dev/null
  for run in cable slab eikonal; do
    "$build/bin/simulate-heart" "$work/h$cell/heart.h5" --scene "$work/$run.json" --out "$work/h$cell-$run" -q >/dev/null
    /usr/bin/python3 - "$work/h$cell" "$work/h$cell-$run/summary.json" "$cell" "$run" >>"$hcsv" <<'PY'
import json, sys
q = json.load(open(sys.argv[1] + "/heart_quality.json"))["quality"]
s = json.load(open(sys.argv[2]))
c = s.get("calibration", {})
print("%s,%.3f,%d,%s,%s,%s,%s,%.1f" % (sys.argv[3], q["mean_edge_mm"], q["tets"], sys.argv[4], c.get("d0", ""), c.get("r", ""),
                                       "%.2f" % (c["wall_ms"] / 1000) if c else "", s["total_activation_time_ms"]))
PY
  done
done
/usr/bin/python3 - "$csv" "$here/results/cv.md" "$machine" "$hcsv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
out = open(sys.argv[2], "w")
out.write("# Conduction velocity on unstructured meshes (`scripts/bench/bench_cv.sh`)\n\n")
out.write(sys.argv[3] + "\n\n")
out.write("Slabs 80 x 80 x 16 mm (label images of 1 mm voxels, along the image axes and rotated by 30 degrees "
          "about z) meshed by `mesh-from-image --labels 1 --no-anatomy --cell-size C --decimate-faces 0` "
          "(C = 3, 2, 1.5 mm); uniform fibres along the slab's first axis. Default scene: 0.6 / 0.3 mm/ms "
          "along / across, Strang at dt 0.5 ms, APD 300 ms; d0 and r calibrated by `build_ep_setup` for the "
          "mesh's mean edge on Kuhn cables (`calibration_mesh: cable`, the default) or on an "
          "unstructured slab (`slab`). Velocities: planar fronts from the slab's faces, "
          "1 / slope of activation time against position over the middle third (`measure_planar_front_cv`), "
          "the mean of the fronts from the two opposite faces.\n\n")
out.write("| mean edge (mm) | tets | fibres | calibration | calibration tets | d0 (mm^2/unit) | r | calibration (s) "
          "| runs | CV along (mm/ms) | CV across (mm/ms) | along error | across error | across / along |\n")
out.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
for r in rows:
    a, x = float(r["cv_along"]), float(r["cv_across"])
    fib = "along x" if float(r["angle_deg"]) == 0 else "at %s deg" % r["angle_deg"]
    out.write("| %.2f | %s | %s | %s | %s | %.3f | %.3f | %.2f | %s | %.4f | %.4f | %+.1f %% | %+.1f %% | %.3f |\n" % (
        float(r["mean_edge_mm"]), r["tets"], fib, r["calibration"], r["calibration_tets"], float(r["d0"]),
        float(r["r"]), float(r["calibration_s"]), r["runs"], a, x, 100 * (a / 0.6 - 1), 100 * (x / 0.3 - 1),
        x / a if a > 0 else 0))
out.write("\nThe same rows: `cv.csv`. Requested: within 3 % along and across, ratio within 0.03 of 0.5.\n\n")
out.write("## The sample heart\n\n`mesh-from-image sample_data/static/labels.nii.gz --labels 1 --atlas "
          "sample_data/atlas/atlas_zones.nii.gz --cell-size C --facet-size C` (LDRB fibres), `simulate-heart` "
          "with the default scene (4 Durrer-like sites) and `calibration_mesh` cable or slab, or the eikonal "
          "(0.6 / 0.3 mm/ms): total activation time.\n\n")
out.write("| cell size (mm) | mean edge (mm) | tets | run | d0 | r | calibration (s) | total activation (ms) |\n")
out.write("|---|---|---|---|---|---|---|---|\n")
for r in csv.DictReader(open(sys.argv[4])):
    f = lambda k, fmt: (fmt % float(r[k])) if r[k] else "-"
    out.write("| %s | %.2f | %s | %s | %s | %s | %s | %.1f |\n" % (r["cell_mm"], float(r["mean_edge_mm"]), r["tets"], r["run"],
              f("calibration_d0", "%.3f"), f("calibration_r", "%.3f"), r["calibration_s"] or "-",
              float(r["total_activation_ms"])))
out.write("\nThe same rows: `cv_heart.csv`.\n")
PY
cat "$here/results/cv.md"
