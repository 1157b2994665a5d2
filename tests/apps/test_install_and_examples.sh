#!/usr/bin/env bash
# Installs the built tree into a temporary prefix, then builds every example of examples/
# as a standalone CMake project with find_package(pcl_spnerf) against that prefix, and runs
# each one that has a run line in its RUN file (or load_scene on the Replica sample).
set -euo pipefail
: "${BIN:?}" "${SRC:?}" "${SHARED:?}"
BUILD=$(dirname "$BIN")
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_install.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cmake --install "$BUILD" --prefix "$WORK/prefix" > "$WORK/install.log"
test -f "$WORK/prefix/lib/cmake/pcl_spnerf/pcl_spnerfConfig.cmake" || { echo "FAIL: no package config installed"; exit 1; }
test -f "$WORK/prefix/include/pcl/spnerf/io/dataset.h" || { echo "FAIL: headers not installed"; exit 1; }
for dir in "$SRC"/examples/*/; do
  name=$(basename "$dir")
  [ -f "$dir/CMakeLists.txt" ] || continue
  echo "== example $name"
  # The examples get the tree's own compile flags: a sanitized library (asan preset) and an
  # unsanitized program disagree on Eigen's heap (Eigen stops trusting malloc's alignment under
  # ASan), which shows as a bad free.
  cmake -S "$dir" -B "$WORK/ex_$name" -DCMAKE_PREFIX_PATH="$WORK/prefix" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS="${EXAMPLE_CXX_FLAGS:-}" -DCMAKE_EXE_LINKER_FLAGS="${EXAMPLE_LINK_FLAGS:-}" > "$WORK/cfg_$name.log" \
    || { cat "$WORK/cfg_$name.log"; echo "FAIL: configure $name"; exit 1; }
  cmake --build "$WORK/ex_$name" -j 2 > "$WORK/build_$name.log" || { tail -50 "$WORK/build_$name.log"; echo "FAIL: build $name"; exit 1; }
  if [ -f "$dir/RUN" ]; then
    # RUN holds one command line; $EX is the build folder, $SHARED the shared data, $OUT a temp dir.
    EX="$WORK/ex_$name" OUT="$WORK/out_$name" SHARED="$SHARED" SRC="$SRC" bash -c "mkdir -p \"\$OUT\" && $(cat "$dir/RUN")" \
      || { echo "FAIL: run $name"; exit 1; }
  fi
done
echo "OK: installed package found and every example built and ran"
