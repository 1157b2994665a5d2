#!/usr/bin/env bash
# Shell test of pcl_spnerf_clip --dense on the tiny open_clip fixtures: the originals' whole-image
# maps of ../shared/fixtures/clip_dense/ and ../shared/fixtures/clip_dense_w48/ (each set with its
# own model; every variant, both images, --queries and --samples, from the resized PNGs as
# --network-input), and bad inputs (exit 2 naming the option, no output).
# Env: BIN (apps build dir), SHARED (../shared).
set -u
BIN=${BIN:?BIN not set}
SHARED=${SHARED:?SHARED not set}
APP="$BIN/pcl_spnerf_clip"
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
scratch_dir TMP test_clip_dense_app
img() { ls "$D"/images/"$1"_*.png; }             # key: the original image (its size is the output size)
net() { ls "$D"/resized/"$1"_s"$2"_*.png; }      # key short_side: the resized network input
for set in clip_dense clip_dense_w48; do
  D="$SHARED/fixtures/$set"
  if [ $set = clip_dense ]; then
    MODEL=(--weights "$SHARED/fixtures/clip/tiny_vit_b16/model.safetensors")
  else
    MODEL=(--weights "$D/tiny_vit_b16_w48/model.safetensors" --config "$D/tiny_vit_b16_w48/config.json")
  fi
  # variant folder -> method and extra options (everything else: the method's defaults)
  for v in maskclip clearclip naclip naclip_nopamr naclip_whole sclip; do
    case $v in
      maskclip) m=maskclip; s=448; extra="" ;;
      clearclip) m=clearclip; s=448; extra="" ;;
      naclip) m=naclip; s=336; extra="" ;;
      naclip_nopamr) m=naclip; s=336; extra="--pamr off" ;;
      naclip_whole) m=naclip; s=336; extra="--window 0" ;;
      sclip) m=sclip; s=336; extra="" ;;
    esac
    for k in A B; do
      "$APP" "${MODEL[@]}" --dense $m $extra --image "$(img $k)" --network-input "$(net $k $s)" \
             --queries "$D/queries.npy" --out "$TMP/$v-$k-logits.npy" --threads 2
      check "$set $v/$k logits exit 0" $?
      compare_npy "$TMP/$v-$k-logits.npy" "$D/$v/${k}_slide_logits.npy" 5e-5; check "$set $v/$k logits match the original" $?
      "$APP" "${MODEL[@]}" --dense $m $extra --image "$(img $k)" --network-input "$(net $k $s)" \
             --samples "$D/${k}_sample_yx.npy" --out "$TMP/$v-$k-samples.npy" --threads 2
      check "$set $v/$k samples exit 0" $?
      compare_npy "$TMP/$v-$k-samples.npy" "$D/$v/${k}_slide_samples.npy" 5e-5; check "$set $v/$k samples match the original" $?
    done
  done
done
D="$SHARED/fixtures/clip_dense"
W="$SHARED/fixtures/clip/tiny_vit_b16/model.safetensors"
# explicit parameters equal to the defaults give the same map; the app's own resize is close
"$APP" --weights "$W" --dense naclip --short-side 336 --window 224 --stride 112 --pamr on --image "$(img A)" \
       --network-input "$(net A 336)" --queries "$D/queries.npy" --out "$TMP/explicit.npy"
compare_npy "$TMP/explicit.npy" "$D/naclip/A_slide_logits.npy" 5e-5; check "explicit defaults" $?
"$APP" --weights "$W" --dense default --image "$(img A)" --network-input "$(net A 336)" \
       --queries "$D/queries.npy" --out "$TMP/default.npy"
compare_npy "$TMP/default.npy" "$D/naclip_nopamr/A_slide_logits.npy" 5e-5; check "default = naclip without PAMR (the pipeline's)" $?
"$APP" --weights "$W" --dense sclip --image "$(img A)" --queries "$D/queries.npy" --out "$TMP/ownresize.npy"
compare_npy "$TMP/ownresize.npy" "$D/sclip/A_slide_logits.npy" 0.02; check "own resize (up-scaling) close to the original" $?

# bad inputs: exit 2, the option named, no output file
bad() { # name option args...
  local name=$1 opt=$2; shift 2
  "$APP" --weights "$W" "$@" --out "$TMP/bad.npy" 2> "$TMP/err"
  local rc=$?
  [ $rc -eq 2 ] && [ ! -e "$TMP/bad.npy" ] && grep -q -- "$opt" "$TMP/err"
  check "$name -> 2 naming $opt" $?
  [ -e "$TMP/bad.npy" ] && rm -f "$TMP/bad.npy"
}
Q="--queries $D/queries.npy"
bad "unknown method" --dense --dense clip --image "$(img A)" $Q
bad "window larger than the image" --window --dense naclip --window 400 --image "$(img A)" $Q
bad "stride 0" --stride --dense sclip --stride 0 --image "$(img A)" $Q
bad "bad --pamr" --pamr --dense naclip --pamr maybe --image "$(img A)" $Q
bad "network input of the wrong size" --network-input --dense naclip --image "$(img A)" --network-input "$(net A 448)" $Q
python3 - "$TMP/q7.npy" "$TMP/yx.npy" "$TMP/yxout.npy" <<'PY'
import struct, sys
def npy(path, descr, shape, fmt, vals):
    h = "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (descr, shape)
    h += ' ' * (63 - len(h)) + '\n'
    open(path, 'wb').write(b'\x93NUMPY\x01\x00' + struct.pack('<H', len(h)) + h.encode() + struct.pack('<%d%s' % (len(vals), fmt), *vals))
npy(sys.argv[1], '<f4', '(2, 7)', 'f', [0.5] * 14)
npy(sys.argv[2], '<f4', '(3, 2)', 'f', [1.0] * 6)
npy(sys.argv[3], '<i4', '(1, 2)', 'i', [120, 3])
PY
bad "queries of the wrong width" --queries --dense naclip --image "$(img A)" --queries "$TMP/q7.npy"
bad "float samples" --samples --dense naclip --image "$(img A)" --samples "$TMP/yx.npy"
bad "sample outside the image" --samples --dense naclip --image "$(img A)" --samples "$TMP/yxout.npy"
bad "queries and samples together" --queries --dense naclip --image "$(img A)" $Q --samples "$D/A_sample_yx.npy"
bad "dense option without --dense" --window --image "$(img A)" --window 3
no_temporaries "$TMP"
exit $fail
