"""curvbake against MeshLab (pymeshlab): same estimator family, independent implementation.

MeshLab's "Quadric Fitting" (vcglib UpdateCurvatureFitting) fits z = a u^2 + b uv + c v^2 + d u + e v
to the vertex's 2-ring in the frame of its angle-weighted normal, unweighted, like curvbake's
quadric 2-ring (`--preset fast`). MeshLab runs in a child process (some of its filters abort the
interpreter on degenerate input).

What is compared, exactly:
- Real meshes (fixtures/real-meshes spot.obj, cow.obj): `curvbake bake --preset fast` to .glb,
  _CURVATURE read from the file, split (seam) vertices mapped to the OBJ's welded positions, against
  MeshLab's mean curvature on the OBJ's own vertex list. Sign conventions agree (both +1 on an
  outward-oriented unit sphere; checked below), so values are compared as they are.
  Pearson >= 0.98 is required on the vertices whose 2-ring is a height field over the vertex's
  tangent plane (every 2-ring vertex normal within 90 degrees of the centre normal), where a
  2-ring height-function fit is well posed. On the others (thin parts: cow ears, horns, legs;
  23 % of cow's vertices, 1 % of spot's) both tools fit a surface that folds over and their
  values are not comparable; there the raw all-vertex Pearson is 0.74 on cow (0.996 on spot),
  driven by ~15 vertices where MeshLab returns 30-70 and curvbake ~0.5. We also require the rank
  correlation over all vertices >= 0.95, and Pearson over all vertices >= 0.98 on spot.
- Analytic surfaces (the core's, exported with their analytic H by `curvbake-bench
  --export-meshes`, values computed by the real CLI): curvbake's quadric 2-ring error equals
  MeshLab's up to rounding (<= 1.001x, MeshLab solves normal equations in single precision) on
  every surface and noise level, and on the noisy ones the better of the balanced and accurate
  presets (both differ from MeshLab's estimator) is strictly more accurate than MeshLab.
"""

import numpy as np
import pytest
from conftest import require

import _meshes as M

REAL = ["spot", "cow"]
TWO_RING = "quadric-d2-rings2"
PRESETS = ["preset-fast", "preset-balanced", "preset-accurate"]


def vertex_normals(V, F):
    """Angle-weighted vertex normals (MeshLab's choice), computed here independently."""
    N = np.zeros_like(V)
    for k in range(3):
        a, b, c = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        e1, e2 = V[b] - V[a], V[c] - V[a]
        n = np.cross(e1, e2)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
        cosang = np.einsum("ij,ij->i", e1, e2) / np.maximum(np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), 1e-300)
        np.add.at(N, a, n * np.arccos(np.clip(cosang, -1, 1))[:, None])
    return N / np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-300)


def height_field_vertices(V, F):
    """True where every vertex of the 2-ring has a normal within 90 degrees of the centre's."""
    n = len(V)
    adj = [set() for _ in range(n)]
    for a, b, c in F:
        adj[a].update((b, c))
        adj[b].update((a, c))
        adj[c].update((a, b))
    N = vertex_normals(V, F)
    ok = np.zeros(n, bool)
    for i in range(n):
        ring = {i} | adj[i]
        for j in adj[i]:
            ring |= adj[j]
        ok[i] = bool(np.all(N[list(ring)] @ N[i] > 0))
    return ok


@pytest.fixture(autouse=True)
def packages():
    """MeshLab runs in a child process, but a missing package must fail here, by name."""
    require("pymeshlab")
    require("scipy")


def curvbake_on_obj(name, tmp_path, exe):
    """curvbake's H per OBJ vertex, from a real `curvbake bake` .glb."""
    obj = M.REPO / "fixtures" / "real-meshes" / f"{name}.obj"
    out = tmp_path / f"{name}.glb"
    M.run_curvbake("bake", obj, "-o", out, "--preset", "fast", "-q", exe=exe)
    V, F = M.read_obj(obj)
    h = np.full(len(V), np.nan)
    for prim in M.glb_primitives(out):
        assert prim["values"] is not None, f"{out}: primitive without _CURVATURE"
        idx = M.match_by_position(prim["positions"], V, tolerance=1e-5 * np.abs(V).max())
        # Seams: every split copy of a welded vertex carries the same value.
        seen = ~np.isnan(h[idx])
        assert np.array_equal(h[idx][seen], prim["values"][seen]), "split vertices disagree"
        h[idx] = prim["values"]
    assert not np.isnan(h).any(), "some OBJ vertex is in no baked primitive"
    return V, F, h


def test_meshlab_sign_and_scale_match_on_a_sphere(tmp_path, bench_exe):
    """MeshLab's Quadric Fitting gives +1/r on an outward unit sphere, like curvbake."""
    out = tmp_path / "export"
    M.run_bench("--sizes", "10k", "--surfaces", "sphere", "--noise", "0", "--repeats", "1",
                "--only", TWO_RING, "--export-meshes", out, "--out", tmp_path / "bench", "-q", exe=bench_exe)
    case = M.load_export(out)["cases"][0]
    a = case["load"]()
    q, _ = M.meshlab_mean_curvature(a["positions"], a["triangles"], "quadric")
    assert np.mean(q) == pytest.approx(1.0, abs=0.01)
    assert np.mean(a["h:" + TWO_RING]) == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("name", REAL)
def test_quadric_2ring_correlates_with_meshlab_on_real_meshes(name, tmp_path, curvbake_exe):
    from scipy.stats import spearmanr

    V, F, h = curvbake_on_obj(name, tmp_path, curvbake_exe)
    q, _ = M.meshlab_mean_curvature(V, F, "quadric")
    assert np.all(np.isfinite(q))
    ok = height_field_vertices(V, F)
    r_hf = M.pearson(h[ok], q[ok])
    r_all = M.pearson(h, q)
    rho = spearmanr(h, q).correlation
    print(f"{name}: Pearson {r_hf:.4f} on {ok.mean():.0%} height-field vertices, {r_all:.4f} on all; Spearman {rho:.4f}")
    assert ok.mean() >= 0.7, f"{name}: only {ok.mean():.0%} of vertices have a height-field 2-ring"
    assert r_hf >= 0.98, f"{name}: Pearson {r_hf:.4f} on height-field vertices"
    assert rho >= 0.95, f"{name}: Spearman {rho:.4f} over all vertices"
    if name == "spot":
        assert r_all >= 0.98, f"spot: Pearson {r_all:.4f} over all vertices"


@pytest.fixture(scope="module")
def analytic_export(tmp_path_factory, bench_exe):
    out = tmp_path_factory.mktemp("meshlab-export")
    # The five regular surfaces (the peer comparison of bench/results/peers.md).
    M.run_bench("--sizes", "10k", "--noise", "0,0.05,0.2", "--repeats", "1",
                "--surfaces", "sphere,ellipsoid,torus,cylinder,saddle",
                "--only", ",".join(PRESETS + [TWO_RING]), "--export-settings", ",".join(PRESETS + [TWO_RING]),
                "--export-meshes", out, "--out", tmp_path_factory.mktemp("meshlab-bench"), "-q", exe=bench_exe)
    return M.load_export(out)


def test_curvbake_is_no_worse_than_meshlab_on_analytic_surfaces(analytic_export):
    cases = analytic_export["cases"]
    assert len(cases) == 15
    rows = []
    for case in cases:
        a = case["load"]()
        H, mask = a["analytic"], a["mask"]
        q, _ = M.meshlab_mean_curvature(a["positions"], a["triangles"], "quadric")
        e_ml = M.relative_error(q, H, mask)
        e_2 = M.relative_error(a["h:" + TWO_RING], H, mask)
        e_best = min(M.relative_error(a["h:" + p], H, mask) for p in ("preset-balanced", "preset-accurate"))
        rows.append((case["dir"], case["noise"], e_ml, e_2, e_best))
    report = "\n".join(
        f"{d}: MeshLab {ml:.5g}, curvbake 2-ring {e2:.5g}, best of balanced/accurate {eb:.5g}" for d, _, ml, e2, eb in rows
    )
    print(report)
    for d, noise, ml, e2, eb in rows:
        assert e2 <= 1.001 * ml, f"{d}: 2-ring {e2:.6g} vs MeshLab {ml:.6g}\n{report}"
        if noise > 0:
            assert eb < ml, f"{d}: balanced/accurate {eb:.6g} vs MeshLab {ml:.6g}\n{report}"
