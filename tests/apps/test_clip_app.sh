#!/usr/bin/env bash
# Shell test of pcl_spnerf_clip on the tiny open_clip fixture: features of images and texts
# against open_clip's outputs, --tokens, --normalize, and bad inputs (exit 2, no output file).
# Env: BIN (apps build dir), SHARED (../shared).
set -u
BIN=${BIN:?BIN not set}
SHARED=${SHARED:?SHARED not set}
APP="$BIN/pcl_spnerf_clip"
FIX="$SHARED/fixtures/clip/tiny_vit_b16"
VOCAB="$SHARED/fixtures/clip/bpe_simple_vocab_16e6.txt.gz"
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
scratch_dir TMP test_clip_app

IMGS=$(ls "$FIX"/images/*.png | sort)
# 1. images, config beside the weights
"$APP" --weights "$FIX/model.safetensors" --image $IMGS --out "$TMP/img.npy" --threads 2
check "images exit 0" $?
compare_npy "$TMP/img.npy" "$FIX/image_features_from_raw.npy" 5e-5; check "image features match open_clip" $?
# 2. texts from a file, explicit config, normalised
python3 -c "import json,sys; print('\n'.join(json.load(open(sys.argv[1]))[:5]))" "$FIX/texts.json" > "$TMP/texts.txt"
"$APP" --weights "$FIX/model.safetensors" --config "$FIX/config.json" --vocab "$VOCAB" \
       --texts-file "$TMP/texts.txt" --out "$TMP/txt.npy" --normalize
check "texts exit 0" $?
python3 - "$FIX/text_features.npy" "$TMP/txt5.npy" <<'PY'
import struct, sys
b = open(sys.argv[1], 'rb').read(); hl = struct.unpack('<H', b[8:10])[0]
h = b[10:10 + hl].decode('latin1').rstrip().replace('(40, 32)', '(5, 32)')
h = h + ' ' * (hl - 1 - len(h)) + '\n'
open(sys.argv[2], 'wb').write(b[:10] + h.encode('latin1') + b[10 + hl:10 + hl + 5 * 32 * 4])
PY
compare_npy "$TMP/txt.npy" "$TMP/txt5.npy" 5e-5 normalize; check "normalised text features match open_clip" $?
# 3. --tokens
"$APP" --tokens --text "a photo of a chair" --vocab "$VOCAB" > "$TMP/tok.txt"
check "tokens exit 0" $?
[ "$(cat "$TMP/tok.txt")" = "49406 320 1125 539 320 4269 49407" ]; check "token ids" $?
# 4. bad inputs: exit 2, no output file
"$APP" --weights "$FIX/model.safetensors" --image "$TMP/missing.png" --out "$TMP/bad1.npy" 2> "$TMP/err1"
[ $? -eq 2 ] && [ ! -e "$TMP/bad1.npy" ] && grep -q "missing.png" "$TMP/err1"; check "missing image -> 2" $?
head -c 1000 "$FIX/model.safetensors" > "$TMP/trunc.safetensors"
cp "$FIX/config.json" "$TMP/config.json"
"$APP" --weights "$TMP/trunc.safetensors" --text "a chair" --out "$TMP/bad2.npy" 2> "$TMP/err2"
[ $? -eq 2 ] && [ ! -e "$TMP/bad2.npy" ] && grep -q "trunc.safetensors" "$TMP/err2"; check "truncated weights -> 2" $?
"$APP" --weights "$FIX/model.safetensors" --config "$SRC/tests/data/clip/ViT-B-16.json" --text "a chair" --out "$TMP/bad3.npy" 2> "$TMP/err3"
[ $? -eq 2 ] && [ ! -e "$TMP/bad3.npy" ] && grep -q "shape mismatch" "$TMP/err3"; check "config mismatch -> 2" $?
"$APP" --weights "$FIX/model.safetensors" --text a --image x.png --out "$TMP/bad4.npy" 2> /dev/null
[ $? -eq 2 ] && [ ! -e "$TMP/bad4.npy" ]; check "text and image together -> 2" $?
"$APP" --weights "$FIX/model.safetensors" --out "$TMP/bad5.npy" 2> /dev/null
[ $? -eq 2 ] && [ ! -e "$TMP/bad5.npy" ]; check "no input -> 2" $?
"$APP" --bogus 2> /dev/null
[ $? -eq 2 ]; check "unknown flag -> 2" $?
printf 'not an image' > "$TMP/fake.png"
"$APP" --weights "$FIX/model.safetensors" --image "$TMP/fake.png" --out "$TMP/bad6.npy" 2> /dev/null
[ $? -eq 2 ] && [ ! -e "$TMP/bad6.npy" ]; check "corrupt image -> 2" $?
no_temporaries "$TMP"
exit $fail
