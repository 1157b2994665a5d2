#!/usr/bin/env bash
# Counts the results of a test log over all stages and prints one closing line
# "N passed, N failed" (", N skipped" when any test was skipped):
#   - every ctest summary ("P% tests passed, F tests failed out of T"); tests that ctest lists
#     under "The following tests did not run" ((Skipped): a GTEST_SKIP, which ctest recognises by
#     the SKIP_REGULAR_EXPRESSION that tests/CMakeLists.txt sets on every gtest; (Disabled)) count
#     as skipped, not as passed;
#   - every row of fuzz/run_all.sh's table (the rows after its "target execs cov ..." header; a
#     target is one result): "ok" passes; anything else fails ("FAIL ...", and the unfinished
#     "not run yet" and "running (last stats line so far)").
# A failing command (RC != 0) whose log counts no failure adds one failed "stage" result, so a
# build error or a crashed stage never reads as all passed.
#   scripts/count_results.sh LOG [RC]
set -euo pipefail
log=$1
rc=${2:-0}
awk -v rc="$rc" '
  /tests passed, [0-9]+ tests? failed out of [0-9]+/ {
    for (i = 1; i <= NF; ++i) {
      if ($i == "failed" && $(i + 1) == "out") { f = $(i - 2); t = $(i + 3) }
    }
    total += t; failed += f; in_skip = 0; in_fuzz = 0; next
  }
  /^The following tests did not run:/ { in_skip = 1; next }
  in_skip && /\(Skipped\)|\(Disabled\)/ { skipped += 1; next }
  in_skip && !/^[ \t]+[0-9]+ - / { in_skip = 0 }
  /^target +execs +cov +ft +corpus +crashes +result/ { in_fuzz = 1; next }
  in_fuzz && /^fuzz_[A-Za-z0-9_]+ / {
    if ($NF == "ok") fuzz_ok += 1; else fuzz_fail += 1
    next
  }
  in_fuzz { in_fuzz = 0 }
  END {
    passed = total - failed - skipped + fuzz_ok
    failed += fuzz_fail
    if (rc != 0 && failed == 0) failed = 1
    line = passed " passed, " failed " failed"
    if (skipped > 0) line = line ", " skipped " skipped"
    print line
  }
' "$log"
