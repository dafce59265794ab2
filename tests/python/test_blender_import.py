"""Blender (bpy 5.0 from PyPI) imports curvbake's output: which attribute each pack mode becomes
(name, domain, data type), with its values checked per vertex against the bake, matched by
position; and what Blender's glTF exporter writes back (only with export_attributes=True for the
custom attribute).

bpy needs numpy < 2, so it lives in its own venv (.venv-bpy, tests/python/requirements-bpy.lock,
made by scripts/setup.sh); Blender runs there in one subprocess (_blender_worker.py) over every
pack's bake, and this side (the main venv) decodes the expected values from the GLB bytes with
numpy (test_trimesh_read's reader) and compares. A missing bpy venv fails under
CURVBAKE_REQUIRE_ALL=1 (CI) and skips otherwise.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import REPO
from test_trimesh_read import bake, decode_accessor, read_glb

BPY_PYTHON = REPO / ".venv-bpy" / "bin" / "python"
SPOT = REPO / "fixtures" / "real-meshes" / "spot.obj"
PACKS = ["custom", "texcoord:1", "color:r", "color:g", "color:b", "color:a"]


def slug(pack: str) -> str:
    return pack.replace(":", "_")


class Reference:
    """The custom bake's positions and values, with a KD-tree for matching by position."""

    def __init__(self, glb: Path):
        doc, binary = read_glb(glb)
        prim = doc["meshes"][0]["primitives"][0]
        self.positions = decode_accessor(doc, binary, prim["attributes"]["POSITION"]).astype(np.float64)
        self.values = decode_accessor(doc, binary, prim["attributes"]["_CURVATURE"])[:, 0].astype(np.float64)
        self.range = float(self.values.max() - self.values.min())
        self.diagonal = float(np.linalg.norm(self.positions.max(0) - self.positions.min(0)))
        self.tree = cKDTree(self.positions)

    def at(self, positions: np.ndarray, tolerance: float = 1e-6) -> np.ndarray:
        """Reference values at `positions` (each must lie within tolerance * diagonal of one)."""
        dist, idx = self.tree.query(positions)
        assert dist.max() <= tolerance * self.diagonal, f"vertex {int(dist.argmax())} is {dist.max():.3g} from every reference vertex"
        return self.values[idx]


@pytest.fixture(scope="module")
def blender(tmp_path_factory, curvbake_exe):
    if not BPY_PYTHON.is_file():
        msg = f"bpy venv missing at {BPY_PYTHON} (scripts/setup.sh makes it)"
        if os.environ.get("CURVBAKE_REQUIRE_ALL") == "1":
            pytest.fail(msg, pytrace=False)
        pytest.skip(msg)
    d = tmp_path_factory.mktemp("blender")
    files = {}
    for pack in PACKS:
        files[pack] = d / f"spot.{slug(pack)}.glb"
        bake(curvbake_exe, SPOT, files[pack], "--pack", pack)
    ref = d / "spot.reference.glb"
    bake(curvbake_exe, SPOT, ref)
    exports = d / "exports"
    exports.mkdir()
    out = d / "blender.json"
    proc = subprocess.run(
        [str(BPY_PYTHON), str(REPO / "tests" / "python" / "_blender_worker.py"), str(out), *map(str, files.values()), "--export", str(exports)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, f"Blender worker failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}"
    data = json.loads(out.read_text())
    return {"files": files, "reference": Reference(ref), "result": data, "version": data["blender"]}


def imported(blender, pack: str) -> dict:
    objs = blender["result"]["files"][str(blender["files"][pack])]["objects"]
    assert len(objs) == 1, f"{pack}: one mesh object, got {[o['name'] for o in objs]}"
    return objs[0]


def record_of(glb: Path) -> dict:
    doc, _ = read_glb(glb)
    return doc["meshes"][0]["primitives"][0]["extras"]["curvbake"]


def per_vertex(obj: dict, name: str, component: int) -> np.ndarray:
    """An attribute's component per vertex; a CORNER attribute must agree at every corner."""
    a = obj["attributes"][name]
    width = {"FLOAT": 1, "FLOAT2": 2, "FLOAT_COLOR": 4, "BYTE_COLOR": 4}[a["type"]]
    v = np.asarray(a["values"], dtype=np.float64).reshape(-1, width)[:, component]
    if a["domain"] == "POINT":
        return v
    assert a["domain"] == "CORNER", a["domain"]
    lv = np.asarray(obj["loop_vertex"])
    out = np.full(len(obj["positions"]) // 3, np.nan)
    out[lv] = v
    assert np.array_equal(out[lv], v), f"{name}: corners of one vertex disagree"
    return out


def test_blender_version(blender):
    assert blender["version"].startswith("5.0"), blender["version"]


def test_custom_imports_as_point_float_attribute_exactly(blender):
    obj = imported(blender, "custom")
    a = obj["attributes"]["_CURVATURE"]
    assert (a["domain"], a["type"]) == ("POINT", "FLOAT")
    positions = np.asarray(obj["positions"]).reshape(-1, 3)
    want = blender["reference"].at(positions)
    got = per_vertex(obj, "_CURVATURE", 0)
    assert np.array_equal(np.float32(got), np.float32(want)), f"max error {np.abs(got - want).max()}"


def test_texcoord_imports_as_uv_map_exactly(blender):
    obj = imported(blender, "texcoord:1")
    assert obj["uv_maps"] == ["UVMap", "UVMap.001"], obj["uv_maps"]
    a = obj["attributes"]["UVMap.001"]
    assert (a["domain"], a["type"]) == ("CORNER", "FLOAT2")
    positions = np.asarray(obj["positions"]).reshape(-1, 3)
    want = blender["reference"].at(positions)
    got = per_vertex(obj, "UVMap.001", 0)  # u = H; Blender flips v (1 - 0 = 1)
    assert np.array_equal(np.float32(got), np.float32(want)), f"max error {np.abs(got - want).max()}"


# Blender 5.0 makes COLOR_0 an 8-bit corner colour ('Color', BYTE_COLOR): RGB stored as sRGB
# bytes, alpha as linear bytes. Read back as linear floats, a stored value c is off by at most half
# a byte step: 0.5/255 for alpha, 0.5/255 * 2.275 for RGB (the slope of sRGB -> linear at 1).
# In curvature that is times the encoding's scale; the error is reported as % of the value range.
SRGB_SLOPE_AT_1 = 2.4 / 1.055


@pytest.mark.parametrize("pack", [p for p in PACKS if p.startswith("color:")])
def test_colour_imports_as_8bit_corner_colour(blender, pack):
    obj = imported(blender, pack)
    assert obj["color_attributes"] == ["Color"]
    a = obj["attributes"]["Color"]
    assert (a["domain"], a["type"]) == ("CORNER", "BYTE_COLOR")
    enc = record_of(blender["files"][pack])["encoding"]
    stored = per_vertex(obj, "Color", "rgba".index(pack[-1]))
    ref = blender["reference"]
    want = (ref.at(np.asarray(obj["positions"]).reshape(-1, 3)) - enc["offset"]) / enc["scale"]
    err_stored = np.abs(stored - want).max()
    bound = 0.5 / 255 * (1.0 if pack == "color:a" else SRGB_SLOPE_AT_1)
    print(f"{pack}: stored error {err_stored:.3g} (bound {bound:.3g}), {err_stored * enc['scale'] / ref.range:.3%} of the value range")
    assert err_stored <= bound * (1 + 1e-6), f"{pack}: stored error {err_stored:.4g} > {bound:.4g}"
    assert err_stored > bound / 4, f"{pack}: {err_stored:.4g} (8-bit storage expected)"


def test_reexport_keeps_custom_attribute_only_with_export_attributes(blender):
    exports = blender["result"]["files"][str(blender["files"]["custom"])]["exports"]
    doc, binary = read_glb(Path(exports["default"]))
    assert all("_CURVATURE" not in p["attributes"] for m in doc["meshes"] for p in m["primitives"]), "default export drops it"
    doc, binary = read_glb(Path(exports["export_attributes"]))
    prims = [p for m in doc["meshes"] for p in m["primitives"]]
    assert prims and all("_CURVATURE" in p["attributes"] for p in prims)
    for p in prims:
        pos = decode_accessor(doc, binary, p["attributes"]["POSITION"]).astype(np.float64)
        got = decode_accessor(doc, binary, p["attributes"]["_CURVATURE"])[:, 0]
        want = blender["reference"].at(pos)
        assert np.array_equal(np.float32(got), np.float32(want))
    assert all("extras" not in p or "curvbake" not in p.get("extras", {}) for p in prims), "the primitive record does not survive Blender"


def test_reexport_keeps_texcoord_exactly(blender):
    exports = blender["result"]["files"][str(blender["files"]["texcoord:1"])]["exports"]
    doc, binary = read_glb(Path(exports["default"]))
    for p in (p for m in doc["meshes"] for p in m["primitives"]):
        pos = decode_accessor(doc, binary, p["attributes"]["POSITION"]).astype(np.float64)
        got = decode_accessor(doc, binary, p["attributes"]["TEXCOORD_1"])[:, 0]
        assert np.array_equal(np.float32(got), np.float32(blender["reference"].at(pos)))
