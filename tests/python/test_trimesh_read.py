"""trimesh reads the baked `_CURVATURE` from curvbake's .glb output, with exactly the written values.

trimesh 5.2.4's glTF loader puts every primitive attribute whose name starts with `_` into
`Trimesh.vertex_attributes[name]` (float32, shape (n, components)); one Trimesh per triangle
primitive, named after the glTF mesh, in mesh/primitive order, vertices unmerged (process=False).
The expected values are decoded here with numpy straight from the GLB's BIN chunk (no trimesh,
no curvbake code), so agreement checks both curvbake's writing and trimesh's reading.
"""

from __future__ import annotations

import json
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, require

COMPONENT = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}

# A two-object OBJ: a cube of quads and an L-shaped prism whose caps are concave hexagons.
TWO_OBJECTS = """\
o Cube
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
o Ell
v 3 0 0
v 5 0 0
v 5 1 0
v 4 1 0
v 4 2 0
v 3 2 0
v 3 0 1
v 5 0 1
v 5 1 1
v 4 1 1
v 4 2 1
v 3 2 1
f 14 13 12 11 10 9
f 15 16 17 18 19 20
f 9 10 16 15
f 10 11 17 16
f 11 12 18 17
f 12 13 19 18
f 13 14 20 19
f 14 9 15 20
"""


def read_glb(path: Path):
    """(json, bin bytes) of a GLB, with the header's length checked."""
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2 and length == len(data)
    doc, binary, offset = None, None, 12
    while offset < length:
        size, kind = struct.unpack_from("<II", data, offset)
        chunk = data[offset + 8 : offset + 8 + size]
        if kind == 0x4E4F534A:
            doc = json.loads(chunk)
        elif kind == 0x004E4942:
            binary = chunk
        offset += 8 + size
    return doc, binary


def _dense(doc, binary: bytes, view_index, byte_offset: int, component: int, width: int, count: int) -> np.ndarray:
    """`count` elements of `width` components from a bufferView (zeros when there is none)."""
    dtype = np.dtype(COMPONENT[component]).newbyteorder("<")
    if view_index is None:
        return np.zeros((count, width), dtype=dtype)
    view = doc["bufferViews"][view_index]
    assert view["buffer"] == 0 and "uri" not in doc["buffers"][0], "GLB output keeps data in the BIN chunk"
    stride = view.get("byteStride", width * dtype.itemsize)
    start = view.get("byteOffset", 0) + byte_offset
    end = view.get("byteOffset", 0) + view["byteLength"]
    assert count == 0 or start + stride * (count - 1) + width * dtype.itemsize <= end, "accessor inside its view"
    rows = [np.frombuffer(binary, dtype=dtype, count=width, offset=start + i * stride) for i in range(count)]
    return np.array(rows, dtype=dtype).reshape(count, width)


def decode_accessor(doc, binary: bytes, index: int, as_trimesh: bool = False) -> np.ndarray:
    """Accessor `index` as a (count, components) array, per the spec (sparse substitution,
    normalized integers dequantised), or `as_trimesh`: raw base view only, as trimesh 5.2.4
    reads it (it ignores `sparse` and `normalized`)."""
    acc = doc["accessors"][index]
    width = WIDTH[acc["type"]]
    out = _dense(doc, binary, acc.get("bufferView"), acc.get("byteOffset", 0), acc["componentType"], width, acc["count"])
    if "sparse" in acc and not as_trimesh:
        sp = acc["sparse"]
        idx = _dense(doc, binary, sp["indices"]["bufferView"], sp["indices"].get("byteOffset", 0), sp["indices"]["componentType"], 1, sp["count"])
        val = _dense(doc, binary, sp["values"]["bufferView"], sp["values"].get("byteOffset", 0), acc["componentType"], width, sp["count"])
        out = out.copy()
        out[idx[:, 0].astype(np.int64)] = val
    if acc.get("normalized") and not as_trimesh:
        # glTF 2.0 3.11: unsigned c / (2^b - 1); signed max(c / (2^(b-1) - 1), -1).
        info = np.iinfo(out.dtype)
        out = np.maximum(out.astype(np.float64) / info.max, -1.0) if info.min < 0 else out.astype(np.float64) / info.max
    return out


def bake(exe: Path, src: Path, out: Path, *args: str) -> None:
    proc = subprocess.run([str(exe), "bake", str(src), "-o", str(out), "-q", *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"bake {src.name} failed: {proc.stderr}"


def corpus_inputs(scratch: Path) -> list[Path]:
    inputs = sorted((REPO / "fixtures" / "real-meshes").glob("*.obj"))
    inputs += sorted((REPO / "fixtures" / "gltf-samples").glob("*.gltf"))
    inputs += sorted((REPO / "fixtures" / "generated").glob("*.gl*")) if (REPO / "fixtures" / "generated").is_dir() else []
    two = scratch / "two_objects.obj"
    two.write_text(TWO_OBJECTS)
    return inputs + [two]


@pytest.fixture(scope="module")
def baked(tmp_path_factory, curvbake_exe):
    """Every corpus input baked to .glb twice: default, and with --principal."""
    scratch = tmp_path_factory.mktemp("trimesh")
    outputs = []
    for src in corpus_inputs(scratch):
        if src.suffix not in (".obj", ".gltf", ".glb"):
            continue
        for variant, args in (("plain", ()), ("principal", ("--principal",))):
            out = scratch / f"{src.stem}.{src.suffix[1:]}.{variant}.glb"
            bake(curvbake_exe, src, out, *args)
            outputs.append((src, variant, out))
    return outputs


def trimesh_primitives(doc):
    """(mesh index, primitive index, primitive) of every primitive trimesh turns into a Trimesh,
    in file order: TRIANGLES and TRIANGLE_STRIP (trimesh 5.2.4 skips TRIANGLE_FAN and makes
    Path3D/PointCloud objects of lines and points)."""
    for mi, mesh in enumerate(doc["meshes"]):
        for pi, prim in enumerate(mesh["primitives"]):
            if prim.get("mode", 4) in (4, 5):
                yield mi, pi, prim


def test_corpus_has_real_meshes_samples_and_multi_object(baked):
    names = {src.name for src, _, _ in baked}
    assert {"spot.obj", "suzanne.obj", "fandisk.obj", "two_objects.obj", "SimpleMorph.gltf"} <= names


def test_trimesh_reads_curvature_exactly(baked):
    trimesh = require("trimesh")
    for src, variant, out in baked:
        doc, binary = read_glb(out)
        scene = trimesh.load(str(out), process=False, force="scene")
        geoms = [g for g in scene.geometry.values() if isinstance(g, trimesh.Trimesh)]
        prims = list(trimesh_primitives(doc))
        assert len(geoms) == len(prims), f"{out.name}: one Trimesh per triangle primitive"
        for geom, (mi, pi, prim) in zip(geoms, prims):
            where = f"{out.name} mesh {mi} primitive {pi}"
            # The mapping is right: same vertices, bit for bit (as trimesh decodes them: it
            # ignores sparse substitution and normalized integers, see decode_accessor).
            positions = decode_accessor(doc, binary, prim["attributes"]["POSITION"], as_trimesh=True)
            assert np.array_equal(geom.vertices, positions.astype(np.float64)), where
            assert "_CURVATURE" in prim["attributes"], f"{where}: baked"
            expected = decode_accessor(doc, binary, prim["attributes"]["_CURVATURE"])
            got = geom.vertex_attributes["_CURVATURE"]
            assert got.dtype == np.float32 and got.shape == (len(positions), 1), where
            assert np.array_equal(got, expected), where
            assert np.isfinite(got).all(), where
            if src.parent.name == "real-meshes":
                assert np.ptp(got) > 0, f"{where}: curvature varies over a real mesh"
            if variant == "principal":
                k = geom.vertex_attributes["_CURVATURE_PRINCIPAL"]
                assert k.shape == (len(positions), 2), where
                assert np.array_equal(k, decode_accessor(doc, binary, prim["attributes"]["_CURVATURE_PRINCIPAL"])), where
                assert (k[:, 0] >= k[:, 1]).all(), f"{where}: k1 >= k2"
            else:
                assert "_CURVATURE_PRINCIPAL" not in geom.vertex_attributes, where


def test_obj_objects_are_separate_meshes_and_seams_agree(baked):
    trimesh = require("trimesh")
    out = next(o for s, v, o in baked if s.name == "two_objects.obj" and v == "plain")
    scene = trimesh.load(str(out), process=False, force="scene")
    assert list(scene.geometry) == ["Cube", "Ell"]
    cube, ell = scene.geometry["Cube"], scene.geometry["Ell"]
    assert len(cube.faces) == 12 and len(ell.faces) == 4 * 2 + 6 * 2
    # The L's caps are concave hexagons of area 3: their triangles must cover exactly that.
    caps = ell.area_faces[np.abs(ell.face_normals[:, 2]) > 0.99]
    assert caps.sum() == pytest.approx(6.0, abs=1e-6)
    # No `vn`: curvbake generates normals; every edge of these prisms is 90 degrees, over the
    # 60-degree crease angle, so each face keeps its own (hard-edged) corners.
    assert len(cube.vertices) == 24 and len(ell.vertices) == 6 * 4 + 2 * 6, "hard edges split"
    for g in (cube, ell):
        welded = g.copy()
        welded.merge_vertices(merge_tex=True, merge_norm=True)
        assert welded.is_watertight and len(welded.vertices) == {24: 8, 36: 12}[len(g.vertices)]

    spot = next(o for s, v, o in baked if s.name == "spot.obj" and v == "plain")
    mesh = next(iter(trimesh.load(str(spot), process=False, force="scene").geometry.values()))
    # UV seams split vertices; all copies of a position carry one value.
    _, first, inverse = np.unique(mesh.vertices, axis=0, return_index=True, return_inverse=True)
    assert len(first) < len(mesh.vertices) - 100
    values = mesh.vertex_attributes["_CURVATURE"][:, 0]
    assert np.array_equal(values, values[first][inverse.reshape(-1)])


# Every pack mode through trimesh (spot: TEXCOORD_0 and a material, so trimesh makes
# TextureVisuals): custom underscore attributes -> vertex_attributes; COLOR_0 ->
# visual.vertex_attributes["color"] as stored (float, decodable only with the record, which
# trimesh does not expose: primitive extras are invisible); TEXCOORD_1 is not loaded.
TRIMESH_PACKS = {
    "custom": ("vertex_attributes", "_CURVATURE", 0),
    "texcoord:1": None,
    "color:r": ("visual", "color", 0),
    "color:g": ("visual", "color", 1),
    "color:b": ("visual", "color", 2),
    "color:a": ("visual", "color", 3),
    "color1": None,  # COLOR_1 is not loaded
    "portable": ("vertex_attributes", "_CURVATURE_SF", 0),
}


@pytest.mark.parametrize("pack", list(TRIMESH_PACKS))
def test_trimesh_pack_modes(tmp_path, curvbake_exe, pack):
    trimesh = require("trimesh")
    from scipy.spatial import cKDTree

    spot = REPO / "fixtures" / "real-meshes" / "spot.obj"
    ref, out = tmp_path / "ref.glb", tmp_path / "packed.glb"
    bake(curvbake_exe, spot, ref)
    bake(curvbake_exe, spot, out, "--pack", pack)
    rdoc, rbin = read_glb(ref)
    rprim = rdoc["meshes"][0]["primitives"][0]
    ref_pos = decode_accessor(rdoc, rbin, rprim["attributes"]["POSITION"])
    ref_val = decode_accessor(rdoc, rbin, rprim["attributes"]["_CURVATURE"])[:, 0].astype(np.float64)
    doc, _ = read_glb(out)
    record = doc["meshes"][0]["primitives"][0]["extras"]["curvbake"]

    mesh = next(iter(trimesh.load(str(out), process=False, force="scene").geometry.values()))
    assert "curvbake" not in json.dumps(mesh.metadata, default=str), "trimesh exposes no primitive extras"
    where = TRIMESH_PACKS[pack]
    held = {**mesh.vertex_attributes, **{f"visual.{k}": v for k, v in getattr(mesh.visual, "vertex_attributes", {}).items()}}
    # trimesh's own TEXCOORD_0 (uv, v flipped) is the asset's, not the bake's.
    uv0 = decode_accessor(doc, read_glb(out)[1], doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"])
    assert np.array_equal(np.asarray(held.pop("visual.uv"))[:, 0], uv0[:, 0]), "visual.uv is TEXCOORD_0"
    if record.get("neutral_color_0") is not None:
        # The white COLOR_0 curvbake adds before COLOR_1 (glTF's continuity rule) reaches
        # trimesh as its vertex colour; it carries no curvature.
        white = np.asarray(held.pop("visual.color"))
        assert np.all(white == 1.0), "the neutral COLOR_0 is white"
    if where is None:
        assert not held, f"trimesh was expected to drop --pack {pack}, holds {list(held)}"
        return
    src, name, comp = where
    stored = (mesh.vertex_attributes if src == "vertex_attributes" else mesh.visual.vertex_attributes)[name]
    stored = np.asarray(stored, dtype=np.float64)[:, comp]
    enc = record.get("encoding", {"scale": 1.0, "offset": 0.0})
    factor = record["normalization"]["factor"]
    got = (stored * enc["scale"] + enc["offset"]) / factor
    dist, idx = cKDTree(ref_pos).query(mesh.vertices)
    assert dist.max() == 0, "every vertex at a reference position"
    slack = 2.0**-23 * (abs(enc["scale"]) + abs(enc["offset"]) + 2 * np.abs(ref_val).max())
    assert np.abs(got - ref_val[idx]).max() <= slack, f"{pack}: max error {np.abs(got - ref_val[idx]).max()}"
