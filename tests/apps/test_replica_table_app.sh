#!/usr/bin/env bash
# Plumbing of bench/replica_table1.sh on the 20-frame Replica sample with the small
# random-weight CLIP model (dense features, 4 frames, a short schedule): every row runs, the
# pooled evaluation and both tables are produced. The labels are made up from the height of
# each point (floor / wall / ceiling raw ids) because the sample has no per-point labels for its
# cloud; the numbers mean nothing, the plumbing is what is tested.
set -u
: "${BIN:?}" "${SHARED:?}" "${SRC:?}"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_replica.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
REPLICA="$SHARED/data/replica_room0_mini"
mkdir -p "$WORK/labels"
python3 - "$REPLICA/points.ply" "$WORK/labels/semantic_labels_room0.txt" <<'PY'
import struct, sys
data = open(sys.argv[1], "rb").read()
head, body = data.split(b"end_header\n", 1)
n = int([l for l in head.splitlines() if l.startswith(b"element vertex")][0].split()[-1])
types = [l.split()[1].decode() for l in head.splitlines() if l.startswith(b"property")]
fmt = "<" + "".join({"float": "f", "uchar": "B", "double": "d", "int": "i"}[t] for t in types)
size = struct.calcsize(fmt)
z = [struct.unpack_from(fmt, body, i * size)[2] for i in range(n)]
lo, hi = min(z), max(z)
out = []
for v in z:
    t = (v - lo) / (hi - lo)
    out.append(40 if t < 0.1 else 31 if t > 0.9 else 93)  # floor, ceiling, wall
open(sys.argv[2], "w").write("".join("%d\n" % v for v in out))
PY
cat > "$WORK/cfg.json" <<'JSON'
{"train": {"steps": 30, "language_start": 10, "consistency_start": 20, "language_rays_per_batch": 256,
           "trainer": {"rays_per_batch": 512}, "radiance": {"encoding": {"log2_hashmap_size": 15}},
           "language": {"grids": [{"n_levels": 4, "log2_hashmap_size": 15}, {"n_levels": 4, "log2_hashmap_size": 15}],
                        "network": {"n_neurons": 64, "n_hidden_layers": 2}}},
 "baseline": {"resolution": 0.25}}
JSON
if BUILD="$(dirname "$BIN")" PROTOCOL=openscene SCENES=room0 FEATURES=dense CLOUD=points.ply EXTRA="--max-frames 4 --threads 2" \
   CONFIG="$WORK/cfg.json" CLIP_CONFIG="$SHARED/fixtures/clip/tiny_vit_b16/open_clip_config.json" \
   bash "$SRC/bench/replica_table1.sh" "$REPLICA" "$WORK/labels" "$SHARED/fixtures/clip/tiny_vit_b16/model.safetensors" \
   "$WORK/out" > "$WORK/log.txt" 2>&1; then
  echo "ok: replica_table1.sh ran"
else
  tail -20 "$WORK/log.txt"; echo "FAIL: replica_table1.sh"; exit 1
fi
grep -q "^Table 1" "$WORK/out/tables.md" && grep -q "^Table 2" "$WORK/out/tables.md" && echo "ok: both tables" \
  || { echo "FAIL: tables"; cat "$WORK/out/tables.md"; exit 1; }
[ "$(grep -c '^| ' "$WORK/out/tables.md")" -eq 11 ] && echo "ok: 9 rows + 2 headers" || { echo "FAIL: rows"; cat "$WORK/out/tables.md"; exit 1; }
python3 - "$WORK/out/pred/spnerf/metrics.json" <<'PY' && echo "ok: pooled metrics" || { echo "FAIL: metrics"; exit 1; }
import json, sys
m = json.load(open(sys.argv[1]))
assert 0 <= m["miou"] <= 1, m
PY
echo "all replica table plumbing checks passed"
