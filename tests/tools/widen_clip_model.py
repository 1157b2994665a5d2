#!/usr/bin/env python3
"""Writes a copy of the random-weight fixture model (../shared/fixtures/clip/tiny_vit_b16) whose
embedding is WIDTH-dimensional (CLIP ViT-B/16's 512 by default): visual.proj and
text_projection replaced by seeded Gaussian matrices of the new width, every other tensor
copied. The features then have CLIP's size, so memory and output sizes behave as with the real
model; the numbers mean nothing (random weights, not CLIP).

  widen_clip_model.py SRC_DIR DST_DIR [WIDTH]

Plain Python (no NumPy): the safetensors layout is an 8-byte header length, a JSON header and
the raw little-endian tensors.
"""
import json
import os
import random
import struct
import sys


def main():
    src, dst = sys.argv[1], sys.argv[2]
    width = int(sys.argv[3]) if len(sys.argv) > 3 else 512
    data = open(os.path.join(src, "model.safetensors"), "rb").read()
    n = struct.unpack("<Q", data[:8])[0]
    header = json.loads(data[8:8 + n])
    body = data[8 + n:]
    rng = random.Random(20261224)
    tensors = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        assert info["dtype"] == "F32", (name, info["dtype"])
        a, b = info["data_offsets"]
        raw = body[a:b]
        if name in ("visual.proj", "text_projection"):
            rows = info["shape"][0]
            std = rows ** -0.5
            info = dict(info, shape=[rows, width])
            raw = struct.pack("<%df" % (rows * width), *(rng.gauss(0.0, std) for _ in range(rows * width)))
        tensors[name] = (info, raw)
    out_header, chunks, offset = {}, [], 0
    for name in sorted(tensors):
        info, raw = tensors[name]
        out_header[name] = {"dtype": "F32", "shape": info["shape"], "data_offsets": [offset, offset + len(raw)]}
        chunks.append(raw)
        offset += len(raw)
    hj = json.dumps(out_header, separators=(",", ":")).encode()
    hj += b" " * (-len(hj) % 8)
    os.makedirs(dst, exist_ok=True)
    tmp = os.path.join(dst, ".model.safetensors.tmp")
    with open(tmp, "wb") as f:
        f.write(struct.pack("<Q", len(hj)) + hj)
        for c in chunks:
            f.write(c)
    os.replace(tmp, os.path.join(dst, "model.safetensors"))
    cfg = json.load(open(os.path.join(src, "open_clip_config.json")))
    cfg["model_cfg"]["embed_dim"] = width
    tmp = os.path.join(dst, ".open_clip_config.json.tmp")
    with open(tmp, "w") as f:
        json.dump(cfg, f, indent=2)
    os.replace(tmp, os.path.join(dst, "open_clip_config.json"))


if __name__ == "__main__":
    main()
