#!/usr/bin/env python3
"""Gives a binary PLY of SH degree 0 (float properties) 45 f_rest_* properties with
deterministic values, so SOG's spherical-harmonics palette gets exercised.
usage: add_sh3.py IN.ply OUT.ply"""
import math, struct, sys

src = open(sys.argv[1], 'rb').read()
end = src.index(b'end_header\n') + len(b'end_header\n')
lines = src[:end].decode().splitlines()
count = int(next(l.split()[2] for l in lines if l.startswith('element vertex')))
props = [l.split()[2] for l in lines if l.startswith('property float')]
assert len(props) * 4 * count == len(src) - end, 'float properties only'
header = [l for l in lines if not l.startswith('end_header')]
header += ['property float f_rest_%d' % i for i in range(45)] + ['end_header']
out = bytearray(('\n'.join(header) + '\n').encode())
row = len(props) * 4
for i in range(count):
    out += src[end + i * row:end + (i + 1) * row]
    # Smooth in i, different per coefficient, within the usual |f_rest| < 0.5.
    out += struct.pack('<45f', *[0.4 * math.sin(0.37 * i + 1.3 * k) / (1 + k // 3) for k in range(45)])
open(sys.argv[2], 'wb').write(out)
