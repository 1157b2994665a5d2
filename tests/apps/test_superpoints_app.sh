#!/usr/bin/env bash
# Shell test of pcl_spnerf_superpoints: fixture meshes against the ScanNet Segmentator oracle
# (same partition), point-cloud mode on a real cloud, and bad inputs (exit 2, nothing written).
# Env: BIN (apps build dir), SHARED (../shared).
set -u
BIN=${BIN:?BIN not set}
SHARED=${SHARED:?SHARED not set}
APP="$BIN/pcl_spnerf_superpoints"
FIX="$SHARED/fixtures/superpoints"
TMP=$(mktemp -d "${TMPDIR:-/tmp}/test_superpoints_app.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
fail=0
check() { # name, status
  if [ "$2" -eq 0 ]; then echo "ok   $1"; else echo "FAIL $1"; fail=1; fi
}

# Same partition as the oracle (labels file, and segIndices of --segs-json).
same_partition() { # labels.txt oracle.segs.json [ours.segs.json]
  python3 - "$@" <<'EOF'
import json, sys
labels = [int(x) for x in open(sys.argv[1]).read().split()]
oracle = json.load(open(sys.argv[2]))["segIndices"]
def same(a, b):
    if len(a) != len(b):
        return False
    pairs = set(zip(a, b))
    return len(pairs) == len(set(a)) == len(set(b))
assert same(labels, oracle), "labels differ from the oracle partition"
assert sorted(set(labels)) == list(range(len(set(labels)))), "labels not contiguous from 0"
if len(sys.argv) > 3:
    ours = json.load(open(sys.argv[3]))
    assert ours["segIndices"] == labels
    assert ours["params"]["segMinVerts"] == json.load(open(sys.argv[2]))["params"]["segMinVerts"]
    assert "sceneId" in ours
EOF
}

# 1. Mesh mode, oracle partitions.
"$APP" "$FIX/room_jitter.ply" --out "$TMP/rj.txt" --segs-json "$TMP/rj.segs.json" \
       --colored-ply "$TMP/rj.ply" > "$TMP/rj.out"
check "room_jitter exit 0" $?
grep -q "^23 segments (graph mesh" "$TMP/rj.out"; check "room_jitter prints 23 segments" $?
grep -q "normals .* graph .* sort .* merge" "$TMP/rj.out"; check "prints per-phase times" $?
same_partition "$TMP/rj.txt" "$FIX/room_jitter.0.010000.segs.json" "$TMP/rj.segs.json"
check "room_jitter partition = oracle" $?
head -c 300 "$TMP/rj.ply" | grep -q "property uchar red"; check "colored ply has colours" $?

"$APP" "$FIX/room.ply" --k-thresh 0.05 --min-verts 50 --out "$TMP/room05.txt" > /dev/null
check "room 0.05/50 exit 0" $?
same_partition "$TMP/room05.txt" "$FIX/room.0.050000.segs.json"
check "room 0.05/50 partition = oracle (tie order of std::sort)" $?

"$APP" "$FIX/heightfield.ply" --out "$TMP/hf.txt" --threads 2 --stable-sort > /dev/null
check "heightfield --stable-sort exit 0" $?
same_partition "$TMP/hf.txt" "$FIX/heightfield.0.010000.segs.json"
check "heightfield (parallel stable sort) partition = oracle" $?

# 2. Point-cloud mode: the mesh's vertices without faces, and a real cloud.
"$APP" "$FIX/room_jitter.ply" --graph knn --knn 12 --out "$TMP/rj_knn.txt" > "$TMP/rj_knn.out"
check "room_jitter --graph knn exit 0" $?
grep -q "(graph knn" "$TMP/rj_knn.out"; check "knn mode reported" $?
[ "$(wc -l < "$TMP/rj_knn.txt")" -eq 14930 ]; check "knn: one label per vertex" $?
REPLICA="$SHARED/data/replica_room0_mini/points.ply"
if [ -f "$REPLICA" ]; then
  "$APP" "$REPLICA" --out "$TMP/replica.txt" > "$TMP/replica.out"
  check "replica points.ply (cloud mode) exit 0" $?
  grep -q "(graph knn" "$TMP/replica.out"; check "replica uses the knn graph" $?
fi
ICLMESH="$SHARED/data/icl_livingroom/mesh.ply"
if [ -f "$ICLMESH" ]; then
  "$APP" "$ICLMESH" --out "$TMP/iclmesh.txt" > "$TMP/iclmesh.out"
  check "icl_livingroom mesh.ply (real mesh) exit 0" $?
  grep -q "(graph mesh" "$TMP/iclmesh.out"; check "real mesh uses the mesh graph" $?
fi
"$APP" "$FIX/heightfield.ply" --graph radius --radius 0.06 --out "$TMP/hf_r.txt" > /dev/null
check "radius graph exit 0" $?

# 3. Bad input: exit 2, no output file.
bad() { # name, args...
  local name=$1; shift
  rm -f "$TMP/bad.txt"
  "$APP" "$@" --out "$TMP/bad.txt" > "$TMP/bad.out" 2> "$TMP/bad.err"
  local rc=$?
  [ $rc -eq 2 ]; check "$name: exit 2 (got $rc)" $?
  [ ! -e "$TMP/bad.txt" ]; check "$name: no output file" $?
  [ -s "$TMP/bad.err" ]; check "$name: error message" $?
  ls -a "$TMP" | grep -q "\.tmp\." && { echo "FAIL $name: temporary file left"; fail=1; }
}
bad "missing input" "$TMP/nope.ply"
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\n' > "$TMP/trunc.ply"
bad "truncated ply" "$TMP/trunc.ply"
head -c 20000 "$FIX/room.ply" > "$TMP/cut.ply"
bad "cut-off ply body" "$TMP/cut.ply"
bad "negative k-thresh" "$FIX/room.ply" --k-thresh -1
bad "unknown graph" "$FIX/room.ply" --graph delaunay
bad "radius without --radius" "$FIX/room.ply" --graph radius
bad "unknown flag" "$FIX/room.ply" --frobnicate
[ -f "$REPLICA" ] && bad "mesh graph on a cloud without faces" "$REPLICA" --graph mesh
rm -f "$TMP/bad.txt"
"$APP" "$FIX/room.ply" > /dev/null 2>&1; rc=$?
[ $rc -eq 2 ]; check "missing --out: exit 2" $?
"$APP" "$FIX/room.ply" --out "$TMP/no/such/dir/l.txt" > /dev/null 2>&1; rc=$?
[ $rc -eq 2 ]; check "missing output folder: exit 2" $?

exit $fail
