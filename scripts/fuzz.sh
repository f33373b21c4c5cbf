#!/usr/bin/env bash
# Fuzzes every reader (fuzz/, libFuzzer + ASan + UBSan, Debian's clang) for a fixed time each,
# starting from the committed seed corpora (fuzz/corpus/<target>/), and prints per target the
# executions, the corpus reached and the findings. A finding (crash, leak, timeout, out of
# memory) is kept under build-fuzz/findings/<target>/ and makes the script exit 1.
#   scripts/fuzz.sh [--seconds S] [--corpus] [TARGET...]
#     --seconds S   time per target (default 60)
#     --corpus      rewrite the seed corpora with proheart's writers first (then commit them)
#     TARGET        nifti metaimage image_h5 dicom contours obj ply stl vtp vtu medit heart_model
#                   time_series scene (default: all)
# Not part of CI (14 targets x 60 s); run it after changing a reader.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=60
corpus=0
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --corpus) corpus=1; shift ;;
    *) targets+=("$1"); shift ;;
  esac
done
[ ${#targets[@]} -gt 0 ] || targets=(nifti metaimage image_h5 dicom contours obj ply stl vtp vtu medit heart_model time_series scene)

build=build-fuzz
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cc=$(command -v clang || command -v clang-14) cxx=$(command -v clang++ || command -v clang++-14)
CC="$cc" CXX="$cxx" cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPROHEART_FUZZ=ON \
  -DPROHEART_BUILD_TESTS=OFF -DPROHEART_PYTHON=OFF "${launcher[@]}" > "$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
build_targets=()
for t in "${targets[@]}"; do build_targets+=("fuzz_$t"); done
[ $corpus = 1 ] && build_targets+=(fuzz_make_corpus)
cmake --build "$build" -j"${PROHEART_JOBS:-2}" --target "${build_targets[@]}"
if [ $corpus = 1 ]; then
  ASAN_OPTIONS=detect_leaks=0 "$build/bin/fuzz_make_corpus" fuzz/corpus
  rm -f fuzz/corpus/*/*.xdmf  # the writers put the XDMF beside each .h5; the targets read the .h5
  /usr/bin/python3 fuzz/make_dicom_seed.py fuzz/corpus/dicom/mr_4x4.dcm
fi

# allocator_may_return_null: a huge malloc inside libhdf5 (a forged size in its metadata cache)
# returns NULL as it does without ASan, which libhdf5 handles, instead of ending the process.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:symbolize=1:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# The HDF5 and DICOM reads run first in a checking child (lib/core/hdf5.h); a file that makes
# libhdf5 loop is cut at this limit (60 s by default) and is an InputError, not a finding.
export PROHEART_HDF5_CHECK_SECONDS=2
status=0
printf '%-12s %10s %8s %8s  %s\n' target executions corpus findings "first finding"
for t in "${targets[@]}"; do
  work="$build/work/$t" findings="$build/findings/$t"
  rm -rf "$work" "$findings"
  mkdir -p "$work" "$findings"
  cp -r "fuzz/corpus/$t/." "$work/"
  log="$build/findings/$t.log"
  # -malloc_limit_mb high: libFuzzer's malloc hook also runs in the HDF5/DICOM checking child,
  # where a forged size must reach malloc (NULL, an InputError) as in the tools, not end the run.
  "$build/bin/fuzz_$t" "$work" -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=1000000 \
    -timeout=10 -print_final_stats=1 -artifact_prefix="$findings/" > "$log" 2>&1 || true
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  found=$(find "$findings" -type f | wc -l)
  first=$(find "$findings" -type f | head -n 1)
  printf '%-12s %10s %8s %8s  %s\n' "$t" "${runs:-?}" "$(find "$work" -type f | wc -l)" "$found" "${first:-}"
  [ "$found" = 0 ] || status=1
done
exit $status
