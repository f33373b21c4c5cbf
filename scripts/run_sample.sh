#!/bin/sh
# The README's main command: build proheart (Release, in build/) and run the whole path on
# sample_data/:
#   1. mesh-from-image: the end-diastolic label image -> the heart model out/sample/heart.h5
#      (surfaces tagged, AHA segments, the zones of the sample atlas aligned by moments + ICP,
#      rule-based LDRB fibres; + .xdmf, heart.vtu, heart_surface.vtp, heart_quality.json);
#   2. the same image meshed coarse (~6k tets) as the segmentation's model, out/seg-model/;
#   3. segment-sequence: the pro-active model through the 10-frame cine sequence -> out/seg/;
#   4. heart-report against the phantom's exact truth -> out/seg/report/report.html.
# Extra arguments go to the first mesh-from-image, e.g.
#   scripts/run_sample.sh --atlas-fibres sample_data/atlas/atlas_fibres.nii.gz   (fibres from the atlas)
set -eu
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target mesh-from-image segment-sequence heart-report
build/bin/mesh-from-image sample_data/static/labels.nii.gz --labels 1 --atlas sample_data/atlas/atlas_zones.nii.gz \
    --out out/sample "$@"
build/bin/mesh-from-image sample_data/static/labels.nii.gz --labels 1 --cell-size 7 --facet-size 6 \
    --facet-distance 1 --decimate-faces 3000 --out out/seg-model -q
build/bin/segment-sequence out/seg-model/heart.h5 sample_data/cine/image.nii.gz -o out/seg
build/bin/heart-report out/seg-model/heart.h5 out/seg/series.h5 -o out/seg/report \
    --truth sample_data/cine/truth.json
echo "report: out/seg/report/report.html"
