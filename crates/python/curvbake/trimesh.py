"""trimesh glue: curvature of a ``trimesh.Trimesh`` and the values as a glTF attribute.

>>> import trimesh, curvbake.trimesh
>>> mesh = trimesh.load("model.glb", force="mesh")            # doctest: +SKIP
>>> curvbake.trimesh.attach(mesh)                             # doctest: +SKIP
>>> mesh.export("model.curv.glb")  # writes the _CURVATURE vertex attribute  # doctest: +SKIP

trimesh itself is imported by the caller; this module only reads ``mesh.vertices``/``mesh.faces``
and writes ``mesh.vertex_attributes``.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

import curvbake

ATTRIBUTE = "_CURVATURE"


def curvature(mesh: Any, **options: Any) -> np.ndarray:
    """Mean curvature per vertex of ``mesh`` (a ``trimesh.Trimesh``), float32 of shape (n,), as
    :func:`curvbake.curvature` (same keyword options) computes it for ``mesh.vertices`` and
    ``mesh.faces``. trimesh's arrays are read in place when C-contiguous float64/int64."""
    return curvbake.curvature(np.asarray(mesh.vertices), np.asarray(mesh.faces), **options)


def attach(mesh: Any, name: str = ATTRIBUTE, values: Optional[np.ndarray] = None, **options: Any) -> np.ndarray:
    """Stores curvature (``values``, or :func:`curvature` of the mesh) as
    ``mesh.vertex_attributes[name]`` (float32), which trimesh's glTF/GLB export writes as the
    vertex attribute ``name`` (``_CURVATURE`` by default: glTF's custom attributes start with
    ``_``). Returns the values."""
    if not name.startswith("_"):
        raise ValueError(f"glTF custom attribute names start with '_', got {name!r}")
    h = curvature(mesh, **options) if values is None else np.asarray(values, dtype=np.float32)
    if h.shape != (len(mesh.vertices),):
        raise ValueError(f"values must have shape ({len(mesh.vertices)},), got {h.shape}")
    mesh.vertex_attributes[name] = h
    return h


__all__ = ["curvature", "attach", "ATTRIBUTE"]
