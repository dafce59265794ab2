"""Benchmarks of the curvbake Python package (results: bench/results/python.md).

1. Calling overhead of curvbake.curvature() at ~100k vertices, relative to the library's estimate
   (topology + estimator, timed inside the call): the binding's own (the Python call's wall time
   minus the library call `curvbake::arrays::curvature`, timed around it), and the whole call's
   (wall minus the estimate: the binding plus the bake's weld, vertex-order check and scatter).
2. bake_many files/s on 100 small files vs the CLI's `curvbake bake DIR --out-dir`, paired runs
   (alternating, so machine load hits both alike), the ratio per pair.

Usage: python crates/python/bench/bench_python.py [--reps 7] [--bin target/release/curvbake]
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import curvbake  # noqa: E402
from conftest import torus, uv_sphere, write_glb  # noqa: E402


def overhead(reps: int):
    p, f = uv_sphere(1.0, 447, 224)  # 99,682 welded vertices (+ a seam column)
    rows = []
    for preset in ("fast", "auto", "accurate"):
        curvbake._curvbake.curvature(p, f, preset)  # warm-up
        binding, whole, walls, ests = [], [], [], []
        for _ in range(reps):
            t = time.perf_counter()
            *_, info = curvbake._curvbake.curvature(p, f, preset)
            wall = time.perf_counter() - t
            est = info["estimate_seconds"]
            walls.append(wall)
            ests.append(est)
            binding.append((wall - info["library_seconds"]) / est)
            whole.append((wall - est) / est)
        rows.append((preset, len(p), statistics.median(walls), statistics.median(ests),
                     statistics.median(binding), statistics.median(whole)))
    return rows


def files_per_second(binary: str, reps: int):
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        src = d / "in"
        src.mkdir()
        for i in range(100):
            p, f = torus(1.0, 0.3, 24 + i % 16, 12 + i % 8) if i % 2 else uv_sphere(1.0, 20 + i % 16, 10 + i % 8)
            write_glb(src / f"a{i:03d}.glb", p, f)
        cli_t, py_t, ratios = [], [], []
        for _ in range(reps):
            for out in (d / "cli", d / "py"):
                shutil.rmtree(out, ignore_errors=True)
            t = time.perf_counter()
            subprocess.run([binary, "bake", str(src), "--out-dir", str(d / "cli"), "-q", "--summary", str(d / "s.json")], check=True)
            c = time.perf_counter() - t
            t = time.perf_counter()
            entries = curvbake.bake_many([src], d / "py")
            py = time.perf_counter() - t
            assert all(e["status"] == "ok" for e in entries)
            cli_t.append(c)
            py_t.append(py)
            ratios.append(py / c)
        return 100 / statistics.median(cli_t), 100 / statistics.median(py_t), statistics.median(ratios)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--bin", default=str(Path(__file__).resolve().parents[3] / "target" / "release" / "curvbake"))
    a = ap.parse_args()
    print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}; python {platform.python_version()}, numpy {np.__version__}, curvbake {curvbake.__version__}")
    print(f"date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print("command: python crates/python/bench/bench_python.py " + " ".join(sys.argv[1:]))
    print()
    print("| preset | vertices | curvature() wall | library estimate | binding overhead / estimate | (wall - estimate) / estimate |")
    print("| --- | --- | --- | --- | --- | --- |")
    for preset, n, wall, est, b, w in overhead(a.reps):
        print(f"| {preset} | {n} | {wall * 1e3:.1f} ms | {est * 1e3:.1f} ms | {b * 100:.2f} % | {w * 100:.1f} % |")
    print("(medians over the runs; overheads are medians of per-run ratios)")
    print()
    cli, py, ratio = files_per_second(a.bin, a.reps)
    print("| 100 small GLBs (300-1000 vertices) | files/s (median) |")
    print("| --- | --- |")
    print(f"| `curvbake bake DIR --out-dir` (CLI, new process) | {cli:.0f} |")
    print(f"| `curvbake.bake_many([DIR], out)` (in-process) | {py:.0f} |")
    print(f"| time ratio bake_many / CLI (median of pairs) | {ratio:.2f} |")


if __name__ == "__main__":
    main()
