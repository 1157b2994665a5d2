#!/usr/bin/env bash
# scripts/count_results.sh on hand-made logs (ctest summaries with skipped, disabled and failed
# tests, several stages, fuzz/run_all.sh tables with finished, failed and unfinished rows, a
# failed build), and that every discovered gtest carries the SKIP_REGULAR_EXPRESSION that makes
# ctest report a GTEST_SKIP as skipped.
#   count_results_check.sh SOURCE_DIR [BUILD_DIR]
set -uo pipefail
SRC=$1
BUILD=${2:-}
COUNT="$SRC/scripts/count_results.sh"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail=0
expect () { # name expected log rc
  local got
  got=$(bash "$COUNT" "$3" "$4" 2>&1)
  if [ "$got" = "$2" ]; then echo "ok   $1: $got"; else echo "FAIL $1: got '$got', expected '$2'"; fail=1; fi
}

# ctest's own output for 4 gtests: one passes, one calls GTEST_SKIP, one fails, one passes.
cat > "$TMP/skip.log" <<'LOG'
Test project /tmp/skiptest/b
    Start 1: A.Pass
1/4 Test #1: A.Pass ...........................   Passed    0.01 sec
    Start 2: A.Skip
2/4 Test #2: A.Skip ...........................***Skipped   0.02 sec
    Start 3: A.Fail
3/4 Test #3: A.Fail ...........................***Failed    0.02 sec
    Start 4: shell_skip
4/4 Test #4: shell_skip .......................   Passed    0.01 sec

75% tests passed, 1 tests failed out of 4

Total Test time (real) =   0.08 sec

The following tests did not run:
	  2 - A.Skip (Skipped)

The following tests FAILED:
	  3 - A.Fail (Failed)
Errors while running CTest
LOG
expect "a skipped gtest is skipped, not passed" "2 passed, 1 failed, 1 skipped" "$TMP/skip.log" 8

# Release suite, sanitized stage (one skipped, one disabled), then the fuzz table.
cat > "$TMP/stages.log" <<'LOG'
100% tests passed, 0 tests failed out of 250

Total Test time (real) = 600.00 sec
100% tests passed, 0 tests failed out of 12

Total Test time (real) =  60.00 sec

The following tests did not run:
	 40 - viz.Snapshot (Skipped)
	 41 - viz.Window (Disabled)
sanitized stage: 900 s
target                              execs      cov       ft   corpus  crashes  result
fuzz_ply                             1234      100      200       10        0  ok
fuzz_npy                             1000       90      180        9        1  FAIL (rc 1; ERROR: AddressSanitizer: heap-buffer-overflow)
fuzz_labels                   not run yet
fuzz_safetensors                      555       80      100        7        0  running (last stats line so far)
fuzz_trajectory                         ?        ?        ?        ?        0  ok
logs: /tmp/w/logs/  artifacts: /tmp/w/artifacts/
fuzz stage: 60 s
LOG
expect "stages summed; fuzz: ok passes, FAIL / not run yet / running fail" "262 passed, 3 failed, 2 skipped" \
  "$TMP/stages.log" 1

# Only unfinished fuzz rows: still failures.
cat > "$TMP/unfinished.log" <<'LOG'
100% tests passed, 0 tests failed out of 3
target                              execs      cov       ft   corpus  crashes  result
fuzz_ply                      not run yet
fuzz_npy                      not run yet
logs: /tmp/w/logs/  artifacts: /tmp/w/artifacts/
LOG
expect "fuzz rows not run yet count as failed" "3 passed, 2 failed" "$TMP/unfinished.log" 0

# A line starting with fuzz_ outside the table is not a result.
printf '100%% tests passed, 0 tests failed out of 3\nfuzz_ply 12 built\n' > "$TMP/notable.log"
expect "fuzz_ lines outside the table are not counted" "3 passed, 0 failed" "$TMP/notable.log" 0

# A build that failed before any test ran.
printf 'CMake Error at CMakeLists.txt:1\n' > "$TMP/build.log"
expect "a failed stage without results counts one failure" "0 passed, 1 failed" "$TMP/build.log" 2
expect "a clean log" "250 passed, 0 failed" <(head -1 "$TMP/stages.log") 0

# The build's gtests carry the skip expression (ctest reports GTEST_SKIP as Skipped).
if [ -n "$BUILD" ]; then
  if (cd "$BUILD" && ctest --show-only=json-v1) > "$TMP/tests.json" 2> "$TMP/ctest.err" &&
     python3 - "$TMP/tests.json" <<'PY'
import json, sys
tests = json.load(open(sys.argv[1]))["tests"]
gtests = [t for t in tests if any("--gtest_filter=" in str(a) for a in t.get("command", []))]
def skip_re(t):
    return [p["value"] for p in t.get("properties", []) if p["name"] == "SKIP_REGULAR_EXPRESSION"]
missing = [t["name"] for t in gtests if not any("SKIPPED" in str(v) for v in skip_re(t))]
print("%d gtests, %d without SKIP_REGULAR_EXPRESSION %s" % (len(gtests), len(missing), missing[:3]))
sys.exit(0 if gtests and not missing else 1)
PY
  then echo "ok   every discovered gtest has SKIP_REGULAR_EXPRESSION"
  else echo "FAIL discovered gtests without SKIP_REGULAR_EXPRESSION ($(head -3 "$TMP/ctest.err"))"; fail=1; fi
fi
exit $fail
