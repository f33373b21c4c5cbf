#!/bin/sh
# The README's main command: build proheart (Release, in build/) and mesh the sample image into
# a heart model: surfaces tagged, AHA segments, the zones of the sample atlas (aligned to the
# mesh by moments + ICP), rule-based (LDRB) fibres.
#   scripts/run_sample.sh            -> out/sample/heart.h5 (+ .xdmf), heart.vtu, heart_surface.vtp, heart_quality.json
#   scripts/run_sample.sh --atlas-fibres sample_data/atlas/atlas_fibres.nii.gz   (fibres from the atlas)
set -eu
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target mesh-from-image
build/bin/mesh-from-image sample_data/static/labels.nii.gz --labels 1 --atlas sample_data/atlas/atlas_zones.nii.gz \
    --out out/sample "$@"
