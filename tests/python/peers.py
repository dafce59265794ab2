#!/usr/bin/env python3
"""curvbake against its peers, on the same meshes, in the same run.

    .venv/bin/python tests/python/peers.py [--sizes 10k,100k,1M] [--out bench/results]

1. Runs `curvbake-bench --export-meshes WORK` (crates/bench; $CURVBAKE_BENCH_BIN or
   target/release/curvbake-bench) (the full accuracy-vs-time sweep, which also
   writes bench/results/bench.{md,csv,json} and the plots) so curvbake's figures and the exact
   meshes it measured come from this run.
2. On those meshes, times and scores libigl `principal_curvature` (radius 2 and 5; H = (k1+k2)/2)
   and MeshLab (pymeshlab) Quadric Fitting and discrete (Meyer) mean curvature, each MeshLab filter
   in a child process (some abort the interpreter on degenerate input).
3. Times a whole `curvbake bake` of the largest sphere as .glb through the CLI.
4. Writes bench/results/peers.md and peers.json: absolute figures, ratios (peer over curvbake)
   and the issue's targets, each marked PASS or MISS with the numbers behind it.

All errors use the curvature core's metric on |H| (sign conventions differ between tools:
MeshLab's and libigl's signs depend on orientation, so |H| is compared; the scale of each tool's
H is checked on the clean sphere, where H = 1). Peers run single-threaded (they have no thread
option); curvbake uses every core of the machine, as a user would run it, and the thread count
is stated.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _meshes as M  # noqa: E402

TWO_RING = "quadric-d2-rings2"
DEFAULT = "preset-balanced"
PEERS = ["libigl-r2", "libigl-r5", "meshlab-quadric", "meshlab-meyer"]


def parse_size(text: str) -> int:
    t = text.strip().lower()
    factor = 1_000 if t.endswith("k") else 1_000_000 if t.endswith("m") else 1
    return int(t.rstrip("km")) * factor


def run_libigl(radius: int, V: np.ndarray, F: np.ndarray, repeats: int) -> tuple[np.ndarray, float]:
    """libigl principal_curvature H = (k1 + k2) / 2 and its median seconds over `repeats` runs."""
    import igl

    F64 = np.ascontiguousarray(F, dtype=np.int64)
    times, values = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        _, _, pv1, pv2, _ = igl.principal_curvature(V, F64, radius)
        times.append(time.perf_counter() - start)
        values = 0.5 * (pv1 + pv2)
    return np.asarray(values, dtype=np.float64), statistics.median(times)


def run_peers(V: np.ndarray, F: np.ndarray, repeats: int) -> dict:
    """Every peer on one mesh: {name: (values, median seconds)}; MeshLab in one child process."""
    out = {"libigl-r2": run_libigl(2, V, F, repeats), "libigl-r5": run_libigl(5, V, F, repeats)}
    ml = M.meshlab_curvatures(V, F, ["quadric", "meyer"], repeats)
    out["meshlab-quadric"], out["meshlab-meyer"] = ml["quadric"], ml["meyer"]
    return out


def time_bake(glb: Path, out: Path, flags: list[str], repeats: int, budget: float = 10.0) -> float:
    """Median CLI wall time of up to `repeats` bakes (fewer once they took `budget` seconds)."""
    times = []
    while len(times) < max(1, repeats) and (not times or sum(times) < budget):
        start = time.perf_counter()
        M.run_curvbake("bake", str(glb), "-o", str(out), *flags)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def fmt(x: float) -> str:
    if x is None or not np.isfinite(x):
        return "–"
    if x == 0:
        return "0"
    digits = max(0, 2 - int(np.floor(np.log10(abs(x)))))
    return f"{x:.{digits}f}"


def verdict(ok) -> str:
    """PASS / MISS, or `not measured` when the run had no mesh of the target's size (None)."""
    if ok is None:
        return "not measured (no mesh of >= 500k vertices in this run)"
    return "PASS" if ok else "**MISS**"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="10k,100k,1M")
    ap.add_argument("--out", default="bench/results", type=Path)
    ap.add_argument("--all-peers-up-to", default="300k", help="above this size peers run only on --large-surfaces")
    ap.add_argument("--large-surfaces", default="sphere")
    ap.add_argument("--bench-args", default="", help="extra arguments for curvbake-bench (e.g. --quick)")
    ap.add_argument("--work", type=Path, help="keep the exported meshes here (default: a temp dir, removed)")
    ap.add_argument("--peer-repeats", type=int, default=3, help="runs per peer below 50k vertices (1 above)")
    ap.add_argument("--bake-repeats", type=int, default=3)
    args = ap.parse_args()

    work = args.work or Path(tempfile.mkdtemp(prefix="curvbake-peers-"))
    export = work / "meshes"
    if export.exists():
        shutil.rmtree(export)
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        return run(args, work, export)
    finally:
        if args.work is None:
            shutil.rmtree(work, ignore_errors=True)


def run(args, work: Path, export: Path) -> int:
    started = time.time()
    bench_cmd = [
        "--sizes", args.sizes, "--out", str(args.out), "--export-meshes", str(export),
        *args.bench_args.split(),
    ]
    print("peers: curvbake-bench " + " ".join(bench_cmd), file=sys.stderr, flush=True)
    proc = subprocess.run([M.bench_bin(), *bench_cmd], text=True, stdout=subprocess.PIPE)
    if proc.returncode != 0:
        raise SystemExit(f"curvbake-bench failed with exit code {proc.returncode}")
    bench = json.loads((args.out / "bench.json").read_text())
    threads = bench["machine"]["threads"]
    manifest = M.load_export(export)
    by_key = {}
    for r in bench["records"]:
        by_key[(r["size"], r["surface"], r["noise"], r["setting"])] = r

    limit = parse_size(args.all_peers_up_to)
    large_surfaces = set(args.large_surfaces.split(","))
    cases = []
    for case in manifest["cases"]:
        if case["vertices"] > limit and case["surface"] not in large_surfaces:
            continue
        arrays = case["load"]()
        V, F, H, mask = arrays["positions"], arrays["triangles"], arrays["analytic"], arrays["mask"]
        n = len(V)
        repeats = args.peer_repeats if n < 50_000 else 1
        entry = {k: case[k] for k in ("size", "surface", "noise", "vertices")}
        entry["peers"] = {}
        print(f"peers: {case['dir']} ({n} vertices, {repeats} runs each) ...", file=sys.stderr, flush=True)
        results = run_peers(V, F, repeats)
        for peer in PEERS:
            h, seconds = results[peer]
            entry["peers"][peer] = {
                "error": M.relative_error(h, H, mask),
                "error_p95": M.relative_error_p95(h, H, mask),
                "ns_per_vertex": seconds / n * 1e9,
                "seconds": seconds,
                "repeats": repeats,
                "finite": bool(np.all(np.isfinite(h))),
                # Scale/sign check: mean signed h over mean signed H (1.0 = same convention).
                "mean_ratio": float(np.mean(h[mask]) / np.mean(H[mask])),
            }
        entry["curvbake"] = {}
        for (size, surface, noise, setting), r in by_key.items():
            if (size, surface, noise) == (case["size"], case["surface"], case["noise"]):
                entry["curvbake"][setting] = {
                    "error": r["error"], "error_p95": r["error_p95"], "ns_per_vertex": r["ns_per_vertex"],
                    "seconds": r["seconds_median"],
                }
        # The Python metric must reproduce curvbake's own on the exported estimates.
        for setting in case["estimates"]:
            ours = M.relative_error(arrays["h:" + setting], H, mask)
            theirs = entry["curvbake"][setting]["error"]
            if not np.isclose(ours, theirs, rtol=1e-6, atol=1e-12):
                raise SystemExit(f"metric mismatch on {case['dir']} {setting}: python {ours} vs curvbake {theirs}")
        cases.append(entry)

    # Whole-file bake of the largest sphere, through the CLI.
    spheres = [c for c in manifest["cases"] if c["surface"] == "sphere" and c["noise"] == 0]
    bake = None
    if spheres:
        big = max(spheres, key=lambda c: c["vertices"])
        arrays = big["load"]()
        glb, out = work / "big-sphere.glb", work / "big-sphere-baked.glb"
        M.write_glb(glb, arrays["positions"], arrays["triangles"])
        bake = {"vertices": big["vertices"], "size": big["size"], "input_bytes": glb.stat().st_size, "runs": {}}
        # `--preset fast` is exactly the quadric degree-2 2-ring fit (see Options::from_preset).
        for label, flags in [("default (balanced)", []), ("--preset fast (quadric 2-ring)", ["--preset", "fast"]),
                             ("--preset accurate", ["--preset", "accurate"])]:
            print(f"peers: bake {glb.name} {label} ...", file=sys.stderr, flush=True)
            bake["runs"][label] = time_bake(glb, out, flags, args.bake_repeats)

    # Per-core view: the 2-ring on one thread, clean spheres, against single-threaded libigl.
    single = []
    one_dir = work / "one-thread"
    M.run_bench("--sizes", args.sizes, "--surfaces", "sphere", "--noise", "0", "--threads", "1",
                "--only", TWO_RING, "--out", str(one_dir), "-q", timeout=3600)
    for r in json.loads((one_dir / "bench.json").read_text())["records"]:
        c = next((c for c in cases if (c["size"], c["surface"], c["noise"]) == (r["size"], "sphere", 0.0)), None)
        if c is not None:
            single.append({"size": r["size"], "vertices": r["vertices"], "curvbake_ns_per_vertex": r["ns_per_vertex"],
                           "libigl_r2_ns_per_vertex": c["peers"]["libigl-r2"]["ns_per_vertex"],
                           "speedup": c["peers"]["libigl-r2"]["ns_per_vertex"] / r["ns_per_vertex"]})

    report = build_report(bench, cases, bake, threads, time.time() - started)
    report["single_thread"] = single
    (args.out / "peers.json").write_text(json.dumps(report, indent=1) + "\n")
    (args.out / "peers.md").write_text(markdown(report))
    print(str(args.out / "peers.md"))
    print(str(args.out / "peers.json"))
    return 0


def mean(xs):
    xs = list(xs)
    return float(np.mean(xs)) if xs else float("nan")


def gmean(xs):
    """Geometric mean, as curvbake-bench summarises errors over surfaces (relative errors
    span orders of magnitude between surfaces; an arithmetic mean is the saddle's alone)."""
    xs = list(xs)
    return float(np.exp(np.mean(np.log(xs)))) if xs else float("nan")


def build_report(bench, cases, bake, threads, seconds) -> dict:
    targets = []
    groups = {}
    for c in cases:
        groups.setdefault((c["size"], c["noise"]), []).append(c)

    # Target 1: quadric 2-ring >= 20x faster than libigl radius 2, at no worse error (<= 1.02x:
    # libigl's radius-2 k-ring fit is the same estimator, so equal errors are expected).
    for (size, noise), cs in sorted(groups.items(), key=lambda kv: (parse_size(kv[0][0]), kv[0][1])):
        if not all(TWO_RING in c["curvbake"] for c in cs):
            continue
        speed = [c["peers"]["libigl-r2"]["ns_per_vertex"] / c["curvbake"][TWO_RING]["ns_per_vertex"] for c in cs]
        err = [c["curvbake"][TWO_RING]["error"] / c["peers"]["libigl-r2"]["error"] for c in cs]
        targets.append({
            "target": "quadric 2-ring >= 20x faster than libigl r2 at no worse error (<= 1.02x)",
            "size": size, "noise": noise, "surfaces": [c["surface"] for c in cs],
            "min_speedup": min(speed), "max_error_ratio": max(err),
            "pass": min(speed) >= 20 and max(err) <= 1.02,
        })

    # Target 2: on ~1M vertices the 2-ring fit <= 0.3 s; a whole .glb bake <= 1 s.
    recs = [r for r in bench["records"] if r["setting"] == TWO_RING]
    if recs:
        top = max(r["vertices"] for r in recs)
        big = [r for r in recs if r["size"] == next(q["size"] for q in recs if q["vertices"] == top)]
        worst = max(big, key=lambda r: r["seconds_median"] / r["vertices"] * 1e6)
        # Seconds scaled to exactly 1M vertices (sizes are the analytic resolutions nearest 1M).
        per_million = [r["seconds_median"] / r["vertices"] * 1e6 for r in big]
        targets.append({
            "target": "quadric 2-ring fit on 1M vertices <= 0.3 s",
            "size": big[0]["size"], "vertices": sorted({r["vertices"] for r in big}),
            "seconds_per_million_max": max(per_million),
            "seconds_per_million_median": float(np.median(per_million)), "seconds_per_million_by_surface":
                {r["surface"] + f" n{r['noise']}": r["seconds_median"] / r["vertices"] * 1e6 for r in big},
            "worst_case": f"{worst['surface']} noise {worst['noise']}",
            "pass": max(per_million) <= 0.3 if top >= 500_000 else None,
        })
    if bake:
        per_million = {k: v / bake["vertices"] * 1e6 for k, v in bake["runs"].items()}
        targets.append({
            "target": "whole .glb bake of 1M vertices <= 1 s (CLI wall time, read + estimate + write)",
            "vertices": bake["vertices"], "seconds": bake["runs"], "seconds_per_million": per_million,
            "pass": per_million["default (balanced)"] <= 1.0 if bake["vertices"] >= 500_000 else None,
        })

    # Target 3: per noise level, the best curvbake setting no slower than libigl r2 (on every
    # surface) has at most half the error of libigl's and MeshLab's best (geometric means over
    # the surfaces, as in curvbake-bench's summary).
    best_rows = []
    for (size, noise), cs in sorted(groups.items(), key=lambda kv: (parse_size(kv[0][0]), kv[0][1])):
        settings = set.intersection(*(set(c["curvbake"]) for c in cs))
        eligible = [s for s in settings if all(
            c["curvbake"][s]["ns_per_vertex"] <= c["peers"]["libigl-r2"]["ns_per_vertex"] for c in cs)]
        if not eligible:
            continue
        best = min(eligible, key=lambda s: gmean(c["curvbake"][s]["error"] for c in cs))
        best_err = gmean(c["curvbake"][best]["error"] for c in cs)
        libigl = min(gmean(c["peers"][p]["error"] for c in cs) for p in ("libigl-r2", "libigl-r5"))
        meshlab = min(gmean(c["peers"][p]["error"] for c in cs) for p in ("meshlab-quadric", "meshlab-meyer"))
        per_surface = {c["surface"]: {"curvbake": c["curvbake"][best]["error"],
                                      "libigl_best": min(c["peers"][p]["error"] for p in ("libigl-r2", "libigl-r5")),
                                      "meshlab_best": min(c["peers"][p]["error"] for p in ("meshlab-quadric", "meshlab-meyer"))}
                       for c in cs}
        row = {
            "target": "best curvbake setting within libigl r2's time has <= 1/2 of libigl's and MeshLab's best error",
            "size": size, "noise": noise, "setting": best, "error": best_err,
            "libigl_best_error": libigl, "meshlab_best_error": meshlab,
            "ratio_to_libigl": best_err / libigl, "ratio_to_meshlab": best_err / meshlab,
            "per_surface": per_surface,
            "pass": best_err <= 0.5 * libigl and best_err <= 0.5 * meshlab,
        }
        targets.append(row)
        best_rows.append(row)

    return {
        "machine": bench["machine"], "bench_command": bench["command"], "command": " ".join(sys.argv), "curvbake_threads": threads,
        "peer_threads": 1, "seconds": seconds, "cases": cases, "bake": bake, "targets": targets,
        "note": "errors: sqrt(mean((|h|-|H|)^2))/mean(|H|) over interior vertices; times: median wall time "
                "(peers: the library call only, MeshLab's filter timed inside its child process; curvbake: "
                "the whole estimate call, median of the bench's runs).",
    }


def markdown(rep) -> str:
    m = rep["machine"]
    out = ["# curvbake against libigl and MeshLab\n"]
    # The provenance lines bench/README.md's generator requires (crates/bench/src/readme.rs).
    out.append(f"- Machine: {m['cpu']} ({m['logical_cores']} logical cores, {m['threads']} threads, {m['os']}), "
               f"curvbake {m['curvbake_version']}; load average {m['load_average_start']} at the start, "
               f"{m['load_average_end']} at the end of the sweep")
    out.append(f"- Date: {m['date']}")
    out.append(f"- Command: `.venv/bin/python {rep['command']}`\n")
    out.append(
        f"Same meshes, same run. curvbake on "
        f"{rep['curvbake_threads']} threads; libigl 2.6.3 and pymeshlab 2025.7 single-threaded (no thread option). "
        f"Errors: core metric on |H|, interior vertices. Ratios are peer / curvbake: a time ratio of 30 means "
        f"the peer takes 30x longer; an error ratio of 2 means twice curvbake's error. "
        f"Reproduce: `.venv/bin/python tests/python/peers.py` ({rep['seconds'] / 60:.0f} min here).\n"
    )
    out.append("## Targets\n")
    out.append("| target | where | measured | verdict |\n|---|---|---|---|")
    for t in rep["targets"]:
        if "min_speedup" in t:
            where = f"{t['size']}, noise {t['noise']}"
            got = f"speed-up ≥ {t['min_speedup']:.1f}x, error ratio ≤ {t['max_error_ratio']:.3f}"
        elif "seconds_per_million_max" in t:
            where = f"{t['size']} ({', '.join(map(str, t['vertices']))} vertices)"
            got = (f"{t['seconds_per_million_max']:.3f} s per 1M vertices in the worst of {len(t['seconds_per_million_by_surface'])} "
                   f"meshes ({t['worst_case']}), median {t['seconds_per_million_median']:.3f} s")
        elif "seconds_per_million" in t:
            where = f"{t['vertices']} vertices"
            got = ", ".join(f"{k}: {v:.2f} s ({t['seconds_per_million'][k]:.2f} s/1M)" for k, v in t["seconds"].items())
        else:
            where = f"{t['size']}, noise {t['noise']}"
            got = (f"`{t['setting']}` {fmt(t['error'])} vs libigl {fmt(t['libigl_best_error'])} "
                   f"({t['ratio_to_libigl']:.2f}x), MeshLab {fmt(t['meshlab_best_error'])} ({t['ratio_to_meshlab']:.2f}x)")
        out.append(f"| {t['target']} | {where} | {got} | {verdict(t['pass'])} |")
    out.append("")

    groups = {}
    for c in rep["cases"]:
        groups.setdefault((c["size"], c["noise"]), []).append(c)
    for (size, noise), cs in sorted(groups.items(), key=lambda kv: (parse_size(kv[0][0]), kv[0][1])):
        label = "clean" if noise == 0 else f"noise σ={noise}·edge"
        surfaces = ", ".join(f"{c['surface']} {c['vertices']}" for c in cs)
        out.append(f"## {size}, {label} ({surfaces})\n")
        out.append("Errors: geometric means over the surfaces; ns/vertex: arithmetic means. "
                   "Ratios are peer (or setting) over curvbake quadric 2-ring and over the default preset (balanced).\n")
        out.append("| method | error | p95 | ns/vertex | time ÷ 2-ring | error ÷ 2-ring | time ÷ balanced | error ÷ balanced |")
        out.append("|---|---:|---:|---:|---:|---:|---:|---:|")
        ref2 = [c["curvbake"].get(TWO_RING) for c in cs]
        refb = [c["curvbake"].get(DEFAULT) for c in cs]
        rows = [(f"curvbake `{s}`", [c["curvbake"].get(s) for c in cs])
                for s in ("preset-fast", "preset-balanced", "preset-accurate", TWO_RING, "cotan")]
        rows += [(p, [c["peers"][p] for c in cs]) for p in PEERS]
        for name, rs in rows:
            if any(r is None for r in rs):
                continue

            def ratio(key, refs):
                if any(r is None for r in refs):
                    return "–"
                avg = gmean if key == "error" else mean
                return fmt(avg(r[key] for r in rs) / avg(q[key] for q in refs))

            out.append(
                f"| {name} | {fmt(gmean(r['error'] for r in rs))} | {fmt(gmean(r['error_p95'] for r in rs))} | "
                f"{mean(r['ns_per_vertex'] for r in rs):.0f} | {ratio('ns_per_vertex', ref2)} | {ratio('error', ref2)} | "
                f"{ratio('ns_per_vertex', refb)} | {ratio('error', refb)} |"
            )
        out.append("")
        out.append("Per surface (error):\n")
        names = ["preset-balanced", TWO_RING] + PEERS
        out.append("| surface | " + " | ".join(names) + " |")
        out.append("|---|" + "---:|" * len(names))
        for c in cs:
            vals = [c["curvbake"].get(n) or c["peers"].get(n) for n in names]
            out.append(f"| {c['surface']} | " + " | ".join(fmt(v["error"]) if v else "–" for v in vals) + " |")
        out.append("")
    if rep.get("single_thread"):
        out.append("## Per core: quadric 2-ring on one thread (clean sphere)\n")
        out.append("| size | vertices | curvbake 1 thread ns/vertex | libigl r2 ns/vertex | libigl ÷ curvbake |\n|---|---:|---:|---:|---:|")
        for r in rep["single_thread"]:
            out.append(f"| {r['size']} | {r['vertices']} | {r['curvbake_ns_per_vertex']:.0f} | {r['libigl_r2_ns_per_vertex']:.0f} | {r['speedup']:.1f} |")
        out.append("")
    scale = [c for c in rep["cases"] if c["surface"] == "sphere" and c["noise"] == 0]
    if scale:
        out.append("## Sign and scale check (clean sphere, H = +1)\n")
        out.append("| size | " + " | ".join(PEERS) + " |\n|---|" + "---:|" * len(PEERS))
        for c in scale:
            out.append(f"| {c['size']} | " + " | ".join(f"{c['peers'][p]['mean_ratio']:.4f}" for p in PEERS) + " |")
        out.append("\nMean signed peer H over the analytic H: 1.0 means same sign and scale (no factor 2).\n")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.exit(main())
