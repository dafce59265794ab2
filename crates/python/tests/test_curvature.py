"""curvbake.curvature on arrays: bit-identical to the CLI's bake, array layouts, bad arrays, no
copy of C-contiguous input, the GIL released, threads."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

import curvbake
from conftest import ROOT, baked_groups, bits, read_glb, run_cli, torus, uv_sphere, write_glb, write_obj

FIXTURES = sorted((ROOT / "fixtures" / "generated").glob("*.glb")) + sorted((ROOT / "fixtures" / "real-meshes").glob("*.obj"))
SETTINGS = [
    {"preset": "auto"},
    {"preset": "fast"},
    {"preset": "accurate", "normalize": "bbox"},
    {"preset": "fast", "method": "cotan"},
]


def cli_flags(s):
    out = ["--preset", s["preset"]]
    for k in ("method", "normalize"):
        if k in s:
            out += [f"--{k}", s[k]]
    return out


@pytest.mark.filterwarnings("ignore:group 0. the triangulation is too irregular for cotan")
@pytest.mark.parametrize("setting", SETTINGS, ids=lambda s: "-".join(s.values()))
def test_fixtures_bit_identical_to_the_cli(tmp_path, setting):
    compared = 0
    for fx in FIXTURES:
        out = tmp_path / (fx.stem + ".glb")
        r = run_cli("bake", fx, "-o", out, "--space", "mesh", "-q", *cli_flags(setting), check=False)
        if r.returncode != 0:
            continue  # fixtures the bake refuses (e.g. no surface) are not arrays cases
        for mesh, p, t, values in baked_groups(out):
            h = curvbake.curvature(p, t, **setting)
            assert np.array_equal(bits(h), bits(values)), f"{fx.name} mesh {mesh}: {np.abs(h - values).max()}"
            compared += 1
    assert compared >= 12, f"only {compared} meshes compared"


@pytest.mark.parametrize("fmt", ["glb", "obj"])
@pytest.mark.parametrize("preset", ["auto", "balanced"])
def test_written_mesh_bit_identical_to_the_cli(tmp_path, fmt, preset):
    p, f = uv_sphere(2.5, 40, 20)
    src = tmp_path / f"sphere.{fmt}"
    (write_glb if fmt == "glb" else write_obj)(src, p, f)
    out = tmp_path / "out.glb"
    run_cli("bake", src, "-o", out, "--preset", preset, "-q")
    [(_, bp, bt, values)] = baked_groups(out)
    if fmt == "glb":
        # The GLB holds exactly our arrays: compare in our own vertex order.
        assert np.array_equal(bp, p.astype(np.float32))
        h = curvbake.curvature(p, f, preset=preset)
    else:
        h = curvbake.curvature(bp, bt, preset=preset)
    assert np.array_equal(bits(h), bits(values))
    # A sphere of radius 2.5 with outward faces: H ~ +0.4 (sign convention).
    assert abs(float(np.median(h)) - 0.4) < 0.02


def test_principal_matches_the_cli(tmp_path):
    p, f = torus()
    src, out = tmp_path / "t.glb", tmp_path / "o.glb"
    write_glb(src, p, f)
    run_cli("bake", src, "-o", out, "--principal", "--preset", "fast", "-q")
    [(_, _, _, values)] = baked_groups(out)
    [(_, _, _, pv)] = baked_groups(out, "_CURVATURE_PRINCIPAL")
    h, k1, k2, d1, d2 = curvbake.curvature(p, f, preset="fast", principal=True)
    assert np.array_equal(bits(h), bits(values))
    assert np.array_equal(bits(k1), bits(pv[:, 0])) and np.array_equal(bits(k2), bits(pv[:, 1]))
    assert h.shape == k1.shape == (len(p),) and d1.shape == d2.shape == (len(p), 3)
    assert np.all(k1 >= k2)
    assert np.allclose(np.linalg.norm(d1, axis=1), 1, atol=1e-6)
    assert np.abs(np.einsum("ij,ij->i", d1, d2)).max() < 1e-6


def test_every_layout_and_dtype_gives_the_same_values():
    p, f = torus()
    ref = curvbake.curvature(p, f)
    big = np.zeros((len(p), 5))
    big[:, 1:4] = p
    layouts = [
        np.asfortranarray(p),
        big[:, 1:4],  # a strided view
        p.astype(np.float32),
        np.asfortranarray(p.astype(np.float32)),
    ]
    for v in layouts:
        assert np.array_equal(bits(curvbake.curvature(v, f)), bits(ref))
    fbig = np.zeros((len(f) * 2, 3), dtype=np.int64)
    fbig[::2] = f
    u32 = f.astype(np.uint32)
    for faces in [f.astype(np.int32), u32, np.asfortranarray(f), np.asfortranarray(u32), fbig[::2], u32[:, ::-1][:, ::-1]]:
        assert np.array_equal(bits(curvbake.curvature(p, faces)), bits(ref))


def test_c_contiguous_float64_is_read_in_place():
    p, f = torus()
    p = np.ascontiguousarray(p)
    # The address of the positions the library read: the array's own buffer, not a copy.
    *_, info = curvbake._curvbake.curvature(p, f)
    assert info["positions_address"] == p.ctypes.data
    for v in [np.asfortranarray(p), p.astype(np.float32), np.asfortranarray(p)[::1]]:
        *_, info = curvbake._curvbake.curvature(v, f)
        assert info["positions_address"] is None  # converted once into the library's buffer
    assert p.flags.writeable  # the borrow is released


BAD = {
    "vertices 2 columns": lambda p, f: (p[:, :2], f),
    "vertices 1-D": lambda p, f: (p.ravel(), f),
    "vertices 3-D": lambda p, f: (p[None], f),
    "vertices int": lambda p, f: (p.astype(np.int64), f),
    "vertices float16": lambda p, f: (p.astype(np.float16), f),
    "vertices complex": lambda p, f: (p.astype(np.complex128), f),
    "vertices list": lambda p, f: (p.tolist(), f),
    "vertices empty": lambda p, f: (p[:0], f),
    "vertices NaN": lambda p, f: (np.where(np.arange(len(p))[:, None] == 7, np.nan, p), f),
    "vertices inf": lambda p, f: (np.where(np.arange(len(p))[:, None] == 3, np.inf, p), f),
    "faces float": lambda p, f: (p, f.astype(np.float64)),
    "faces uint64": lambda p, f: (p, f.astype(np.uint64)),
    "faces int16": lambda p, f: (p, f.astype(np.int16)),
    "faces 4 columns": lambda p, f: (p, np.concatenate([f, f[:, :1]], axis=1)),
    "faces empty": lambda p, f: (p, f[:0]),
    "faces negative": lambda p, f: (p, np.where(np.arange(len(f))[:, None] == 5, -1, f)),
    "faces out of range": lambda p, f: (p, np.where(np.arange(len(f))[:, None] == 5, len(p), f)),
    "faces beyond 32 bits": lambda p, f: (p, np.where(np.arange(len(f))[:, None] == 5, 2**40, f)),
    "faces None": lambda p, f: (p, None),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_arrays_raise_value_error(case):
    p, f = torus(nu=12, nv=8)
    v, faces = BAD[case](p, f)
    with pytest.raises(ValueError) as e:
        curvbake.curvature(v, faces)
    assert not isinstance(e.value, curvbake.UsageError)
    msg = str(e.value)
    assert ("vertices" in msg or "vertex" in msg) if case.startswith("vertices") else ("faces" in msg or "triangle" in msg), msg


def test_bad_options_raise_usage_error():
    p, f = torus(nu=12, nv=8)
    with pytest.raises(curvbake.UsageError, match="--preset must be auto, fast, balanced or accurate, got 'quick'"):
        curvbake.curvature(p, f, preset="quick")
    with pytest.raises(curvbake.UsageError, match="method"):
        curvbake.curvature(p, f, method="spline")
    with pytest.raises(curvbake.UsageError, match="scale="):
        curvbake.curvature(p, f, scale=0.1)
    with pytest.raises(ValueError, match="threads"):
        curvbake.curvature(p, f, threads=0)


def test_threads_give_identical_values():
    p, f = uv_sphere(1.0, 200, 100)
    a = curvbake.curvature(p, f, threads=1)
    b = curvbake.curvature(p, f, threads=2)
    c = curvbake.curvature(p, f)
    assert np.array_equal(bits(a), bits(b)) and np.array_equal(bits(a), bits(c))


def spin_rate(seconds=0.1):
    """Iterations a second of the waiting loop below, alone."""
    e, n, t0 = threading.Event(), 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(1000):
            n += 1
            e.is_set()
    return n / (time.perf_counter() - t0)


def test_the_gil_is_released_while_it_runs():
    p, f = uv_sphere(1.0, 500, 250)  # ~125k vertices, the accurate preset on one thread: ~1 s
    rate = spin_rate()
    started, finished = threading.Event(), threading.Event()
    took = []

    def work():
        started.set()
        t = time.perf_counter()
        # At least 0.5 s of work, however fast the machine: calls back to back.
        while time.perf_counter() - t < 0.5:
            curvbake.curvature(p, f, preset="accurate", threads=1)
        took.append(time.perf_counter() - t)
        finished.set()

    th = threading.Thread(target=work)
    th.start()
    started.wait()
    ticks = 0
    while not finished.is_set():
        ticks += 1
    th.join()
    # Had the call held the GIL, this loop would have run only in the switch intervals around
    # it (~10 ms); released, it spins for the whole call.
    assert took[0] > 0.3, took
    assert ticks > 0.1 * rate * took[0], (ticks, rate, took)
