#!/usr/bin/env bash
# Installs every build/test dependency of pcl_spnerf from Debian 12 (bookworm) packages.
# Idempotent: packages already present are skipped by apt. Needs root (or sudo).
set -euo pipefail

PACKAGES=(
  # toolchain
  ca-certificates git build-essential g++ cmake ninja-build pkg-config
  # core libraries (design card)
  libpcl-dev libvtk9-dev libeigen3-dev libflann-dev libomp-dev
  # OpenBLAS (OpenMP build: single-threaded inside our OpenMP teams) for the float GEMMs of the
  # CLIP encoders and field MLPs; runtime CPU dispatch, so the build stays portable
  libopenblas-openmp-dev
  # VTK 9.1 on Debian references VTK::mpi: find_package(MPI) needs the MPI dev files
  libopenmpi-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # small helpers
  nlohmann-json3-dev libstb-dev libre2-dev libcli11-dev zlib1g-dev
  # headless VTK rendering (pcl::spnerf::viz, pcl_spnerf_view): an X server and Mesa's
  # software OpenGL (llvmpipe), which --no-install-recommends would otherwise leave out
  xvfb xauth libgl1-mesa-dri libglx-mesa0
  # datasets (pcl_spnerf_batch, doc/datasets.md): GNU parallel for local runs; Slurm and munge for
  # the single-node cluster that tests/apps/test_batch_app.sh starts on localhost
  parallel slurm-wlm munge
  # python3 only for the small JSON checks in the test scripts
  python3
  # fuzzing (fuzz/, PCL_SPNERF_BUILD_FUZZERS, cmake --preset fuzz): clang + libFuzzer runtime
  clang clang-14 libclang-rt-14-dev libomp-14-dev
  # the format check (tests/tools/format_check.sh, ctest format_check) against .clang-format
  clang-format
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -y
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
