#!/bin/bash
# Segmentation benchmark (issue 11): passive vs pro-active vs model-only on phantom sequences
# with known truth. For each sequence: make-phantom renders it (and its ED label image), the
# model is meshed coarsely from the ED labels by mesh-from-image, segment-sequence runs each
# model, heart-report --truth measures it against the phantom's exact truth. Writes
# scripts/bench/results/segment.md (+ segment.csv): EF, ES volume, largest frame volume and peak
# twist errors, the ES endocardial surface error and the wall time of each segmentation.
# The peer, in the same run on the same input: elastix (Debian package) propagating the ED LV-blood
# labels through the sequence by frame-to-frame B-spline registration (bench_elastix.py); its
# table gives its errors and time beside pro-active's and passive's.
#   Usage: scripts/bench/bench_segment.sh [BUILD_DIR] [--cases NAME,NAME,...] [--no-peer]
#          (default build: build; default cases: all)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="$src/build"
only=""
peer=1
while [ $# -gt 0 ]; do
  case "$1" in
    --cases) only=",$2,"; shift 2 ;;
    --no-peer) peer=0; shift ;;
    *) build="$(cd "$1" && pwd)"; shift ;;
  esac
done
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
# options (or the coarse default above) | "nopeer" when the peer already ran on the same sequence
cases=(
  "cine-mri-8mm|--modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 3|"
  "cine-mri-8mm-20f|--modality mri --spacing 1.5 1.5 8 --frames 20 --snr 25 --seed 3|"
  "mri-2mm-clean|--modality mri --spacing 2 2 2 --frames 10 --snr 0|"
  "mri-2mm-snr5|--modality mri --spacing 2 2 2 --frames 10 --snr 5 --seed 4|"
  "mri-2mm-snr3|--modality mri --spacing 2 2 2 --frames 10 --snr 3 --seed 5|"
  "spect-4.5mm|--modality spect --spacing 4.5 4.5 4.5 --frames 10|"
  "oblique-mri|--modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 6|$work/oblique.json"
  "cine-mri-8mm-ef40|--modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 7|$work/ef40.json"
  "cine-mri-8mm-fine-mesh|--modality mri --spacing 1.5 1.5 8 --frames 10 --snr 25 --seed 3||--cell-size 3|nopeer"
)
csv="$work/segment.csv"
echo "sequence,model,frames,tets,wall_s,ef_true,ef,ef_error,esv_error_ml,max_volume_error_ml,peak_twist_error_deg,es_surface_error_mm,es_lv_mean_mm,es_lv_p95_mm,es_lv_hausdorff_mm,es_lv_dice,min_lv_dice,report_s,status" >"$csv"
pcsv="$work/segment_elastix.csv"
echo "sequence,frames,voxels,wall_s,ef_true,ef,ef_error,esv_error_ml,max_volume_error_ml,es_surface_error_mm,ed_surface_error_mm,status" >"$pcsv"
for c in "${cases[@]}"; do
  IFS='|' read -r name opts params case_mesh case_peer <<<"$c"
  [ -n "$only" ] && [[ "$only" != *",$name,"* ]] && continue
  d="$work/$name"
  pp=()
  [ -n "$params" ] && pp=(--params "$params")
  # the sequence with its labels (frame 0: the peer's ED segmentation) and its true surfaces
  # shellcheck disable=SC2086
  "$bin/make-phantom" --out "$d/seq" $opts "${pp[@]}" -q >/dev/null
  "$bin/make-phantom" --out "$d/ed" --modality labels --static --spacing 2 2 2 "${pp[@]}" --no-surfaces -q >/dev/null
  # shellcheck disable=SC2086
  "$bin/mesh-from-image" "$d/ed/labels.nii.gz" --labels 1 ${case_mesh:-$mesh_args} --out "$d/m" -q >/dev/null
  for model in passive proactive model-only; do
    out="$d/$model"
    report_s=""
    if "$bin/segment-sequence" "$d/m/heart.h5" "$d/seq/image.nii.gz" -o "$out" --model "$model" -q \
         >"$d/$model.log" 2>&1 &&
       t0=$(date +%s.%N) &&
       "$bin/heart-report" "$d/m/heart.h5" "$out/series.h5" -o "$out/report" --truth "$d/seq/truth.json" -q \
         >>"$d/$model.log" 2>&1; then
      status=ok
      report_s=$(echo "$(date +%s.%N) - $t0" | bc)
    else
      status="failed: $(tail -n 1 "$d/$model.log" | tr ',' ';' | cut -c1-120)"
    fi
    /usr/bin/python3 - "$name" "$model" "$out" "$status" "$d/seq" "$here" "$report_s" >>"$csv" <<'PY'
import json, sys
name, model, out, status, seq, here, report_s = sys.argv[1:8]
sys.path.insert(0, here)
try:
    s = json.load(open(out + "/summary.json"))
    t = json.load(open(out + "/report/report.json"))["truth_comparison"]
    row = [name, model, s["frames"], s["tets"], "%.2f" % (s["wall_ms"] / 1000),
           "%.1f" % t["lv_ef_percent"]["truth"], "%.1f" % t["lv_ef_percent"]["measured"],
           "%+.1f" % t["lv_ef_percent"]["error"], "%+.1f" % t["lv_esv_ml"]["error"],
           "%.1f" % t["lv_volume_max_abs_error_ml"], "%+.1f" % t["peak_twist_deg"]["error"]]
    try:  # mean distance from the true ES endocardium's vertices to the model's ES lv_endo
        import bench_elastix
        tr = json.load(open(seq + "/truth.json"))
        es = tr["summary"]["es_frame"]
        row.append("%.2f" % bench_elastix.mesh_surface_error(
            "%s/surfaces/frame_%03d_lv_endo.vtp" % (out, es), seq + "/" + tr["frames"][es]["surfaces"]["lv_endo"]))
    except Exception as e:
        row.append("")
    # heart-report --truth's per-frame comparison (report.json truth_frames): at the truth's ES
    # frame the symmetric mean / p95 / Hausdorff distance between the model's lv_endo and the true
    # one, the LV Dice; and the smallest LV Dice over the frames.
    tf = json.load(open(out + "/report/report.json"))["truth_frames"]
    es = tf["es"]
    row += ["%.2f" % es["lv_endo"]["mean_mm"], "%.2f" % es["lv_endo"]["p95_mm"], "%.2f" % es["lv_endo"]["hausdorff_mm"],
            "%.3f" % es["lv_dice"], "%.3f" % min(f["lv_dice"] for f in tf["frames"]),
            "%.1f" % float(report_s) if report_s else ""]
    row.append(status)
except Exception as e:  # a failed run: its status says why
    row = [name, model] + [""] * 16 + [status]
print(",".join(str(x) for x in row))
PY
    echo "$name $model: $status" >&2
  done
  if [ "$peer" = 1 ] && [ "$case_peer" != nopeer ]; then
    /usr/bin/python3 "$here/bench_elastix.py" "$d/seq" "$d/seq/labels.nii.gz" "$d/elastix" >"$d/elastix.log" 2>&1 || true
    /usr/bin/python3 - "$name" "$d/elastix/elastix.json" >>"$pcsv" <<'PY'
import json, sys
name, path = sys.argv[1:3]
try:
    r = json.load(open(path))
except Exception as e:
    r = {"status": "failed: no result (%s)" % str(e).replace(",", ";")[:100]}
f = lambda k, fmt: (fmt % r[k]) if k in r else ""
print(",".join([name, f("frames", "%d"), f("voxels", "%d"), f("wall_s", "%.1f"), f("ef_true_percent", "%.1f"),
                f("ef_percent", "%.1f"), f("ef_error_points", "%+.1f"), f("esv_error_ml", "%+.1f"),
                f("max_volume_error_ml", "%.1f"), f("es_surface_error_mm", "%.2f"),
                f("ed_surface_error_mm", "%.2f"), r["status"]]))
PY
    echo "$name elastix: $(tail -n 1 "$pcsv" | rev | cut -d, -f1 | rev)" >&2
  fi
done
mkdir -p "$here/results"
cp "$csv" "$here/results/segment.csv"
cp "$pcsv" "$here/results/segment_elastix.csv"
/usr/bin/python3 - "$csv" "$here/results/segment.md" "$machine" "$mesh_args" "$pcsv" "${only:-all}" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
peer = list(csv.DictReader(open(sys.argv[5])))
subset = sys.argv[6]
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
            "machine (see the load above). ES surface error: mean distance (mm) from the vertices of the phantom's "
            "true ES LV endocardium to the model's ES `lv_endo` surface (as the peer's below). ES LV mean / p95 / "
            "Hausdorff: `heart-report --truth`'s per-frame comparison at the truth's ES frame, symmetric between the "
            "model's `lv_endo` and the phantom's exact one (mean of both directed means, larger directed 95th "
            "percentile and maximum); ES LV Dice: the model's LV cavity closed by its base against the true cavity "
            "(0.5 mm columns); min LV Dice: the smallest over the frames; report time: the wall time of "
            "`heart-report --truth` (its per-frame comparison included).%s\n\n"
            % (sys.argv[4], "" if subset == "all" else " Cases run: %s (a subset, `--cases`)." % subset.strip(",")))
    f.write("| sequence | model | frames | tets | time (s) | EF true (%) | EF (%) | EF error (points) | "
            "ESV error (mL) | max volume error (mL) | peak twist error (deg) | ES surface error (mm) | "
            "ES LV mean / p95 / Hausdorff (mm) | ES LV Dice | min LV Dice | report time (s) | status |\n")
    f.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        r["es_lv"] = " / ".join([r["es_lv_mean_mm"], r["es_lv_p95_mm"], r["es_lv_hausdorff_mm"]]) if r["es_lv_mean_mm"] else ""
        f.write("| " + " | ".join(r[k] for k in ["sequence", "model", "frames", "tets", "wall_s", "ef_true", "ef",
                                                  "ef_error", "esv_error_ml", "max_volume_error_ml",
                                                  "peak_twist_error_deg", "es_surface_error_mm", "es_lv", "es_lv_dice",
                                                  "min_lv_dice", "report_s", "status"]) + " |\n")
    if not peer:
        sys.exit(0)
    f.write("\n## elastix propagation (peer)\n\n")
    f.write("Same run, same input sequences. elastix 5.0.1 (Debian) registers each frame k+1 (fixed) to frame k "
            "(moving): B-spline, final grid 12 mm, AdvancedMeanSquares, adaptive stochastic gradient descent, "
            "3 resolutions (smoothing pyramid 4/2/1 in-plane, 1 through-plane), 300 iterations, 5000 random "
            "samples, 2 threads (parameter file in `bench_elastix.py`). The phantom's own ED label image on the "
            "sequence's grid (LV blood, label 2) is resampled once per frame by transformix through the "
            "composed chain of transforms as a float mask (linear); LV volume = sum of the mask x voxel volume. "
            "ES surface error: mean distance (mm) from the vertices of the true ES LV endocardium to the 0.5 "
            "level of the propagated mask (upsampled to 1 mm); the ED row shows the floor of this measure on "
            "the unpropagated ED labels. Note that elastix starts from the exact ED labels on the image grid, "
            "while the models start from a mesh of the 2 mm ED labels (about 5 mL below the truth). Time: "
            "splitting, all registrations and transformix runs (wall). The `cine-mri-8mm-fine-mesh` "
            "sequence is `cine-mri-8mm`'s; the peer is not rerun on it.\n\n")
    f.write("| sequence | frames | elastix time (s) | proactive time (s) | time ratio elastix/proactive | "
            "EF true (%) | elastix EF (%) | EF error (points): elastix / proactive / passive | "
            "ESV error (mL): elastix / proactive / passive | elastix max volume error (mL) | "
            "ES surface error (mm): elastix / proactive / passive | elastix ED surface error (mm) | status |\n")
    f.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    by = {(r["sequence"], r["model"]): r for r in rows}
    for p in peer:
        pro = by.get((p["sequence"], "proactive"), {})
        pas = by.get((p["sequence"], "passive"), {})
        try:
            ratio = "%.1f" % (float(p["wall_s"]) / float(pro["wall_s"]))
        except (KeyError, ValueError, ZeroDivisionError):
            ratio = ""
        three = lambda k, pk: " / ".join([p.get(pk, "") or "-", pro.get(k, "") or "-", pas.get(k, "") or "-"])
        f.write("| " + " | ".join([p["sequence"], p["frames"], p["wall_s"], pro.get("wall_s", ""), ratio,
                                   p["ef_true"], p["ef"], three("ef_error", "ef_error"),
                                   three("esv_error_ml", "esv_error_ml"), p["max_volume_error_ml"],
                                   three("es_surface_error_mm", "es_surface_error_mm"),
                                   p["ed_surface_error_mm"], p["status"]]) + " |\n")
PY
echo "wrote $here/results/segment.md"
