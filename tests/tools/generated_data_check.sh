#!/usr/bin/env bash
# Committed generated files are what their committed generators write: each generator below is
# run into a scratch file and compared with the committed output, byte for byte (a JSON output
# whose bytes differ may still pass when every number agrees to 1e-7: a last printed digit can
# depend on the machine's libm).
#   generated_data_check.sh SOURCE_DIR
set -uo pipefail
SRC=$1
cd "$SRC" || exit 1
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail=0
# generator | committed output
while read -r gen out; do
  [ -n "$gen" ] || continue
  if ! python3 "$gen" "$TMP/out" > "$TMP/log" 2>&1; then
    echo "FAIL $gen exited $?: $(tail -3 "$TMP/log")"; fail=1; continue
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
LIST
exit $fail
