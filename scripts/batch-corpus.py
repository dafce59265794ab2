#!/usr/bin/env python3
"""Writes a batch corpus: COUNT small meshes (half OBJ, half GLB) of 5k-20k vertices.

    scripts/batch-corpus.py OUT_DIR [COUNT]

Shapes: UV spheres, tori and ellipsoids at seeded random resolutions, some with seeded normal
noise (0.2 % of the size), so a library bake of many small files can be timed on any machine
with the same files. Deterministic: the same COUNT gives the same bytes. Standard library only.
"""
import math
import os
import random
import struct
import sys


def grid(nu, nv, point):
    """Vertices point(u, v) on an nu x nv periodic grid, two triangles per cell."""
    pos = [point(i / nu, j / nv) for i in range(nu) for j in range(nv)]
    tri = []
    for i in range(nu):
        for j in range(nv):
            a, b = i * nv + j, ((i + 1) % nu) * nv + j
            c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
            tri += [(a, b, c), (a, c, d)]
    return pos, tri


def sphere(nu, nv, radii):
    """An ellipsoid with poles: nv rings between the poles, nu points per ring."""
    pos = [(0.0, 0.0, radii[2])]
    for j in range(1, nv):
        th = math.pi * j / nv
        for i in range(nu):
            ph = 2 * math.pi * i / nu
            pos.append((radii[0] * math.sin(th) * math.cos(ph),
                        radii[1] * math.sin(th) * math.sin(ph), radii[2] * math.cos(th)))
    pos.append((0.0, 0.0, -radii[2]))
    ring = lambda j, i: 1 + (j - 1) * nu + i % nu
    tri = [(0, ring(1, i), ring(1, i + 1)) for i in range(nu)]
    for j in range(1, nv - 1):
        for i in range(nu):
            a, b, c, d = ring(j, i), ring(j + 1, i), ring(j + 1, i + 1), ring(j, i + 1)
            tri += [(a, b, c), (a, c, d)]
    last = len(pos) - 1
    tri += [(last, ring(nv - 1, i + 1), ring(nv - 1, i)) for i in range(nu)]
    return pos, tri


def torus(nu, nv, big, small):
    def p(u, v):
        a, b = 2 * math.pi * u, 2 * math.pi * v
        r = big + small * math.cos(b)
        return (r * math.cos(a), r * math.sin(a), small * math.sin(b))
    return grid(nu, nv, p)


def mesh(k, rng):
    target = rng.randint(5000, 20000)
    kind = k % 3
    if kind == 1:
        nv = int(math.sqrt(target / 3))
        pos, tri = torus(target // nv, nv, 1.0, rng.uniform(0.2, 0.45))
    else:
        nv = int(math.sqrt(target / 2))
        radii = (1.0, 1.0, 1.0) if kind == 0 else (1.0, rng.uniform(0.5, 0.9), rng.uniform(0.3, 0.7))
        pos, tri = sphere(target // nv, nv, radii)
    if k % 4 == 3:
        pos = [tuple(x * (1 + 0.002 * rng.gauss(0, 1)) for x in p) for p in pos]
    return pos, tri


def write_obj(path, pos, tri):
    with open(path, "w") as f:
        f.write("".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in pos))
        f.write("".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in tri))


def write_glb(path, pos, tri):
    vb = b"".join(struct.pack("<3f", *p) for p in pos)
    ib = b"".join(struct.pack("<3I", *t) for t in tri)
    lo = [min(p[i] for p in pos) for i in range(3)]
    hi = [max(p[i] for p in pos) for i in range(3)]
    gltf = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}], "scene": 0, "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": len(vb) + len(ib)}],
        "bufferViews": [{"buffer": 0, "byteLength": len(vb), "target": 34962},
                        {"buffer": 0, "byteOffset": len(vb), "byteLength": len(ib), "target": 34963}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3",
                       "min": lo, "max": hi},
                      {"bufferView": 1, "componentType": 5125, "count": 3 * len(tri), "type": "SCALAR"}],
    }
    import json
    js = json.dumps(gltf, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    body = vb + ib
    out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js) + 8 + len(body))
    out += struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(body), 0x004E4942) + body
    with open(path, "wb") as f:
        f.write(out)


def main():
    out = sys.argv[1]
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 108
    os.makedirs(out, exist_ok=True)
    rng = random.Random(20261222)
    total = 0
    for k in range(count):
        pos, tri = mesh(k, rng)
        total += len(pos)
        name = os.path.join(out, f"m{k:03d}")
        if k % 2:
            write_glb(name + ".glb", pos, tri)
        else:
            write_obj(name + ".obj", pos, tri)
    print(f"{count} files, {total} vertices in {out}")


if __name__ == "__main__":
    main()
