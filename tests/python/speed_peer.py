#!/usr/bin/env python3
"""libigl `principal_curvature` radius 2, timed in-process, for `curvbake bench --speed`.

    .venv/bin/python tests/python/speed_peer.py DIR [--repeats N]

DIR holds positions.npy (V x 3 f64), triangles.npy (T x 3 u32), analytic.npy (V f64, the exact H)
and mask.npy (V u8, scored vertices), written by the bench. Prints one JSON object: the median
seconds of the library call over the runs and its error in the core's metric on |H|
(sqrt(mean((|h| - |H|)^2)) / mean(|H|) over the mask), as tests/python/peers.py scores it.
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


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("dir", type=Path)
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    import igl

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
