#!/usr/bin/env python3
"""Writes a large OBJ for the large-scene check: a bumpy sphere of 2 * N * N triangles.

    python3 scenes/big/make_mesh.py 1000 /tmp/big.obj   # 2,000,000 triangles, ~70 MB

No dependencies beyond the standard library; the mesh is generated, not committed.
"""
import math
import sys

n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
path = sys.argv[2] if len(sys.argv) > 2 else "big.obj"
with open(path, "w") as f:
    f.write(f"# bumpy sphere, {2 * n * n} triangles\n")
    for j in range(n + 1):
        theta = math.pi * j / n
        for i in range(n):
            phi = 2 * math.pi * i / n
            r = 1.0 + 0.02 * math.sin(17 * theta) * math.sin(23 * phi)
            f.write(f"v {r * math.sin(theta) * math.cos(phi):.6f} {r * math.cos(theta):.6f} {r * math.sin(theta) * math.sin(phi):.6f}\n")
    for j in range(n):
        for i in range(n):
            a = j * n + i + 1
            b = j * n + (i + 1) % n + 1
            c = a + n
            d = b + n
            f.write(f"f {a} {c} {b}\nf {b} {c} {d}\n")
