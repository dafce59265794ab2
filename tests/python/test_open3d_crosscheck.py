"""curvbake on meshes it did not generate: open3d's primitives, written to .glb by open3d.

open3d builds a uv sphere with poles (`create_sphere`), an ellipsoid (that sphere scaled by
1, 0.7, 0.4), and two tori (`create_torus`, R = 1 with r = 0.4, and r = 0.6 so that R < 2r and
H < 0 on the inner ring), and writes each with `open3d.io.write_triangle_mesh(... .glb)` (open3d
0.20 puts the data in a base64 buffer URI inside the GLB, which is valid glTF). The curvbake CLI
bakes them; the test reads `_CURVATURE` from the output bytes and scores it against H computed
here in closed form from each surface's parameters at the baked vertex positions.

Bounds are the curvature core's, stated relative to libigl `principal_curvature` radius 2 on the
same mesh (the core's reference figures are libigl radius 2 on its own meshes): the quadric
2-ring (`--preset fast`) is no worse than libigl radius 2, the accurate preset has at most half
its error, and signs follow the analytic H where |H| is not small. Finally open3d reads curvbake's
output .glb back with the same positions (bit-exact, as f32) and the same oriented triangles
(open3d/assimp renumbers vertices on import, so the comparison maps vertices by position).
"""

import numpy as np
import pytest
from conftest import require

import _meshes as M

AXES = np.array([1.0, 0.7, 0.4])


def sphere_h(P):
    return np.ones(len(P))


def ellipsoid_h(P):
    a2, b2, c2 = AXES**2
    x, y, z = P.T
    num = np.abs(x * x + y * y + z * z - a2 - b2 - c2)
    den = 2 * a2 * b2 * c2 * (x * x / a2**2 + y * y / b2**2 + z * z / c2**2) ** 1.5
    return num / den


def torus_h(R, r):
    def h(P):
        rho = np.hypot(P[:, 0], P[:, 1])
        cosv = np.clip((rho - R) / r, -1, 1)
        return (R + 2 * r * cosv) / (2 * r * (R + r * cosv))

    return h


def make(o3d, name):
    if name == "sphere":
        return o3d.geometry.TriangleMesh.create_sphere(radius=1.0, resolution=100), sphere_h
    if name == "ellipsoid":
        m = o3d.geometry.TriangleMesh.create_sphere(radius=1.0, resolution=100)
        m.vertices = o3d.utility.Vector3dVector(np.asarray(m.vertices) * AXES)
        return m, ellipsoid_h
    R, r = 1.0, {"torus": 0.4, "fat-torus": 0.6}[name]
    m = o3d.geometry.TriangleMesh.create_torus(torus_radius=R, tube_radius=r, radial_resolution=256, tubular_resolution=128)
    return m, torus_h(R, r)


CASES = ["sphere", "ellipsoid", "torus", "fat-torus"]


@pytest.fixture(scope="module")
def o3d():
    return require("open3d")


@pytest.fixture(scope="module")
def baked(tmp_path_factory, curvbake_exe, o3d):
    """Per case: the open3d mesh, analytic H function, and curvbake's output per preset."""
    tmp = tmp_path_factory.mktemp("open3d")
    out = {}
    for name in CASES:
        mesh, h_fn = make(o3d, name)
        src = tmp / f"{name}.glb"
        assert o3d.io.write_triangle_mesh(str(src), mesh), f"open3d could not write {src}"
        results = {}
        for preset in ("fast", "balanced", "accurate"):
            dst = tmp / f"{name}-{preset}.glb"
            M.run_curvbake("bake", src, "-o", dst, "--preset", preset, "-q", exe=curvbake_exe)
            (prim,) = M.glb_primitives(dst)
            results[preset] = (dst, prim)
        out[name] = (mesh, h_fn, results)
    return out


def libigl_error(mesh, h_fn):
    igl = require("igl")
    V = np.asarray(mesh.vertices, dtype=np.float64)
    F = np.asarray(mesh.triangles, dtype=np.int64)
    _, _, k1, k2, _ = igl.principal_curvature(V, F, 2)
    return M.relative_error(0.5 * (k1 + k2), h_fn(V))


@pytest.mark.parametrize("name", CASES)
def test_baked_curvature_meets_the_core_bounds(baked, name):
    mesh, h_fn, results = baked[name]
    reference = libigl_error(mesh, h_fn)
    errors = {}
    for preset, (_, prim) in results.items():
        assert prim["values"] is not None and np.all(np.isfinite(prim["values"]))
        errors[preset] = M.relative_error(prim["values"], h_fn(prim["positions"]))
    print(f"{name}: libigl r2 {reference:.5g}, curvbake {errors}")
    # The core's bound for the quadric 2-ring: no worse than libigl radius 2 (the same
    # estimator family; 1 % slack for curvbake reading f32 positions from the file).
    assert errors["fast"] <= 1.01 * reference, (name, errors, reference)
    # The core's bound for the accurate preset on clean surfaces: at most half of libigl's.
    assert errors["accurate"] <= 0.5 * reference, (name, errors, reference)


@pytest.mark.parametrize("name", CASES)
def test_signs_follow_the_analytic_curvature(baked, name):
    _, h_fn, results = baked[name]
    _, prim = results["balanced"]
    H = h_fn(prim["positions"])
    strong = np.abs(H) > 0.1 * np.abs(H).max()
    agree = np.mean(np.sign(prim["values"][strong]) == np.sign(H[strong]))
    assert agree >= 0.999, f"{name}: sign agrees on {agree:.2%} of vertices"
    if name == "fat-torus":
        assert np.sum(H < -0.1) > 1000 and np.all(prim["values"][H < -0.1] < 0), "inner ring must be negative"


@pytest.mark.parametrize("name", CASES)
def test_open3d_reads_the_output_intact(baked, name, o3d):
    mesh, _, results = baked[name]
    dst, _ = results["balanced"]
    back = o3d.io.read_triangle_mesh(str(dst))
    V0 = np.asarray(mesh.vertices).astype(np.float32).astype(np.float64)
    T0 = np.asarray(mesh.triangles)
    V1, T1 = np.asarray(back.vertices), np.asarray(back.triangles)
    assert V1.shape == V0.shape and T1.shape == T0.shape, (V1.shape, T1.shape)
    # A bijection of vertices at identical positions ...
    idx = M.match_by_position(V1, V0, tolerance=0.0)
    assert len(np.unique(idx)) == len(V0)
    # ... under which the triangles, with their winding, are the same set.
    def canon(T):
        return {tuple(np.roll(t, -int(np.argmin(t)))) for t in T}

    assert canon(idx[T1]) == canon(T0)
