#!/usr/bin/env python3
# Usage: python3 tests/bench/make_flowerbed.py OUT.ply [SEED]   (43,518 Gaussians; bake it with `excellgen bake`)
# A constructed exemplar: a flower bed (soil slab, stems with leaves, blooms of
# three colours on top, and a thin sign board at one corner), written as a 3DGS
# PLY in the capture convention (y down). Deterministic (seeded).
import math, random, struct, sys
random.seed(int(sys.argv[2]) if len(sys.argv) > 2 else 7)
C0 = 0.28209479177387814
g = []
def add(x, h, z, s, col, op=0.9, q=(1, 0, 0, 0)):
    g.append((x, -h, z, q, [math.log(v) for v in s], math.log(op / (1 - op)), [(c - 0.5) / C0 for c in col]))
for _ in range(30000):  # soil
    x, z = random.uniform(-1, 1), random.uniform(-1, 1)
    b = random.uniform(0.25, 0.4)
    add(x, random.uniform(0, 0.08), z, (0.012, 0.005, 0.012), (b, b * 0.7, b * 0.45))
blooms = [(0.85, 0.2, 0.25), (0.95, 0.85, 0.2), (0.6, 0.3, 0.8)]
for k in range(70):  # stems, leaves, blooms
    x0, z0 = random.uniform(-0.9, 0.9), random.uniform(-0.9, 0.9)
    if x0 > 0.55 and z0 > 0.55: continue  # the sign's corner
    top = random.uniform(0.45, 0.7)
    for i in range(40):
        h = 0.08 + (top - 0.08) * i / 39
        add(x0 + random.gauss(0, 0.003), h, z0 + random.gauss(0, 0.003), (0.004, 0.012, 0.004), (0.2, 0.55, 0.15))
    for i in range(24):
        h = random.uniform(0.12, top - 0.1); a = random.uniform(0, 6.283); r = random.uniform(0.01, 0.06)
        add(x0 + r * math.cos(a), h, z0 + r * math.sin(a), (0.018, 0.004, 0.01), (0.25, 0.6, 0.2), 0.85)
    col = blooms[k % 3]
    for i in range(90):
        a = random.uniform(0, 6.283); r = 0.06 * math.sqrt(random.random())
        add(x0 + r * math.cos(a), top + random.uniform(-0.02, 0.03), z0 + r * math.sin(a), (0.01, 0.006, 0.01), col, 0.95)
for i in range(3000):  # the sign board: thin, flat, vertical, white with a blue border, on a post
    u, v = random.uniform(0, 1), random.uniform(0, 1)
    col = (0.2, 0.3, 0.8) if (u < 0.08 or u > 0.92 or v < 0.1 or v > 0.9) else (0.95, 0.95, 0.92)
    add(0.6 + 0.3 * u, 0.35 + 0.25 * v, 0.78, (0.008, 0.008, 0.002), col, 0.98)
for i in range(200):
    add(0.75, 0.08 + 0.27 * i / 199, 0.78, (0.006, 0.01, 0.006), (0.45, 0.3, 0.15))
with open(sys.argv[1], "wb") as f:
    hdr = "ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(g)
    for p in ["x", "y", "z", "rot_0", "rot_1", "rot_2", "rot_3", "scale_0", "scale_1", "scale_2", "opacity", "f_dc_0", "f_dc_1", "f_dc_2"]:
        hdr += "property float %s\n" % p
    f.write((hdr + "end_header\n").encode())
    for x, y, z, q, s, o, c in g:
        f.write(struct.pack("<14f", x, y, z, *q, *s, o, *c))
print(len(g), "gaussians")
