#!/bin/sh
# Remakes sample_data/ with make-phantom (lib/phantom): a static biventricular cine-MRI-like
# image at 1.5 mm (with its exact surfaces), and a small 4D cine sequence with its ground truth
# (volumes, rotations, geometry per frame; surfaces left out to keep sample_data/ under 3 MB),
# and a synthetic atlas: another, smaller phantom heart (scripts/atlas_phantom.json) placed
# elsewhere and tilted, with the seed's seven zones and a known fibre field, at 2 mm.
#   scripts/make_sample_data.sh [BUILD_DIR]     (default: build)
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-"$here/build"}
tool="$build/bin/make-phantom"
[ -x "$tool" ] || { echo "make_sample_data.sh: $tool not found; build it first (cmake --build $build --target make-phantom)" >&2; exit 2; }
out="$here/sample_data"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# 1. Static ED frame, 1.5 mm isotropic, MRI-like, SNR 20, seed 1.
"$tool" --out "$tmp/static" --modality mri --static --time 0 --spacing 1.5 1.5 1.5 --snr 20 --seed 1 \
        --int16 --surface-edge 4 -q
# 2. 4D cine, 10 frames over 1000 ms, 3 x 3 x 8 mm slices, SNR 20, seed 2.
"$tool" --out "$tmp/cine" --modality mri --frames 10 --spacing 3 3 8 --snr 20 --seed 2 \
        --int16 --no-surfaces -q

# 3. Atlas: zones and fibres of another heart (its own shape, position and tilt), 2 mm voxels.
"$tool" --out "$tmp/atlas" --params "$here/scripts/atlas_phantom.json" --modality labels --static --time 0 \
        --spacing 2 2 2 --atlas --no-surfaces -q

rm -rf "$out/static" "$out/cine" "$out/atlas"
mkdir -p "$out"
mv "$tmp/static" "$out/static"
mv "$tmp/cine" "$out/cine"
mv "$tmp/atlas" "$out/atlas"
du -sh "$out"
