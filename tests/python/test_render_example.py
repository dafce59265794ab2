"""examples/render/render_comparison.py end to end on Mesa llvmpipe: bake a real mesh with the
CLI, rasterise it with the shipped GLSL snippet in a fragment shader, and check that
- the snippet with neutral parameters (what `curvbake shader --scene` tells a material that
  calls for no effect to use) renders exactly, bit for bit, as the standard-model snippet;
- the effects change the image, only on the model, and only through curvature (a baked
  sphere, convex everywhere, is essentially unchanged by ambient attenuation).
Nothing skips: a missing package, context or binary is a failure.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent.parent
sys.path.insert(0, str(REPO / "examples" / "render"))
import render_comparison as R  # noqa: E402


def curvbake(*args: str) -> str:
    path = os.environ.get("CURVBAKE_BIN") or str(REPO / "target" / "release" / "curvbake")
    assert Path(path).is_file(), f"curvbake binary not found at {path}; run `cargo build --release`"
    proc = subprocess.run([path, *args], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.fixture(scope="module")
def spot(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("render") / "spot.glb"
    curvbake("bake", str(REPO / "fixtures" / "real-meshes" / "spot.obj"), "-o", str(out), "--normalize", "bbox")
    return out


@pytest.fixture(scope="module")
def ctx():
    import moderngl

    c = moderngl.create_standalone_context(backend="egl", require=330)
    assert "llvmpipe" in c.info["GL_RENDERER"].lower(), c.info["GL_RENDERER"]
    yield c
    c.release()


def test_neutral_parameters_render_exactly_as_the_standard_model(spot, ctx):
    standard_snippet = curvbake("shader", "--lang", "glsl", "--effects", "none")
    standard = R.render(spot, None, 160, ctx=ctx, snippet=standard_snippet)
    neutral = R.render(spot, R.NEUTRAL, 160, ctx=ctx)
    assert np.array_equal(standard.view(np.uint32), neutral.view(np.uint32))
    background = np.all(np.abs(standard - np.array([0.13, 0.14, 0.16])) < 1e-6, axis=2)
    assert 0.1 < 1 - background.mean() < 0.9, "the model should cover part of the image"


def test_effects_change_only_the_model(spot, ctx):
    neutral = R.render(spot, R.NEUTRAL, 160, ctx=ctx)
    lit = R.render(spot, R.DEFAULTS, 160, ctx=ctx)
    assert np.all(np.isfinite(lit))
    changed = np.any(np.abs(lit - neutral) > 1e-3, axis=2)
    background = np.all(np.abs(neutral - np.array([0.13, 0.14, 0.16])) < 1e-6, axis=2)
    assert not np.any(changed & background)
    assert changed.sum() > 50, f"only {changed.sum()} pixels changed"


def test_a_convex_sphere_keeps_its_ambient(tmp_path, ctx):
    # A sphere is convex everywhere: C = -H * scale < 0, so A_A = 1 exactly and the ambient
    # attenuation alone leaves every pixel unchanged (a sign error would darken it all).
    sphere = tmp_path / "sphere.obj"
    phi = (1 + 5 ** 0.5) / 2
    v = np.array([[-1, phi, 0], [1, phi, 0], [-1, -phi, 0], [1, -phi, 0], [0, -1, phi], [0, 1, phi],
                  [0, -1, -phi], [0, 1, -phi], [phi, 0, -1], [phi, 0, 1], [-phi, 0, -1], [-phi, 0, 1]], dtype=float)
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6],
         [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
         [8, 6, 7], [9, 8, 1]]
    for _ in range(3):  # subdivide, projecting onto the unit sphere
        v = v / np.linalg.norm(v, axis=1, keepdims=True)
        verts, mid, faces = list(map(tuple, v)), {}, []

        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                mid[key] = len(verts)
                verts.append(tuple((np.array(verts[a]) + np.array(verts[b])) / 2))
            return mid[key]

        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            faces += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        v, f = np.array(verts), faces
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    sphere.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(f"f {a+1} {b+1} {c+1}\n" for a, b, c in f))
    glb = tmp_path / "sphere.glb"
    curvbake("bake", str(sphere), "-o", str(glb), "--normalize", "bbox")
    _, h, _ = R.read_glb_mesh(glb)
    assert np.all(h > 0), "a sphere bakes to H > 0 (convex)"
    attenuation_only = dict(R.NEUTRAL, **{"lambda": 0.5, "gamma": 1.0})
    a = R.render(glb, R.NEUTRAL, 96, ctx=ctx)
    b = R.render(glb, attenuation_only, 96, ctx=ctx)
    assert np.array_equal(a.view(np.uint32), b.view(np.uint32))
    # While flipping the sign (scale -1 makes C = +H > 0, "concave") does attenuate it.
    c = R.render(glb, attenuation_only, 96, ctx=ctx, scale=-1.0)
    assert np.mean(c) < np.mean(a) - 1e-3
