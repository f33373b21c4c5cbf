# Sourced by the benchmark scripts: mesh_sample_heart BUILD OUT meshes the sample label image
# into the biventricular heart model exactly as scripts/run_sample.sh does (OUT/sample/heart.h5),
# and machine_line BUILD prints the machine, load, date and build line of a results table.
mesh_sample_heart() {
  local build="$1" out="$2" src
  src="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
  "$build/bin/mesh-from-image" "$src/sample_data/static/labels.nii.gz" --labels 1 \
    --atlas "$src/sample_data/atlas/atlas_zones.nii.gz" --out "$out/sample" >"$out/mesh.log" 2>&1 \
    || { cat "$out/mesh.log"; return 1; }
  tail -n 1 "$out/mesh.log" >&2
}
machine_line() {
  local build="$1" cpu
  cpu="$(lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -n 1)"
  echo "Machine: $cpu, $(nproc) cores (load average $(cut -d' ' -f1-3 /proc/loadavg) when this started); date $(date -u '+%Y-%m-%d %H:%M UTC'); build $(basename "$build") ($(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$build/CMakeCache.txt"))."
}
