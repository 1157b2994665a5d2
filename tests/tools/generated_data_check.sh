#!/usr/bin/env bash
# Committed generated files are what their committed generators write: each generator below is
# run into a scratch file and compared with the committed output, byte for byte (a JSON output
# whose bytes differ may still pass when every number agrees to 1e-7: a last printed digit can
# depend on the machine's libm). A generator that exits 77 cannot reproduce its output here (the
# Unicode tables need Python's unicodedata 14.0.0): reported as skipped, and the check exits 77
# (ctest: skipped) when nothing failed.
#   generated_data_check.sh SOURCE_DIR
set -uo pipefail
SRC=$1
cd "$SRC" || exit 1
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail=0
skipped=0
# generator | committed output
while read -r gen out; do
  [ -n "$gen" ] || continue
  python3 "$gen" "$TMP/out" > "$TMP/log" 2>&1
  rc=$?
  if [ $rc -eq 77 ]; then
    echo "skip $out: $(tail -1 "$TMP/log")"; skipped=1; continue
  elif [ $rc -ne 0 ]; then
    echo "FAIL $gen exited $rc: $(tail -3 "$TMP/log")"; fail=1; continue
  fi
  if cmp -s "$TMP/out" "$out"; then
    echo "ok   $out = python3 $gen"
  elif [ "${out##*.}" = json ] && python3 - "$TMP/out" "$out" <<'PY'
import json, sys
def same(a, b):
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return abs(a - b) <= 1e-7 * max(1.0, abs(a), abs(b))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return a == b
sys.exit(0 if same(json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))) else 1)
PY
  then
    echo "ok   $out = python3 $gen (numbers within 1e-7, bytes differ)"
  else
    echo "FAIL $out differs from what python3 $gen writes"; fail=1
  fi
done <<'LIST'
tests/tools/simulated_v1_reference.py tests/data/simulated_v1_reference.json
scripts/make_text_tables.py pcl_spnerf/src/clip/text_tables.inc
tests/tools/text_reference_cases.py tests/data/text_reference_cases.json
LIST
[ $fail -eq 0 ] && [ $skipped -eq 1 ] && exit 77
exit $fail
