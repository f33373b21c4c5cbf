#!/usr/bin/env bash
# Builds proheart and runs the whole test suite.
#   scripts/test.sh              Release build in build/, all tests
#   scripts/test.sh --sanitize   ASan + UBSan build in build-sanitize/, all tests
# Extra arguments after the options go to ctest (e.g. -L image, -R Nifti).
set -euo pipefail
cd "$(dirname "$0")/.."

build=build
cmake_args=(-DCMAKE_BUILD_TYPE=Release)
if [ "${1:-}" = "--sanitize" ]; then
  shift
  build=build-sanitize
  cmake_args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DPROHEART_SANITIZE=ON -DPROHEART_PYTHON=OFF)  # no ASan runtime in python3
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:allocator_may_return_null=1  # a forged size makes libhdf5 malloc petabytes: NULL, as without ASan
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
fi

jobs=${PROHEART_JOBS:-2}
cmake -S . -B "$build" "${cmake_args[@]}" > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j"$jobs"
ctest --test-dir "$build" -j"$jobs" --output-on-failure --timeout 900 "$@"
# The Python module's tests (tests/python), for Debian's interpreter, when the module was built.
# The folder is given explicitly and always holds tests, so pytest's exit 5 (none collected)
# cannot pass for success: any non-zero status fails the script.
if compgen -G "$build/python/proheart*.so" > /dev/null; then
  PYTHONDONTWRITEBYTECODE=1 PYTHONPATH="$PWD/$build/python${PYTHONPATH:+:$PYTHONPATH}" /usr/bin/python3 -m pytest -q -p no:cacheprovider tests/python
else
  echo "test.sh: the Python module was not built (PROHEART_PYTHON=OFF): tests/python skipped"
fi
