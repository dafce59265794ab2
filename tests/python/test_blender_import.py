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
PACKS = ["custom", "texcoord:1", "color:r", "color:g", "color:b", "color:a", "color1", "portable"]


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


# Blender 5.0 makes COLOR_0 an 8-bit corner colour ('Color', BYTE_COLOR): RGB stored as sRGB
# bytes, alpha as linear bytes. Read back as linear floats, a stored value c is off by at most half
# a byte step: 0.5/255 for alpha, 0.5/255 * 2.275 for RGB (the slope of sRGB -> linear at 1),
# times the encoding's scale in curvature.
SRGB_SLOPE_AT_1 = 2.4 / 1.055


def color1_decode(rgb: np.ndarray) -> np.ndarray:
    """The fixed COLOR_1 code (docs/output-format.md): k from the r and g channels."""
    byte = np.round(np.clip(rgb[:, :2], 0, 1) * 255)
    q = byte[:, 0] * 256 + byte[:, 1]
    return np.sinh((2 * q / 65535 - 1) * np.arcsinh(1e4))


def affine(channel: int):
    def decode(v, rec):
        return v[:, channel] * rec["encoding"]["scale"] + rec["encoding"]["offset"]

    def bound(rec, h):
        step = 0.5 / 255 * (1.0 if channel == 3 else SRGB_SLOPE_AT_1)
        return np.full_like(h, step * rec["encoding"]["scale"])

    return decode, bound


def exact(rec, h):
    return np.zeros_like(h)


FIRST = (lambda v, rec: v[:, 0], exact)

# What Blender 5.0's glTF importer (defaults) makes of each pack: (attribute name, domain, data
# type, (decode(values per vertex, record) -> baked value, bound(record, H) in baked units)),
# or None when it drops it. One line per --pack mode.
BLENDER = {
    "custom": ("_CURVATURE", "POINT", "FLOAT", FIRST),
    "texcoord:1": ("UVMap.001", "CORNER", "FLOAT2", FIRST),  # u = H; Blender flips v (1 - 0 = 1)
    "color:r": ("Color", "CORNER", "BYTE_COLOR", affine(0)),
    "color:g": ("Color", "CORNER", "BYTE_COLOR", affine(1)),
    "color:b": ("Color", "CORNER", "BYTE_COLOR", affine(2)),
    "color:a": ("Color", "CORNER", "BYTE_COLOR", affine(3)),
    # The importer reads COLOR_0 (here the white neutral one curvbake adds before COLOR_1) and
    # COLOR_1 as colour layers 'Color' and 'Color.001'; the code is not decoded here.
    "color1": None,
    "portable": ("_CURVATURE_SF", "POINT", "FLOAT", FIRST),  # its COLOR_1 is dropped as above
}


@pytest.mark.parametrize("pack", PACKS)
def test_blender_import_per_pack(blender, pack):
    obj = imported(blender, pack)
    rec = record_of(blender["files"][pack])
    assert not any("curvbake" in k for k in obj["custom_properties"]), "Blender keeps no primitive extras"
    expect = BLENDER[pack]
    if expect is None:
        baked = {n for n in obj["attributes"] if n.upper().startswith("_CURV") or n.startswith("Color")}
        layers = {"Color", "Color.001"} if rec.get("neutral_color_0") is not None else set()
        assert baked == layers, f"{pack}: Blender was expected to keep {sorted(layers)}, has {sorted(baked)}"
        return
    name, domain, dtype, (decode, bound) = expect
    a = obj["attributes"].get(name)
    assert a is not None, f"{pack}: no '{name}' in {sorted(obj['attributes'])}"
    assert (a["domain"], a["type"]) == (domain, dtype)
    width = {"FLOAT": 1, "FLOAT2": 2, "FLOAT_COLOR": 4, "BYTE_COLOR": 4}[dtype]
    values = np.stack([per_vertex(obj, name, k) for k in range(width)], axis=1)
    ref = blender["reference"]
    factor = rec["normalization"]["factor"]
    h = ref.at(np.asarray(obj["positions"]).reshape(-1, 3))
    err = np.abs(decode(values, rec) - h * factor)
    limit = bound(rec, h * factor) + 2.0**-22 * (np.abs(h * factor) + abs(rec.get("encoding", {}).get("offset", 0) or 0) + 1e-30)
    print(f"{pack}: '{name}' {domain}/{dtype}, max error {err.max() / factor / ref.range:.3%} of the value range")
    assert (err <= limit).all(), f"{pack}: error {err.max():.4g} over the bound at vertex {int((err - limit).argmax())}"
    if dtype == "BYTE_COLOR":
        assert err.max() > 0.25 * limit.max(), f"{pack}: 8-bit storage expected, error {err.max():.4g}"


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


def test_obj_bake_imports_smooth_and_reexports_without_inflating(blender):
    """The bake of an OBJ without `vn` carries NORMAL (--obj-normals auto), so Blender imports it
    smooth-shaded and its re-export keeps about the vertex count (without NORMAL: every face
    sharp, 3,225 vertices re-exported as 17,564)."""
    src = blender["files"]["custom"]
    doc, _ = read_glb(src)
    prim = doc["meshes"][0]["primitives"][0]
    assert "NORMAL" in prim["attributes"], "the OBJ bake writes NORMAL"
    n_in = doc["accessors"][prim["attributes"]["POSITION"]]["count"]
    obj = imported(blender, "custom")
    assert obj["sharp_faces"] == 0, f"{obj['sharp_faces']} of {obj['faces']} faces imported sharp"
    exported, _ = read_glb(Path(blender["result"]["files"][str(src)]["exports"]["default"]))
    n_out = sum(exported["accessors"][p["attributes"]["POSITION"]]["count"] for m in exported["meshes"] for p in m["primitives"])
    print(f"Blender re-export: {n_in} -> {n_out} vertices")
    assert n_out <= 1.05 * n_in, f"re-export inflates {n_in} -> {n_out} vertices"
