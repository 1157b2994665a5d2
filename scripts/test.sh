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
# Optional sanitizer / fuzzing stages (off by default; the lead decides how CI runs them):
#   SANITIZE=1   ASan+UBSan build of the suite (cmake --preset asan, build-asan/), ctest under
#                tests/sanitizer/ options; SANITIZE_REGEX limits it to a subset (ctest -R).
#   FUZZ_SECONDS=N  every libFuzzer target for N seconds (fuzz/run_all.sh N, clang build-fuzz/).
cd "$ROOT"
if [ "${SANITIZE:-0}" = 1 ]; then
  cmake --preset asan
  cmake --build build-asan -j "$JOBS"
  bash tests/sanitizer/run_ctest.sh ${SANITIZE_REGEX:+-R "$SANITIZE_REGEX"}
fi
if [ -n "${FUZZ_SECONDS:-}" ]; then
  JOBS=$JOBS bash fuzz/run_all.sh "$FUZZ_SECONDS"
fi
