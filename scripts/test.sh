#!/usr/bin/env bash
# Sets up everything (Debian packages, Release build) and runs the whole test suite with ctest.
# Usage: bash scripts/test.sh            (from the repository root, as root on Debian 12)
# Env:   BUILD_DIR (default build), JOBS (default nproc), CTEST_ARGS (extra ctest arguments)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j "$JOBS"
cd "$BUILD_DIR"
# OMP threads per test process: tests run two at a time on the 2-core machines.
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}
ctest --output-on-failure -j "$JOBS" ${CTEST_ARGS:-}
