#!/usr/bin/env python3
"""Writes a tie-free triangle mesh for the superpoint timing of bench/startup.sh: an N x N
noisy terrain over 8 x 8 m (waves, a Gaussian bump, a 12 cm terrace step, noise sigma 4 mm,
random cell diagonals), like fixtures/superpoints/heightfield.ply but larger. Deterministic
(seeded). Binary little-endian PLY, float x y z, faces list uchar int.
Usage: make_terrain_mesh.py OUT.ply [N=448 -> 200,704 vertices, 399,618 faces] [seed=1]"""
import math
import random
import struct
import sys

out = sys.argv[1]
n = int(sys.argv[2]) if len(sys.argv) > 2 else 448
rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
size = 8.0
verts = bytearray()
for j in range(n):
    for i in range(n):
        x = size * i / (n - 1)
        y = size * j / (n - 1)
        z = 0.15 * math.sin(1.3 * x) * math.cos(0.9 * y) + 0.4 * math.exp(-((x - 5) ** 2 + (y - 3) ** 2) / 0.8)
        if x > 0.6 * size:
            z += 0.12
        z += rng.gauss(0.0, 0.004)
        verts += struct.pack("<3f", x, y, z)
faces = bytearray()
nf = 0
for j in range(n - 1):
    for i in range(n - 1):
        a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i, (j + 1) * n + i + 1
        if rng.random() < 0.5:
            tris = ((a, b, d), (a, d, c))
        else:
            tris = ((a, b, c), (b, d, c))
        for t in tris:
            faces += struct.pack("<B3i", 3, *t)
            nf += 1
header = ("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
          "property float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n") % (n * n, nf)
with open(out, "wb") as f:
    f.write(header.encode("ascii"))
    f.write(verts)
    f.write(faces)
print("%s: %d vertices, %d faces" % (out, n * n, nf))
