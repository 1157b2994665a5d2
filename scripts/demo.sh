#!/usr/bin/env bash
# Sets up everything (Debian packages, Release build) and runs the main job on the built-in
# demo scene: pcl_spnerf_segment --demo OUT_DIR (default out/demo).
# Usage: bash scripts/demo.sh [OUT_DIR]   (from the repository root, as root on Debian 12)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j "$(nproc)" --target pcl_spnerf_segment
OUT=${1:-out/demo}
"$BUILD_DIR/apps/pcl_spnerf_segment" --demo "$OUT"
