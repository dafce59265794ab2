"""Shared helpers of the curvbake package tests: the CLI binary, a minimal GLB writer and reader
(numpy only, so the comparisons read the bytes the CLI wrote, not another library's view), and
generated meshes."""

from __future__ import annotations

import json
import os
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]


def cli_binary() -> Path:
    """The `curvbake` binary of this checkout (CURVBAKE_BIN overrides)."""
    p = Path(os.environ.get("CURVBAKE_BIN", ROOT / "target" / "release" / "curvbake"))
    if not p.is_file():
        pytest.fail(f"{p} is missing: build it with `cargo build --release` (or set CURVBAKE_BIN)")
    return p


def run_cli(*args, check=True) -> subprocess.CompletedProcess:
    r = subprocess.run([str(cli_binary()), *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"curvbake {' '.join(map(str, args))} failed: {r.stderr}")
    return r


def cli_error_line(r: subprocess.CompletedProcess) -> str:
    """The message of the CLI's `curvbake: error: ...` line."""
    lines = [l for l in r.stderr.splitlines() if l.startswith("curvbake: error: ")]
    assert lines, r.stderr
    return lines[-1][len("curvbake: error: "):]


def write_glb(path, vertices, faces, material=False) -> None:
    """One mesh, one node, one primitive: POSITION float32 + uint32 indices (and one material)."""
    v = np.ascontiguousarray(vertices, dtype=np.float32)
    f = np.ascontiguousarray(faces, dtype=np.uint32)
    vb, ib = v.tobytes(), f.tobytes()
    pad = lambda b, c=b"\0": b + c * (-len(b) % 4)
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": len(pad(vb)) + len(ib)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(vb), "target": 34962},
            {"buffer": 0, "byteOffset": len(pad(vb)), "byteLength": len(ib), "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(v), "type": "VEC3",
             "min": v.min(axis=0).tolist(), "max": v.max(axis=0).tolist()},
            {"bufferView": 1, "componentType": 5125, "count": f.size, "type": "SCALAR"},
        ],
    }
    if material:
        doc["materials"] = [{"name": "M"}]
        doc["meshes"][0]["primitives"][0]["material"] = 0
    js = pad(json.dumps(doc).encode(), b" ")
    bin_ = pad(vb) + ib
    out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js) + 8 + len(bin_))
    out += struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(bin_), 0x004E4942) + bin_
    Path(path).write_bytes(out)


def write_obj(path, vertices, faces) -> None:
    """`v` and `f` lines only (1-based), positions with float32's shortest repr."""
    v = np.asarray(vertices, dtype=np.float32)
    lines = ["v %r %r %r" % tuple(float(x) for x in row) for row in v]
    lines += ["f %d %d %d" % tuple(int(i) + 1 for i in t) for t in faces]
    Path(path).write_text("\n".join(lines) + "\n")


class Unsupported(Exception):
    pass


def read_glb(path):
    data = Path(path).read_bytes()
    magic, _, _ = struct.unpack_from("<III", data, 0)
    assert magic == 0x46546C67, path
    jl, _ = struct.unpack_from("<II", data, 12)
    doc = json.loads(data[20:20 + jl])
    off = 20 + jl
    bin_ = b""
    if off < len(data):
        bl, _ = struct.unpack_from("<II", data, off)
        bin_ = data[off + 8:off + 8 + bl]
    return doc, bin_


COMPONENTS = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def accessor(doc, bin_, i):
    a = doc["accessors"][i]
    if "sparse" in a or a.get("normalized") or "bufferView" not in a:
        raise Unsupported(f"accessor {i}: sparse, normalized or without a view")
    dt = np.dtype(COMPONENTS[a["componentType"]])
    w = WIDTH[a["type"]]
    bv = doc["bufferViews"][a["bufferView"]]
    if bv.get("buffer", 0) != 0:
        raise Unsupported("buffer other than 0")
    stride = bv.get("byteStride") or dt.itemsize * w
    start = bv.get("byteOffset", 0) + a.get("byteOffset", 0)
    n = a["count"]
    raw = np.frombuffer(bin_, dtype=np.uint8, count=(n - 1) * stride + dt.itemsize * w if n else 0, offset=start)
    out = np.lib.stride_tricks.as_strided(raw, shape=(n, dt.itemsize * w), strides=(stride, 1)).copy()
    return out.view(dt).reshape(n, w) if w > 1 else out.view(dt).reshape(n)


def baked_groups(path, attribute="_CURVATURE"):
    """Per baked mesh of a GLB the bake wrote: (positions float32 (n, 3), triangles (m, 3), values)
    in the order the bake decodes them (distinct POSITION accessors in primitive order, offsets).
    Meshes the minimal reader cannot decode raise Unsupported only for themselves (skipped)."""
    doc, bin_ = read_glb(path)
    owners = {}
    for m, mesh in enumerate(doc.get("meshes", [])):
        for p in mesh["primitives"]:
            owners.setdefault(p["attributes"].get("POSITION"), set()).add(m)
    groups = []
    for m, mesh in enumerate(doc.get("meshes", [])):
        prims = [p for p in mesh["primitives"] if attribute in p["attributes"]]
        if not prims:
            continue
        try:
            if any(len(owners[p["attributes"]["POSITION"]]) > 1 for p in prims):
                raise Unsupported("POSITION shared across meshes")
            slots, pos, vals, tris, seen = {}, [], [], [], set()
            for p in prims:
                if p.get("mode", 4) != 4:
                    raise Unsupported("not a triangle list")
                key = (p["attributes"]["POSITION"], p.get("indices"))
                if key in seen:
                    continue
                seen.add(key)
                a = p["attributes"]["POSITION"]
                if a not in slots:
                    slots[a] = sum(len(x) for x in pos)
                    x = accessor(doc, bin_, a)
                    if x.dtype != np.float32:
                        raise Unsupported("quantized POSITION")
                    pos.append(x)
                    vals.append(accessor(doc, bin_, p["attributes"][attribute]))
                n = doc["accessors"][a]["count"]
                idx = accessor(doc, bin_, p["indices"]).astype(np.int64) if "indices" in p else np.arange(n)
                tris.append(idx[: len(idx) // 3 * 3].reshape(-1, 3) + slots[a])
            groups.append((m, np.concatenate(pos), np.concatenate(tris), np.concatenate(vals)))
        except Unsupported:
            continue
    return groups


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32).view(np.uint32)


def torus(R=1.0, r=0.35, nu=48, nv=24, dtype=np.float64):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, nu, endpoint=False), np.linspace(0, 2 * np.pi, nv, endpoint=False), indexing="ij")
    p = np.stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a, b = i * nv + j, ((i + 1) % nu) * nv + j
    c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
    f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return p.astype(np.float32).astype(dtype), f.astype(np.int64)


def uv_sphere(radius=1.0, nu=32, nv=16, dtype=np.float64):
    """A UV sphere with a seam (the first column repeated), so the weld has work to do."""
    th = np.linspace(0, np.pi, nv + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, nu + 1)
    t, q = np.meshgrid(th, ph, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(q), np.sin(t) * np.sin(q), np.cos(t)], -1).reshape(-1, 3) * radius
    p = np.concatenate([[[0, 0, radius]], ring, [[0, 0, -radius]]])
    w = nu + 1
    idx = lambda r, c: 1 + r * w + c
    f = [[0, idx(0, c), idx(0, c + 1)] for c in range(nu)]
    for r in range(nv - 2):
        for c in range(nu):
            f += [[idx(r, c), idx(r + 1, c), idx(r + 1, c + 1)], [idx(r, c), idx(r + 1, c + 1), idx(r, c + 1)]]
    s = len(p) - 1
    f += [[s, idx(nv - 2, c + 1), idx(nv - 2, c)] for c in range(nu)]
    return p.astype(np.float32).astype(dtype), np.array(f, dtype=np.int64)
