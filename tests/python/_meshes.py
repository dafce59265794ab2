"""Shared helpers for the peer comparison and the MeshLab / open3d cross-checks.

- ``read_glb`` / ``glb_primitives``: a minimal GLB reader (JSON + BIN chunk, accessors by
  component type), so the tests see exactly the bytes curvbake wrote.
- ``read_obj``: OBJ ``v`` positions and triangles in file order (the welded mesh curvbake
  estimates on), without any library re-indexing.
- ``relative_error`` / ``relative_error_p95``: the curvature core's error metric on |H|.
- ``meshlab_curvatures``: MeshLab filters run in a child process (see _meshlab_worker.py).
- ``load_export``: the analytic meshes written by ``curvbake-bench --export-meshes DIR``.
- ``match_by_position``: maps split vertices (glTF seams) to welded ones.
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent

_COMPONENT = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def curvbake_bin() -> str:
    """The curvbake binary for scripts run outside pytest (peers.py): $CURVBAKE_BIN or the
    release build. Tests pass conftest's `curvbake_exe` fixture to `run_curvbake` instead."""
    path = os.environ.get("CURVBAKE_BIN") or str(REPO / "target" / "release" / "curvbake")
    if not Path(path).is_file():
        raise FileNotFoundError(f"curvbake binary not found at {path}; run `cargo build --release`")
    return path


def bench_bin() -> str:
    """The developer bench binary (crates/bench): $CURVBAKE_BENCH_BIN or the release build."""
    path = os.environ.get("CURVBAKE_BENCH_BIN") or str(REPO / "target" / "release" / "curvbake-bench")
    if not Path(path).is_file():
        raise FileNotFoundError(f"curvbake-bench not found at {path}; run `cargo build --release --bin curvbake-bench`")
    return path


def run_bench(*args, exe=None, timeout: float = 600) -> subprocess.CompletedProcess:
    """Runs `curvbake-bench` (`exe`, default `bench_bin()`); raises with its stderr when it exits
    non-zero."""
    proc = subprocess.run([str(exe or bench_bin()), *map(str, args)], capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"curvbake-bench {' '.join(map(str, args))} failed ({proc.returncode}): {proc.stderr.strip()}")
    return proc


def run_curvbake(*args, exe=None, timeout: float = 600) -> subprocess.CompletedProcess:
    """Runs the curvbake CLI (`exe`, default `curvbake_bin()`); raises with its stderr when it
    exits non-zero."""
    proc = subprocess.run([str(exe or curvbake_bin()), *map(str, args)], capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"curvbake {' '.join(map(str, args))} failed ({proc.returncode}): {proc.stderr.strip()}")
    return proc


# --- GLB --------------------------------------------------------------------------------------


def read_glb(path) -> tuple[dict, bytes]:
    """Returns (JSON document, BIN chunk bytes) of a .glb file; checks magic and chunk lengths."""
    data = Path(path).read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2 or length != len(data):
        raise ValueError(f"{path}: not a GLB 2.0 file of {len(data)} bytes (header {magic!r} v{version} len {length})")
    offset, doc, binary = 12, None, b""
    while offset < len(data):
        chunk_len, chunk_type = struct.unpack_from("<II", data, offset)
        body = data[offset + 8 : offset + 8 + chunk_len]
        if chunk_type == 0x4E4F534A:
            doc = json.loads(body.decode("utf-8"))
        elif chunk_type == 0x004E4942:
            binary = body
        offset += 8 + chunk_len
    if doc is None:
        raise ValueError(f"{path}: no JSON chunk")
    return doc, binary


def read_accessor(doc: dict, binary: bytes, index: int) -> np.ndarray:
    """Accessor `index` of a GLB (buffer 0 = BIN chunk) as an array of shape (count, width)."""
    acc = doc["accessors"][index]
    if "sparse" in acc or "bufferView" not in acc:
        raise ValueError(f"accessor {index}: sparse or view-less accessors are not needed here")
    view = doc["bufferViews"][acc["bufferView"]]
    if view["buffer"] != 0 or "uri" in doc["buffers"][0]:
        raise ValueError(f"accessor {index}: data not in the GLB BIN chunk")
    dtype = np.dtype(_COMPONENT[acc["componentType"]])
    width = _WIDTH[acc["type"]]
    count = acc["count"]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    stride = view.get("byteStride", 0) or dtype.itemsize * width
    rows = np.ndarray(
        shape=(count, width), dtype=dtype, buffer=binary, offset=start, strides=(stride, dtype.itemsize)
    )
    return np.array(rows)


def glb_primitives(path, attribute: str = "_CURVATURE") -> list[dict]:
    """Every triangle primitive of a GLB: positions (n,3), triangles (m,3) and `attribute` (n,) or None."""
    doc, binary = read_glb(path)
    out = []
    for m, mesh in enumerate(doc.get("meshes", [])):
        for p, prim in enumerate(mesh["primitives"]):
            if prim.get("mode", 4) != 4:
                continue
            attrs = prim["attributes"]
            pos = read_accessor(doc, binary, attrs["POSITION"]).astype(np.float64)
            if "indices" in prim:
                tri = read_accessor(doc, binary, prim["indices"]).reshape(-1, 3).astype(np.int64)
            else:
                tri = np.arange(len(pos), dtype=np.int64).reshape(-1, 3)
            values = None
            if attribute in attrs:
                values = read_accessor(doc, binary, attrs[attribute])[:, 0].astype(np.float64)
            out.append({"mesh": m, "primitive": p, "positions": pos, "triangles": tri, "values": values, "json": prim})
    return out


# --- OBJ --------------------------------------------------------------------------------------


def read_obj(path) -> tuple[np.ndarray, np.ndarray]:
    """OBJ `v` positions (file order) and faces as triangles (polygons fanned; enough for the
    all-triangle fixtures used here, which this checks). Indices are 0-based into `v`."""
    verts, tris = [], []
    for line in Path(path).read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = [int(c.split("/")[0]) for c in parts[1:]]
            idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
            if len(idx) != 3:
                raise ValueError(f"{path}: non-triangle face {line!r}; the cross-check needs triangle meshes")
            tris.append(idx)
    return np.asarray(verts, dtype=np.float64), np.asarray(tris, dtype=np.int64)


# --- error metric -----------------------------------------------------------------------------


def relative_error(h: np.ndarray, H: np.ndarray, mask: np.ndarray | None = None) -> float:
    """The core's metric: sqrt(mean((|h| - |H|)^2)) / mean(|H|) over the masked vertices."""
    h, H = np.abs(np.asarray(h, np.float64)), np.abs(np.asarray(H, np.float64))
    if mask is not None:
        h, H = h[mask], H[mask]
    return float(np.sqrt(np.mean((h - H) ** 2)) / np.mean(H))


def relative_error_p95(h: np.ndarray, H: np.ndarray, mask: np.ndarray | None = None) -> float:
    """95th percentile of ||h| - |H|| over mean(|H|), on the masked vertices."""
    h, H = np.abs(np.asarray(h, np.float64)), np.abs(np.asarray(H, np.float64))
    if mask is not None:
        h, H = h[mask], H[mask]
    return float(np.percentile(np.abs(h - H), 95) / np.mean(H))


def pearson(a: np.ndarray, b: np.ndarray) -> float:
    a = np.asarray(a, np.float64) - np.mean(a)
    b = np.asarray(b, np.float64) - np.mean(b)
    return float(np.dot(a, b) / np.sqrt(np.dot(a, a) * np.dot(b, b)))


# --- vertex matching --------------------------------------------------------------------------


def match_by_position(split: np.ndarray, welded: np.ndarray, tolerance: float) -> np.ndarray:
    """For each row of `split`, the index of the `welded` vertex at the same position.

    Raises when any split vertex has no welded vertex within `tolerance` (f32 rounding of
    glTF positions is ~1e-7 of the coordinate magnitude)."""
    from scipy.spatial import cKDTree

    dist, idx = cKDTree(welded).query(split)
    worst = float(dist.max()) if len(dist) else 0.0
    if worst > tolerance:
        raise AssertionError(f"split vertex {int(dist.argmax())} is {worst:g} from every welded vertex (> {tolerance:g})")
    return idx


# --- MeshLab in a child process ---------------------------------------------------------------


def meshlab_curvatures(V: np.ndarray, F: np.ndarray, methods, repeats: int = 1, timeout: float = 1800) -> dict:
    """MeshLab's per-vertex mean curvature for each of `methods` ('quadric' = Quadric Fitting,
    'meyer' = discrete Meyer), computed in one child Python process. Returns
    {method: (values, median filter seconds over `repeats` runs)}.

    Raises RuntimeError (with the child's stderr) when the child crashes or fails."""
    with tempfile.TemporaryDirectory(prefix="curvbake-meshlab-") as tmp:
        v_path, f_path = os.path.join(tmp, "V.npy"), os.path.join(tmp, "F.npy")
        np.save(v_path, np.ascontiguousarray(V, dtype=np.float64))
        np.save(f_path, np.ascontiguousarray(F, dtype=np.int32))
        proc = subprocess.run(
            [sys.executable, str(HERE / "_meshlab_worker.py"), v_path, f_path, tmp, str(repeats), *methods],
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        if proc.returncode != 0:
            raise RuntimeError(f"MeshLab {methods} child exited with {proc.returncode}: {proc.stderr.strip()[-2000:]}")
        timings = json.loads(proc.stdout.strip().splitlines()[-1])
        return {m: (np.load(os.path.join(tmp, f"{m}.npy")), float(np.median(timings[m]))) for m in methods}


def meshlab_mean_curvature(V: np.ndarray, F: np.ndarray, method: str) -> tuple[np.ndarray, float]:
    """One MeshLab method in a child process: (values, filter seconds). See `meshlab_curvatures`."""
    return meshlab_curvatures(V, F, [method])[method]


# --- bench export -----------------------------------------------------------------------------


def load_export(directory) -> dict:
    """The manifest written by `curvbake-bench --export-meshes DIR`, with array loaders.

    Each case in manifest["cases"] gains `load()` -> dict of numpy arrays (positions, triangles,
    analytic, mask and one `h:<setting>` entry per exported curvbake result)."""
    directory = Path(directory)
    manifest = json.loads((directory / "manifest.json").read_text())
    for case in manifest["cases"]:
        base = directory / case["dir"]

        def load(base=base, case=case):
            arrays = {name: np.load(base / f"{name}.npy") for name in ("positions", "triangles", "analytic", "mask")}
            arrays["mask"] = arrays["mask"].astype(bool)
            for setting in case.get("estimates", []):
                arrays["h:" + setting] = np.load(base / f"h_{setting}.npy")
            return arrays

        case["load"] = load
    return manifest


def write_glb(path, V: np.ndarray, F: np.ndarray) -> None:
    """Writes a minimal valid GLB: one mesh, one indexed triangle primitive (f32 POSITION with
    min/max, u32 indices), one node and scene. Used to time whole-file bakes of large meshes."""
    pos = np.ascontiguousarray(V, dtype=np.float32)
    idx = np.ascontiguousarray(F, dtype=np.uint32).reshape(-1)
    pos_bytes, idx_bytes = pos.tobytes(), idx.tobytes()
    binary = pos_bytes + idx_bytes
    binary += b"\0" * (-len(binary) % 4)
    doc = {
        "asset": {"version": "2.0", "generator": "curvbake tests/_meshes.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "buffers": [{"byteLength": len(binary)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos_bytes), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos_bytes), "byteLength": len(idx_bytes), "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3",
             "min": pos.min(axis=0).tolist(), "max": pos.max(axis=0).tolist()},
            {"bufferView": 1, "componentType": 5125, "count": len(idx), "type": "SCALAR"},
        ],
    }
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    with open(path, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, total))
        f.write(struct.pack("<II", len(text), 0x4E4F534A) + text)
        f.write(struct.pack("<II", len(binary), 0x004E4942) + binary)
