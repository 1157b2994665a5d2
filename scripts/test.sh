#!/usr/bin/env bash
# Sets up everything (Debian packages, Release build) and runs the whole test suite with ctest.
# Usage: bash scripts/test.sh            (from the repository root, as root on Debian 12)
# Env:   BUILD_DIR (default build), JOBS (default nproc), CTEST_ARGS (extra ctest arguments)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
bash scripts/install_deps.sh
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j "$JOBS"
cd "$BUILD_DIR"
# OMP threads per test process: tests run two at a time on the 2-core machines.
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}
ctest --output-on-failure -j "$JOBS" ${CTEST_ARGS:-}
# Optional sanitizer / fuzzing stages (off by default; .ci/run turns both on with a subset):
#   SANITIZE=1   ASan+UBSan build (cmake --preset asan, build-asan/) and ctest under the options
#                of tests/sanitizer/; SANITIZE_TARGETS limits the build to those targets (and
#                the library), SANITIZE_REGEX the tests (ctest -R).
#   FUZZ_SECONDS=N  every libFuzzer target for N seconds (fuzz/run_all.sh N, clang build-fuzz/).
cd "$ROOT"
if [ "${SANITIZE:-0}" = 1 ]; then
  t0=$(date +%s)
  cmake --preset asan
  if [ -n "${SANITIZE_TARGETS:-}" ]; then
    # shellcheck disable=SC2086
    cmake --build build-asan -j "$JOBS" --target $SANITIZE_TARGETS
  else
    cmake --build build-asan -j "$JOBS"
  fi
  # Tests of targets not built show up as <target>_NOT_BUILT; with a target subset the app
  # tests (their apps are not built) are left out too.
  exclude='_NOT_BUILT$'
  [ -n "${SANITIZE_TARGETS:-}" ] && exclude='_NOT_BUILT$|^app_test_'
  bash tests/sanitizer/run_ctest.sh ${SANITIZE_REGEX:+-R "$SANITIZE_REGEX"} -E "$exclude"
  echo "sanitized stage: $(( $(date +%s) - t0 )) s"
fi
if [ -n "${FUZZ_SECONDS:-}" ]; then
  t0=$(date +%s)
  JOBS=$JOBS bash fuzz/run_all.sh "$FUZZ_SECONDS"
  echo "fuzz stage: $(( $(date +%s) - t0 )) s"
fi
