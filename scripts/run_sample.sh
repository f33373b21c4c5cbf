#!/bin/sh
# The README's main command: build proheart (Release, in build/) and mesh the sample image.
#   scripts/run_sample.sh            -> out/sample/heart.h5 (+ .xdmf), heart.vtu, heart_surface.vtp, heart_quality.json
set -eu
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target mesh-from-image
build/bin/mesh-from-image sample_data/static/labels.nii.gz --labels 1 --out out/sample "$@"
