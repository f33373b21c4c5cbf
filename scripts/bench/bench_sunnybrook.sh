#!/bin/bash
# The real case end to end (issue 12): Sunnybrook SCD0000301, a short-axis bSSFP cine (10 slices
# of 8 mm, 1.289 mm pixels, 20 phases) with expert LV contours at ED (phase 20) and ES (phase 7).
# With the README's commands:
#   1. contours-to-labels: the experts' contours -> label images on the DICOM grid (+ their
#      slice-summation volumes);
#   2. mesh-from-image on the ED label (LV-only: labels 2 = myocardium, 1 = LV blood; thick
#      slices interpolated), coarse as the segmentation's model;
#   3. segment-sequence on the DICOM folder from ED (--ed-frame 19) with the pro-active and the
#      passive model;
#   4. heart-report --dicom --contours: EDV, ESV, EF, the contour distance to the experts on every
#      contoured slice at ED and ES, overlays;
#   5. the peer in the same run: elastix propagation of the experts' ED cavity through the cycle
#      (bench_sunnybrook_elastix.py), measured the same way.
# Writes scripts/bench/results/sunnybrook.md (+ the overlays of slice 5 as sunnybrook_slice05.png).
# No parameter is tuned to this case: every tool runs with its defaults (the coarse mesh sizes
# are those of scripts/run_sample.sh).
#   Usage: scripts/bench/bench_sunnybrook.sh [BUILD_DIR] [--case DIR] [--no-peer] [--keep DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="$src/build"
case_dir="$src/../shared/data/sunnybrook-SCD0000301"
peer=1
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --case) case_dir="$2"; shift 2 ;;
    --no-peer) peer=0; shift ;;
    --keep) keep="$2"; shift 2 ;;
    *) build="$(cd "$1" && pwd)"; shift ;;
  esac
done
case_dir="$(cd "$case_dir" && pwd)"
cmake --build "$build" --target contours-to-labels mesh-from-image segment-sequence heart-report -j2 >/dev/null
bin="$build/bin"
if [ -n "$keep" ]; then work="$keep"; mkdir -p "$work"; else work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT; fi
source "$here/sample_heart.sh"
machine="$(machine_line "$build")"
dicom="$case_dir/dicom"
contours="$case_dir/contours"
ed=19  # the experts' ED: phase 20 (frame 19); their ES: phase 7 (frame 6)

"$bin/contours-to-labels" "$dicom" "$contours" -o "$work/labels" -q
start=$(date +%s%N)
"$bin/mesh-from-image" "$work/labels/labels_phase$(printf %02d $ed).nii.gz" --labels 2 --lv-label 1 \
  --cell-size 7 --facet-size 6 --facet-distance 1 --decimate-faces 3000 --out "$work/model" -q >"$work/mesh.txt"
mesh_s=$(( ($(date +%s%N) - start) / 1000000 ))
for m in proactive passive; do
  start=$(date +%s%N)
  "$bin/segment-sequence" "$work/model/heart.h5" "$dicom" -o "$work/$m" --model "$m" --ed-frame $ed --no-surfaces \
    >"$work/$m.txt" 2>"$work/$m.log" || { cat "$work/$m.log"; exit 1; }
  echo $(( ($(date +%s%N) - start) / 1000000 )) >"$work/$m.ms"
  "$bin/heart-report" "$work/model/heart.h5" "$work/$m/series.h5" -o "$work/$m/report" --dicom "$dicom" \
    --contours "$contours" -q >"$work/$m.report.txt"
done
if [ $peer = 1 ]; then
  /usr/bin/python3 "$here/bench_sunnybrook_elastix.py" "$case_dir/nifti/SCD0000301_4d.nii.gz" "$work/labels" $ed \
    "$work/elastix" >"$work/elastix.txt"
fi

/usr/bin/python3 - "$work" "$peer" "$machine" "$mesh_s" "$here/results" <<'EOF'
import json, sys, os, shutil
work, peer, machine, mesh_s, results = sys.argv[1], sys.argv[2] == "1", sys.argv[3], float(sys.argv[4]) / 1000, sys.argv[5]
lab = json.load(open(os.path.join(work, "labels", "contours.json")))
expert = {p["phase"]: p["cavity_ml"] for p in lab["phases"] if p["endo_slices"]}
ed, es = 19, 6
ef_x = 100 * (expert[ed] - expert[es]) / expert[ed]
q = json.load(open(os.path.join(work, "model", "heart_quality.json")))
rows = []
for m in ("proactive", "passive"):
    r = json.load(open(os.path.join(work, m, "report", "report.json")))
    c = r["expert_contours"]
    vol = {v["phase"]: v["model_lv_ml"] for v in c["volumes"]}
    dist = {(p["kind"], p["phase"]): p for p in c["phases"]}
    sec = float(open(os.path.join(work, m + ".ms")).read()) / 1000
    ef = 100 * (vol[ed] - vol[es]) / vol[ed]
    rows.append((m, vol[ed], vol[es], ef, dist[("endo", ed)], dist[("endo", es)], sec))
if peer:
    e = json.load(open(os.path.join(work, "elastix", "elastix.json")))
    v = {int(k): x for k, x in e["volume_at_contoured_phases_ml"].items()}
    d = {p["phase"]: p for p in e["phases"]}
    conv = lambda p: {"mean_mm": p["mean_mm"], "max_hausdorff_mm": p["max_hausdorff_mm"], "slices_with_model": p["with_contour"], "slices": p["slices"]}
    rows.append(("elastix (peer)", v[ed], v[es], 100 * (v[ed] - v[es]) / v[ed], conv(d[ed]), conv(d[es]), e["wall_s"]))
out = []
out.append("# The real case: Sunnybrook SCD0000301 end to end\n")
out.append(machine + "\n")
out.append("Command: `scripts/bench/bench_sunnybrook.sh` (every tool at its defaults; the coarse mesh of `scripts/run_sample.sh`). "
           "Case: GE 1.5 T bSSFP short-axis cine, 10 slices x 20 phases, 1.289 mm pixels, 8 mm slices, heart failure with infarction. "
           "Experts: LV endocardium at ED (phase 20) and ES (phase 7), epicardium at ED.\n")
out.append("Model: `mesh-from-image` on the experts' ED label (LV-only, thick slices interpolated): %s\n" % open(os.path.join(work, "mesh.txt")).read().strip())
out.append("Expert volumes (slice summation of their contours): ED %.1f mL, ES %.1f mL, EF %.1f %%.\n" % (expert[ed], expert[es], ef_x))
out.append("Contour distance: on every slice the experts contoured, the model's LV endocardium cut by the slice plane against the "
           "expert polygon, mean of the two directed mean distances (mm); averaged over the slices the model crosses (of 10); "
           "Hausdorff: the largest over the slices. The model's ED volume is its closed cavity; the experts' is a slice summation.\n")
out.append("| method | LV at ED (mL) | LV at ES (mL) | EF (%) | EF error (points) | ED contour distance (mm) | ES contour distance (mm) | ES Hausdorff (mm) | slices at ES | wall time (s) |")
out.append("|---|---|---|---|---|---|---|---|---|---|")
out.append("| experts | %.1f | %.1f | %.1f | | | | | 10 | |" % (expert[ed], expert[es], ef_x))
for m, vd, vs, ef, ded, des, sec in rows:
    out.append("| %s | %.1f | %.1f | %.1f | %+.1f | %.2f | %.2f | %.2f | %d of %d | %.1f |" % (
        m, vd, vs, ef, ef - ef_x, ded["mean_mm"], des["mean_mm"], des["max_hausdorff_mm"], des["slices_with_model"], des["slices"], sec))
out.append("\nVolumes and EF at the experts' ED and ES phases (20 and 7). Wall time: the segmentation of the 20 phases (the peer: all its registrations and resamplings). "
           "Meshing took %.1f s. The peer starts from the experts' own ED label on the image grid; the models start from a coarse mesh of it.\n" % mesh_s)
os.makedirs(results, exist_ok=True)
open(os.path.join(results, "sunnybrook.md"), "w").write("\n".join(out) + "\n")
png = os.path.join(work, "proactive", "report", "contours_slice_05.png")
if os.path.exists(png):
    shutil.copy(png, os.path.join(results, "sunnybrook_slice05.png"))
print("\n".join(out))
EOF
