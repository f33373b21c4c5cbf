#!/bin/bash
# Segmentation benchmark (issue 11): passive vs pro-active vs model-only on phantom sequences
# with known truth. For each sequence: make-phantom renders it (and its ED label image), the
# model is meshed coarsely from the ED labels by mesh-from-image, segment-sequence runs each
# model, heart-report --truth measures it against the phantom's exact truth. Writes
# scripts/bench/results/segment.md (+ segment.csv): EF, ES volume, largest frame volume and peak
# twist errors, and the wall time of each segmentation.
#   Usage: scripts/bench/bench_segment.sh [BUILD_DIR]      (default: build)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="${1:-$src/build}"
cmake --build "$build" --target make-phantom mesh-from-image segment-sequence heart-report -j2 >/dev/null
bin="$build/bin"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
source "$here/sample_heart.sh"
machine="$(machine_line "$build")"
mesh_args="--cell-size 7 --facet-size 6 --facet-distance 1 --decimate-faces 3000"
echo '{"long_axis": [0.35, 0.25, 0.9], "rv_direction": [0.9, -0.3, 0.2], "center_mm": [10, -20, 5]}' >"$work/oblique.json"
echo '{"lv_ef": 0.4, "rv_ef": 0.4}' >"$work/ef40.json"

# name | make-phantom options of the sequence | phantom parameters (or none) | mesh-from-image
# options (or the coarse default above)
cases=(
  "cine-mri-8mm|--modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 3|"
  "cine-mri-8mm-20f|--modality mri --spacing 1.5 1.5 8 --frames 20 --snr 25 --seed 3|"
  "mri-2mm-clean|--modality mri --spacing 2 2 2 --frames 10 --snr 0|"
  "mri-2mm-snr5|--modality mri --spacing 2 2 2 --frames 10 --snr 5 --seed 4|"
  "mri-2mm-snr3|--modality mri --spacing 2 2 2 --frames 10 --snr 3 --seed 5|"
  "spect-4.5mm|--modality spect --spacing 4.5 4.5 4.5 --frames 10|"
  "oblique-mri|--modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 6|$work/oblique.json"
  "cine-mri-8mm-ef40|--modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 7|$work/ef40.json"
  "cine-mri-8mm-fine-mesh|--modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 3||--cell-size 3"
)
csv="$work/segment.csv"
echo "sequence,model,frames,tets,wall_s,ef_true,ef,ef_error,esv_error_ml,max_volume_error_ml,peak_twist_error_deg,status" >"$csv"
for c in "${cases[@]}"; do
  IFS='|' read -r name opts params case_mesh <<<"$c"
  d="$work/$name"
  pp=()
  [ -n "$params" ] && pp=(--params "$params")
  # shellcheck disable=SC2086
  "$bin/make-phantom" --out "$d/seq" $opts "${pp[@]}" --no-surfaces -q >/dev/null
  "$bin/make-phantom" --out "$d/ed" --modality labels --static --spacing 2 2 2 "${pp[@]}" --no-surfaces -q >/dev/null
  # shellcheck disable=SC2086
  "$bin/mesh-from-image" "$d/ed/labels.nii.gz" --labels 1 ${case_mesh:-$mesh_args} --out "$d/m" -q >/dev/null
  for model in passive proactive model-only; do
    out="$d/$model"
    if "$bin/segment-sequence" "$d/m/heart.h5" "$d/seq/image.nii.gz" -o "$out" --model "$model" --no-surfaces -q \
         >"$d/$model.log" 2>&1 &&
       "$bin/heart-report" "$d/m/heart.h5" "$out/series.h5" -o "$out/report" --truth "$d/seq/truth.json" -q \
         >>"$d/$model.log" 2>&1; then
      status=ok
    else
      status="failed: $(tail -n 1 "$d/$model.log" | tr ',' ';' | cut -c1-120)"
    fi
    /usr/bin/python3 - "$name" "$model" "$out" "$status" >>"$csv" <<'PY'
import json, sys
name, model, out, status = sys.argv[1:5]
try:
    s = json.load(open(out + "/summary.json"))
    t = json.load(open(out + "/report/report.json"))["truth_comparison"]
    row = [name, model, s["frames"], s["tets"], "%.2f" % (s["wall_ms"] / 1000),
           "%.1f" % t["lv_ef_percent"]["truth"], "%.1f" % t["lv_ef_percent"]["measured"],
           "%+.1f" % t["lv_ef_percent"]["error"], "%+.1f" % t["lv_esv_ml"]["error"],
           "%.1f" % t["lv_volume_max_abs_error_ml"], "%+.1f" % t["peak_twist_deg"]["error"], status]
except Exception as e:  # a failed run: its status says why
    row = [name, model, "", "", "", "", "", "", "", "", "", status]
print(",".join(str(x) for x in row))
PY
    echo "$name $model: $status" >&2
  done
done
mkdir -p "$here/results"
cp "$csv" "$here/results/segment.csv"
/usr/bin/python3 - "$csv" "$here/results/segment.md" "$machine" "$mesh_args" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
with open(sys.argv[2], "w") as f:
    f.write("# Segmentation of phantom sequences: passive vs pro-active vs model-only\n\n")
    f.write("Written by `scripts/bench/bench_segment.sh`. %s\n\n" % sys.argv[3])
    f.write("Each sequence is rendered by `make-phantom` (one 1000 ms cycle, ED at frame 0, true ES at "
            "370 ms); the model is meshed from the phantom's 2 mm ED label image by `mesh-from-image %s`; "
            "`segment-sequence` runs with its defaults (image-force stiffness 20 kPa/mm, sigma0 60 kPa, "
            "dt 2 ms); errors are `heart-report --truth`'s against the phantom's exact truth (measured - "
            "true; EF over the frames, ESV at the smallest-volume frame, the largest per-frame LV volume "
            "error, peak twist of the epicardium). The ED model's own LV volume is about 5 mL below the "
            "truth (meshing of the 2 mm labels); every volume error includes it. `oblique-mri`: the heart's "
            "long axis tilted (0.35, 0.25, 0.9) in the scanner frame; `cine-mri-8mm-ef40`: the same anatomy "
            "ejecting 40 %% (LV and RV), below the model's own 60 %%; `cine-mri-8mm-fine-mesh`: the model meshed "
            "with mesh-from-image's defaults (about 35k tets) instead of the coarse settings. Times are wall times on a shared "
            "machine (see the load above).\n\n" % sys.argv[4])
    f.write("| sequence | model | frames | tets | time (s) | EF true (%) | EF (%) | EF error (points) | "
            "ESV error (mL) | max volume error (mL) | peak twist error (deg) | status |\n")
    f.write("|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        f.write("| " + " | ".join(r[k] for k in ["sequence", "model", "frames", "tets", "wall_s", "ef_true", "ef",
                                                  "ef_error", "esv_error_ml", "max_volume_error_ml",
                                                  "peak_twist_error_deg", "status"]) + " |\n")
PY
echo "wrote $here/results/segment.md"
