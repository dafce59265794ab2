"""curvbake.trimesh: values of a trimesh mesh, written by trimesh's glTF export as _CURVATURE."""

from __future__ import annotations

import numpy as np
import trimesh

import curvbake
import curvbake.trimesh as ct
from conftest import accessor, bits, read_glb


def test_curvature_of_a_trimesh_mesh():
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=2.0)
    h = ct.curvature(mesh, preset="fast")
    assert h.dtype == np.float32 and h.shape == (len(mesh.vertices),)
    assert np.array_equal(bits(h), bits(curvbake.curvature(mesh.vertices, mesh.faces, preset="fast")))
    assert np.allclose(h, 0.5, rtol=0.05)  # a coarse sphere of radius 2


def test_trimesh_export_writes_the_curvature_attribute(tmp_path):
    mesh = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3, major_sections=40, minor_sections=20)
    h = ct.attach(mesh)
    out = tmp_path / "t.glb"
    mesh.export(out)
    doc, bin_ = read_glb(out)
    [prim] = doc["meshes"][0]["primitives"]
    assert "_CURVATURE" in prim["attributes"], prim["attributes"]
    back = accessor(doc, bin_, prim["attributes"]["_CURVATURE"])
    pos = accessor(doc, bin_, prim["attributes"]["POSITION"])
    assert len(back) == len(h)
    # trimesh writes its own vertex order: match values by position.
    order = np.lexsort(mesh.vertices.T.astype(np.float32))
    order_back = np.lexsort(pos.T)
    assert np.array_equal(bits(back[order_back]), bits(h[order]))
    # And trimesh reads it back as a vertex attribute.
    loaded = trimesh.load(out, force="mesh")
    assert "_CURVATURE" in loaded.vertex_attributes


def test_attach_checks_name_and_shape():
    mesh = trimesh.creation.box()
    import pytest

    with pytest.raises(ValueError, match="start with '_'"):
        ct.attach(mesh, name="CURV")
    with pytest.raises(ValueError, match="shape"):
        ct.attach(mesh, values=np.zeros(3))
