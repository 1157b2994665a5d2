#!/usr/bin/env bash
# Shell test of pcl_spnerf_eval: fixture case 1 (both protocols) against expected.json,
# the OpenNeRF error case, and bad inputs (exit 2, no JSON written).
# Env: BIN (apps build dir), SHARED (../shared).
set -u
BIN=${BIN:?BIN not set}
SHARED=${SHARED:?SHARED not set}
APP="$BIN/pcl_spnerf_eval"
FIX="$SHARED/fixtures/metrics"
LABELS="$SHARED/data/replica_labels"
TMP=$(mktemp -d "${TMPDIR:-/tmp}/test_eval_app.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
fail=0
check() { # name, condition result
  if [ "$2" -eq 0 ]; then echo "ok   $1"; else echo "FAIL $1"; fail=1; fi
}

C1="$FIX/case1_all_classes_present"

# 1. OpenNeRF protocol on raw ids, pooled over two scenes, with names and splits.
"$APP" --gt "$C1/gt_raw_sceneA.txt" --pred "$C1/pred_sceneA.txt" \
       --gt "$C1/gt_raw_sceneB.txt" --pred "$C1/pred_sceneB.txt" \
       --num-classes 51 --raw-ids "$LABELS/replica_classes.json" \
       --class-names "$LABELS/replica_class_id_to_names.txt" \
       --split "$LABELS/replica_classes.json" --protocol opennerf \
       --json "$TMP/c1_opennerf.json" > "$TMP/c1_opennerf.out"
check "case1 opennerf exit 0" $?
grep -q "^wall " "$TMP/c1_opennerf.out"; check "case1 table has class names" $?
python3 - "$TMP/c1_opennerf.json" "$C1/expected.json" opennerf <<'EOF'
import json, math, sys
out = json.load(open(sys.argv[1])); exp = json.load(open(sys.argv[2]))[sys.argv[3]]
tol = 1e-12
assert out["status"] == "ok", out["status"]
assert abs(out["miou"] - exp["mIoU"]) <= tol, (out["miou"], exp["mIoU"])
assert abs(out["macc"] - exp["mAcc"]) <= tol, (out["macc"], exp["mAcc"])
for k in ("per_class_iou", "per_class_acc"):
    assert len(out[k]) == 51
    for a, b in zip(out[k], exp[k]):
        assert abs(a - b) <= tol, (k, a, b)
assert out["confusion"] == exp["confusion_gt_rows_pred_cols"]
for s in ("head", "common", "tail"):
    assert abs(out["splits"][s]["miou"] - exp["splits"][s]["mIoU"]) <= tol, s
    assert abs(out["splits"][s]["macc"] - exp["splits"][s]["mAcc"]) <= tol, s
assert out["class_names"][0] == "wall" and out["class_names"][50] == "switch"
EOF
check "case1 opennerf JSON matches expected.json" $?

# 2. OpenScene protocol on reduced ids (255 ignored by default).
"$APP" --gt "$C1/gt_reduced_sceneA.txt" --pred "$C1/pred_sceneA.txt" \
       --gt "$C1/gt_reduced_sceneB.txt" --pred "$C1/pred_sceneB.txt" \
       --num-classes 51 --protocol openscene --json "$TMP/c1_openscene.json" > /dev/null
check "case1 openscene exit 0" $?
python3 - "$TMP/c1_openscene.json" "$C1/expected.json" openscene <<'EOF'
import json, sys
out = json.load(open(sys.argv[1])); exp = json.load(open(sys.argv[2]))[sys.argv[3]]
assert abs(out["miou"] - exp["mIoU"]) <= 1e-12, (out["miou"], exp["mIoU"])
assert abs(out["macc"] - exp["mAcc"]) <= 1e-12, (out["macc"], exp["mAcc"])
EOF
check "case1 openscene mIoU/mAcc match expected.json" $?

# 2b. Case 2 under OpenNeRF: same mIoU as the original, mAcc NaN (null), exit 0.
C2="$FIX/case2_classes_absent_from_gt"
"$APP" --gt "$C2/gt_raw_sceneA.txt" --pred "$C2/pred_sceneA.txt" \
       --gt "$C2/gt_raw_sceneB.txt" --pred "$C2/pred_sceneB.txt" \
       --raw-ids "$LABELS/replica_classes.json" --split "$LABELS/replica_classes.json" \
       --json "$TMP/c2.json" > /dev/null
check "case2 opennerf exit 0" $?
python3 - "$TMP/c2.json" "$C2/expected.json" <<'EOF2'
import json, sys
out = json.load(open(sys.argv[1])); exp = json.load(open(sys.argv[2]))["opennerf"]
assert abs(out["miou"] - exp["mIoU"]) <= 1e-12 and out["macc"] is None and exp["mAcc"] is None
for a, b in zip(out["per_class_acc"], exp["per_class_acc"]):
    assert (a is None and b is None) or abs(a - b) <= 1e-12, (a, b)
assert out["splits"]["head"]["macc"] is None
assert abs(out["splits"]["head"]["miou"] - exp["splits"]["head"]["mIoU"]) <= 1e-12
EOF2
check "case2 opennerf: mIoU matches, mAcc null" $?

# 3. Case 4 (no-feature 256) under OpenScene: matches; under OpenNeRF: bad input.
C4="$FIX/case4_openscene_no_feature_256"
"$APP" --gt "$C4/gt_reduced_sceneA.txt" --pred "$C4/pred_sceneA.txt" \
       --gt "$C4/gt_reduced_sceneB.txt" --pred "$C4/pred_sceneB.txt" \
       --num-classes 51 --protocol openscene --ignore 255 --json "$TMP/c4.json" > /dev/null
check "case4 openscene exit 0" $?
python3 - "$TMP/c4.json" "$C4/expected.json" <<'EOF'
import json, sys
out = json.load(open(sys.argv[1])); exp = json.load(open(sys.argv[2]))["openscene"]
assert abs(out["miou"] - exp["mIoU"]) <= 1e-12 and abs(out["macc"] - exp["mAcc"]) <= 1e-12
EOF
check "case4 openscene matches expected.json" $?
"$APP" --gt "$C4/gt_raw_sceneA.txt" --pred "$C4/pred_sceneA.txt" --num-classes 51 \
       --raw-ids "$LABELS/replica_classes.json" --json "$TMP/c4_on.json" > /dev/null 2> "$TMP/c4_on.err"
rc=$?; [ $rc -eq 2 ] && [ ! -e "$TMP/c4_on.json" ] && grep -q "256" "$TMP/c4_on.err"
check "case4 opennerf: prediction 256 rejected (exit 2, no JSON)" $?

# 4. Case 3 under OpenNeRF: explicit error status, exit 1, null means.
C3="$FIX/case3_classes_absent_everywhere"
"$APP" --gt "$C3/gt_raw_sceneA.txt" --pred "$C3/pred_sceneA.txt" \
       --gt "$C3/gt_raw_sceneB.txt" --pred "$C3/pred_sceneB.txt" \
       --raw-ids "$LABELS/replica_classes.json" --json "$TMP/c3.json" > /dev/null 2> "$TMP/c3.err"
rc=$?; [ $rc -eq 1 ] && grep -q "absent from both" "$TMP/c3.err" && python3 - "$TMP/c3.json" <<'EOF'
import json, sys
out = json.load(open(sys.argv[1]))
assert out["status"] == "error" and out["miou"] is None and out["macc"] is None
assert out["classes_absent_from_gt_and_prediction"] == [9, 22, 37, 45, 48]
EOF
check "case3 opennerf reports the error condition" $?

# 5. Bad inputs: exit 2 and no JSON.
printf '1\n2\n3\n' > "$TMP/gt3.txt"
printf '1\n2\n' > "$TMP/pred2.txt"
printf '1\nx2\n3\n' > "$TMP/bad.txt"
printf '1\n2\n7\n' > "$TMP/range.txt"
printf '1\n2.5\n3\n' > "$TMP/float.txt"
expect_bad() { # name, expected stderr substring, args...
  local name=$1 pat=$2; shift 2
  rm -f "$TMP/bad.json"
  "$APP" "$@" --json "$TMP/bad.json" > /dev/null 2> "$TMP/bad.err"
  local rc=$?
  [ $rc -eq 2 ] && [ ! -e "$TMP/bad.json" ] && grep -q -- "$pat" "$TMP/bad.err"
  local ok=$?
  [ $ok -ne 0 ] && { echo "  rc=$rc"; cat "$TMP/bad.err"; }
  check "$name" $ok
}
expect_bad "mismatched line counts" "3 lines but" --gt "$TMP/gt3.txt" --pred "$TMP/pred2.txt" --num-classes 5
expect_bad "non-integer label" "line 2: 'x2'" --gt "$TMP/gt3.txt" --pred "$TMP/bad.txt" --num-classes 5
expect_bad "float label" "line 2: '2.5'" --gt "$TMP/float.txt" --pred "$TMP/gt3.txt" --num-classes 5
expect_bad "prediction out of range" "line 3: predicted label 7" --gt "$TMP/gt3.txt" --pred "$TMP/range.txt" --num-classes 5
expect_bad "gt out of range" "line 3: ground-truth label 7" --gt "$TMP/range.txt" --pred "$TMP/gt3.txt" --num-classes 5
expect_bad "missing file" "nonexistent" --gt "$TMP/nonexistent.txt" --pred "$TMP/gt3.txt" --num-classes 5
expect_bad "gt/pred count" "--gt/--pred" --gt "$TMP/gt3.txt" --gt "$TMP/gt3.txt" --pred "$TMP/gt3.txt" --num-classes 5
expect_bad "unknown protocol" "unknown protocol" --gt "$TMP/gt3.txt" --pred "$TMP/gt3.txt" --num-classes 5 --protocol foo
expect_bad "missing --num-classes" "num-classes" --gt "$TMP/gt3.txt" --pred "$TMP/gt3.txt"

# 6. A negative ignore value on the command line works.
printf '0\n-1\n1\n' > "$TMP/gtneg.txt"
printf '0\n1\n1\n' > "$TMP/predneg.txt"
"$APP" --gt "$TMP/gtneg.txt" --pred "$TMP/predneg.txt" --num-classes 2 --ignore -1 \
       --json "$TMP/neg.json" > /dev/null
check "--ignore -1 accepted" $?
python3 -c "import json,sys; o=json.load(open(sys.argv[1])); assert o['miou']==1.0 and o['num_ignored_gt_points']==1" "$TMP/neg.json"
check "--ignore -1 skips the point" $?

exit $fail
