#!/usr/bin/env python3
"""Independent re-implementation of the simulated extractor's model v1 (doc/simulated_features.md,
"Model v1"), written from that description and the documented random streams, to give
tests/test_features.cpp reference values that the C++ code under test did not produce.

Writes tests/data/simulated_v1_reference.json: two hand-made 40 x 30 label images, the
parameters, and for each view, scale and grid cell the unit feature at the cell centre, plus the
class text embeddings and the canonical negatives. Pure Python (no NumPy), double precision; the
float32 roundings the model specifies (Box-Muller draws, crop half sizes, scales) are applied with
struct, so the C++ float32 implementation must agree to ~1e-6.

  python3 tests/tools/simulated_v1_reference.py [OUT.json]    (default: tests/data/simulated_v1_reference.json)
"""
import json
import math
import os
import re
import struct
import sys

M64 = (1 << 64) - 1


def f32(x):
    """Round to the nearest float32."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def splitmix(x):
    """splitmix64's output function of x + golden gamma."""
    x = (x + 0x9E3779B97F4A7C15) & M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & M64
    return x ^ (x >> 31)


def gauss(key):
    """Box-Muller from two hashed 53-bit uniforms, rounded to float32."""
    u1 = ((splitmix(key) >> 11) + 0.5) / 2.0**53
    u2 = ((splitmix(key ^ 0xA5A5A5A5DEADBEEF) >> 11) + 0.5) / 2.0**53
    return f32(math.sqrt(-2.0 * math.log(u1)) * math.cos(6.283185307179586 * u2))


def gauss_vector(d, stream):
    base = splitmix(stream)
    return [gauss((base + i * 0x632BE59BD9B4E019) & M64) for i in range(d)]


def unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def add(*terms):
    """Sum of (weight, vector) pairs."""
    d = len(terms[0][1])
    return [sum(w * v[i] for w, v in terms) for i in range(d)]


class Params:
    dim = 16
    seed = 5
    generic_share = 0.8
    center_weight = 2.0
    view_noise = 0.15
    pixel_noise = 0.05
    text_alignment = 0.30
    text_modality = 0.90
    text_noise = 0.12
    grid_stride = 8.0
    noise_basis = 8


def lerf_scales(n=7, lo=0.05, hi=0.5):
    out = []
    for i in range(n):
        if i == 0:
            out.append(f32(lo))
        elif i == n - 1:
            out.append(f32(hi))
        else:
            out.append(f32(f32(lo) + (f32(hi) - f32(lo)) * i / (n - 1)))
    return out


class Model:
    def __init__(self, p, num_classes):
        self.p = p
        self.C = num_classes
        self.generic = self.random_unit(1)
        self.modality = self.random_unit(2)
        gs = p.generic_share
        cs = math.sqrt(1.0 - gs * gs)
        self.class_dirs = []
        for c in range(num_classes):
            u = self.random_unit(100 + c)
            dot = sum(a * b for a, b in zip(u, self.generic))
            u = unit([a - dot * g for a, g in zip(u, self.generic)])
            self.class_dirs.append(add((gs, self.generic), (cs, u)))

    def random_unit(self, stream):
        return unit(gauss_vector(self.p.dim, splitmix((self.p.seed * 0x100000001B3 + stream) & M64)))

    def text(self):
        p = self.p
        return [unit(add((p.text_alignment, self.class_dirs[c]), (p.text_modality, self.modality),
                         (p.text_noise, self.random_unit(5000 + c)))) for c in range(self.C)]

    def negatives(self, k=4):
        p = self.p
        return [unit(add((p.text_alignment, self.generic), (p.text_modality, self.modality),
                         (p.text_noise, self.random_unit(9000 + j)))) for j in range(k)]

    def features(self, labels, view, scales):
        """Unit feature per scale and grid cell: normalize(sum_r w_r basis_r)."""
        p = self.p
        H, W, C = len(labels), len(labels[0]), self.C
        K = C + 1
        view_key = splitmix(p.seed ^ ((0x5851F42D4C957F2D * (view + 1)) & M64))
        basis = []
        for c in range(C):
            n = unit(gauss_vector(p.dim, splitmix((view_key + 31 * c) & M64)))
            basis.append(unit(add((1.0, self.class_dirs[c]), (p.view_noise, n))))
        basis.append(self.generic)
        for b in range(p.noise_basis):
            basis.append(unit(gauss_vector(p.dim, splitmix((view_key + 7777 + b) & M64))))

        def box(cx, cy, half):
            # pixels [x0, x1) x [y0, y1), x0 = clamp(floor(cx - half + 0.5), 0, W), in float32
            x0 = min(max(math.floor(f32(f32(cx - half) + 0.5)), 0), W)
            x1 = min(max(math.floor(f32(f32(cx + half) + 0.5)), 0), W)
            y0 = min(max(math.floor(f32(f32(cy - half) + 0.5)), 0), H)
            y1 = min(max(math.floor(f32(f32(cy + half) + 0.5)), 0), H)
            counts = [0] * K
            for y in range(y0, y1):
                for x in range(x0, x1):
                    lab = labels[y][x]
                    counts[lab if 0 <= lab < C else C] += 1
            return counts

        st = p.grid_stride
        gw, gh = max(1, math.ceil(W / st)), max(1, math.ceil(H / st))
        origin = 0.5 * st - 0.5
        out = []
        for s, scale in enumerate(scales):
            half = f32(f32(0.5 * scale) * H)
            cells = []
            for gy in range(gh):
                for gx in range(gw):
                    cx, cy = origin + gx * st, origin + gy * st
                    outer = box(cx, cy, max(half, 0.5))
                    inner = box(cx, cy, max(f32(0.5 * half), 0.5))
                    w = [outer[k] + p.center_weight * inner[k] for k in range(K)]
                    tot = sum(w)
                    w = [x / tot for x in w]
                    cell = splitmix(view_key ^ (s << 48) ^ (gy << 24) ^ gx)
                    w += [p.pixel_noise * gauss((cell + b) & M64) / math.sqrt(p.noise_basis)
                          for b in range(p.noise_basis)]
                    cells.append(unit(add(*zip(w, basis))))
            out.append(cells)
        return out


def label_images():
    """Two 40 x 30 label images: -1 background, class 0 a left block, class 1 a right block,
    class 2 a disc; the second view moves them."""
    ims = []
    for (bx, by, dx) in ((0, 0, 0), (6, 4, -5)):
        im = []
        for y in range(30):
            row = []
            for x in range(40):
                lab = -1
                if 2 + bx <= x < 17 + bx and 3 + by <= y < 26:
                    lab = 0
                if 24 + dx <= x < 38 and 0 <= y < 14 + by:
                    lab = 1
                if (x - 28 - dx) ** 2 + (y - 21) ** 2 <= 36:
                    lab = 2
                row.append(lab)
            im.append(row)
        ims.append(im)
    return ims


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "data",
                                                             "simulated_v1_reference.json")
    p = Params()
    model = Model(p, 3)
    scales = lerf_scales()
    ims = label_images()
    ref = {
        "generator": "tests/tools/simulated_v1_reference.py (independent of the C++ code)",
        "params": {k: getattr(p, k) for k in ("dim", "seed", "generic_share", "center_weight", "view_noise",
                                               "pixel_noise", "text_alignment", "text_modality", "text_noise",
                                               "grid_stride")},
        "num_classes": 3,
        "scales": scales,
        "grid": [5, 4],
        "labels": ims,
        "text": model.text(),
        "negatives": model.negatives(),
        "features": [model.features(im, v, scales) for v, im in enumerate(ims)],
    }
    text = json.dumps(ref, separators=(",", ":"))
    # 8 significant digits (the float32 comparison is at 1e-5)
    text = re.sub(r"-?\d+\.\d+(e-?\d+)?", lambda m: "%.8g" % float(m.group(0)), text)
    with open(out, "w") as f:
        f.write(text + "\n")


if __name__ == "__main__":
    main()
