#!/usr/bin/env bash
# Runs the ctest suite of the ASan+UBSan build (cmake --preset asan -> build-asan/) with the
# sanitizer options of this folder. Extra arguments go to ctest (e.g. -R 'Ply|Npy', -j 2).
# Env: BUILD_DIR (default <repo>/build-asan).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build-asan}
# detect_leaks: LeakSanitizer on; suppressions only for third-party libraries (lsan.supp).
# verify_asan_link_order=0: the install test builds the examples without -fsanitize against the
# sanitized library (its RUN lines then run with libasan preloaded, see LD_PRELOAD below).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=0:verify_asan_link_order=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$HERE/ubsan.supp}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$HERE/lsan.supp:print_suppressions=0}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}
cd "$BUILD_DIR"
# Tests labelled gl render through VTK and Mesa (llvmpipe) on an X display. That stack keeps
# per-process state it never frees (the X connection, driver objects) in modules it has
# unloaded by exit, so LeakSanitizer can neither attribute nor suppress those reports: the gl
# tests run with ASan and UBSan as everything else, with leak detection off.
rc=0
ctest --output-on-failure -j "${JOBS:-2}" -LE gl "$@" || rc=$?
ASAN_OPTIONS=${ASAN_OPTIONS/detect_leaks=1/detect_leaks=0} ctest --output-on-failure -j "${JOBS:-2}" -L gl "$@" || rc=$?
exit $rc
