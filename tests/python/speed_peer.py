#!/usr/bin/env python3
"""libigl `principal_curvature` radius 2, timed in-process, for `curvbake-bench --speed`.

    .venv/bin/python tests/python/speed_peer.py DIR [--repeats N]
    .venv/bin/python tests/python/speed_peer.py --files LIST [--repeats N]

DIR holds positions.npy (V x 3 f64), triangles.npy (T x 3 u32), analytic.npy (V f64, the exact H)
and mask.npy (V u8, scored vertices), written by the bench. Prints one JSON object: the median
seconds of the library call over the runs and its error in the core's metric on |H|
(sqrt(mean((|h| - |H|)^2)) / mean(|H|) over the mask), as tests/python/peers.py scores it.

With --files, LIST is a text file of mesh paths (.obj or .glb, one per line): the files curvbake
bakes in the same run. One loop, in this one process, reads each file (OBJ with
`igl.read_triangle_mesh`, GLB with numpy from its BIN chunk) and runs `principal_curvature` on
it; the JSON gives the loop's median wall seconds over the runs, the read part of it, its CPU
seconds (all threads of this process), the files, vertices and bytes.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _meshes as M  # noqa: E402


def read_mesh(igl, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Positions (V x 3 f64) and triangles (T x 3 i64) of an OBJ (libigl's reader) or of the
    bench's plain GLB (POSITION accessor 0, indices accessor 1)."""
    if path.suffix.lower() == ".glb":
        doc, binary = M.read_glb(path)
        prim = doc["meshes"][0]["primitives"][0]
        V = M.read_accessor(doc, binary, prim["attributes"]["POSITION"]).astype(np.float64)
        F = M.read_accessor(doc, binary, prim["indices"]).reshape(-1, 3).astype(np.int64)
        return V, F
    return igl.read_triangle_mesh(str(path))


def run_files(igl, paths: list[Path], repeats: int) -> dict:
    """The read + estimate loop over `paths`, `repeats` times: medians of the whole loop and of
    its reads."""
    totals, reads, cpus, vertices = [], [], [], 0
    for _ in range(max(1, repeats)):
        start, cpu, read, vertices = time.perf_counter(), time.process_time(), 0.0, 0
        for path in paths:
            r0 = time.perf_counter()
            V, F = read_mesh(igl, path)
            read += time.perf_counter() - r0
            _, _, pv1, pv2, _ = igl.principal_curvature(V, np.ascontiguousarray(F, dtype=np.int64), 2)
            if not np.all(np.isfinite(pv1 + pv2)):
                raise SystemExit(f"{path}: libigl returned non-finite curvature")
            vertices += len(V)
        totals.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
        reads.append(read)
    return {"seconds": statistics.median(totals), "read_seconds": statistics.median(reads),
            "cpu_seconds": statistics.median(cpus), "files": len(paths), "vertices": vertices,
            "bytes": sum(p.stat().st_size for p in paths)}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("dir", type=Path, nargs="?")
    ap.add_argument("--files", type=Path, help="a text file listing .obj/.glb meshes, one per line")
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    import igl

    if args.files is not None:
        paths = [Path(line) for line in args.files.read_text().splitlines() if line.strip()]
        print(json.dumps(run_files(igl, paths, args.repeats)))
        return 0
    if args.dir is None:
        ap.error("give DIR or --files LIST")
    V = np.load(args.dir / "positions.npy")
    F = np.ascontiguousarray(np.load(args.dir / "triangles.npy"), dtype=np.int64)
    H = np.load(args.dir / "analytic.npy")
    mask = np.load(args.dir / "mask.npy").astype(bool)
    times, h = [], None
    for _ in range(max(1, args.repeats)):
        start = time.perf_counter()
        _, _, pv1, pv2, _ = igl.principal_curvature(V, F, 2)
        times.append(time.perf_counter() - start)
        h = 0.5 * (pv1 + pv2)
    print(json.dumps({"seconds": statistics.median(times), "error": M.relative_error(h, H, mask),
                      "vertices": len(V)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
