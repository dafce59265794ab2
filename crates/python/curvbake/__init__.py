"""curvbake for Python: per-vertex mean curvature of meshes (NumPy in, NumPy out), and baking it
into glTF/GLB/OBJ assets, one file, a folder, or a library across a Ray cluster (:mod:`curvbake.ray`).

Every computation is the curvbake library's (the ``curvbake`` CLI runs the same code): values from
:func:`curvature` equal the ``_CURVATURE`` attribute ``curvbake bake`` writes for the same mesh, bit
for bit. The GIL is released while curvbake works, Ctrl-C stops it between stages, and ``threads=``
sets the number of worker threads of one call (default: one per core).

Sign convention: ``H = (k1 + k2) / 2``, positive where the surface is convex with respect to its
outward normal (a sphere of radius r with outward-wound faces gives ``+1/r``).
"""

from __future__ import annotations

import os
import warnings as _warnings
from typing import Any, Iterable, List, Optional, Union

from . import _curvbake
from .errors import CurvbakeError, InputError, IoError, ResourceError, UsageError

__version__ = _curvbake.__version__

PathLike = Union[str, "os.PathLike[str]"]


def curvature(
    vertices,
    faces,
    *,
    preset: str = "auto",
    scale: Optional[float] = None,
    method: Optional[str] = None,
    normalize: Optional[str] = None,
    principal: bool = False,
    threads: Optional[int] = None,
):
    """Per-vertex mean curvature of a triangle mesh, as ``curvbake bake`` computes and writes it.

    Args:
        vertices: (n, 3) array of float32 or float64 positions (C- or F-ordered, or a strided view;
            C-contiguous float64 is read in place, anything else once into curvbake's own buffer).
        faces: (m, 3) array of int32, int64 or uint32 vertex indices (triangles).
        preset: ``"auto"`` (default: measures the mesh and chooses), ``"fast"``, ``"balanced"`` or
            ``"accurate"``, as ``curvbake bake --preset``.
        scale: the estimate's length scale (not yet supported by the library: raises UsageError).
        method: ``"quadric"`` or ``"cotan"`` (``--method``); ``None`` keeps the preset's.
        normalize: ``"none"`` (values in 1/mesh units, the default), ``"bbox"`` (times the bounding-box
            diagonal) or ``"length=L"`` (``--normalize``).
        principal: also return the principal curvatures and directions.
        threads: worker threads for this call (default: one per core); results are identical for
            any number.

    Returns:
        ``principal=False``: ``H``, a float32 array of shape (n,): the mean curvature of each input
        vertex (vertices at one position share the value: the mesh is welded by exact position).

        ``principal=True``: a tuple ``(H, k1, k2, dir1, dir2)``: ``H``, ``k1`` and ``k2`` float32
        arrays of shape (n,) with ``k1 >= k2`` (normalised as ``H``), ``dir1`` and ``dir2`` float64
        arrays of shape (n, 3), the unit principal directions (zero where the estimator gives none).

    Raises:
        ValueError: bad arrays: wrong shape or dtype, empty, NaN or infinite positions, negative or
            out-of-range indices.
        UsageError: a bad option (``preset``, ``method``, ``normalize``, ``threads``).
        InputError: the mesh cannot be estimated (e.g. values beyond float32's range).

    Example:
        >>> import numpy as np, curvbake
        >>> H = curvbake.curvature(vertices, faces)            # doctest: +SKIP
        >>> H, k1, k2, d1, d2 = curvbake.curvature(vertices, faces, principal=True)  # doctest: +SKIP
    """
    mean, k1, k2, d1, d2, info = _curvbake.curvature(
        vertices, faces, preset, scale, method, normalize, principal, threads
    )
    for w in info["warnings"]:
        _warnings.warn(w, RuntimeWarning, stacklevel=2)
    if principal:
        return mean, k1, k2, d1, d2
    return mean


def bake(input: PathLike, output: PathLike, **options: Any) -> dict:
    """Bakes curvature into one asset: ``curvbake bake INPUT -o OUTPUT`` with ``options`` as flags.

    Options are the CLI's flags with ``_`` for ``-``: ``preset=``, ``method=``, ``rings=``,
    ``radius=``, ``radius_edges=``, ``degree=``, ``smooth=``, ``normalize=``, ``attribute=``,
    ``pack=`` (``"custom"``, ``"texcoord:1"``, ``"color:r"``, ``"color1"``, ``"portable"``),
    ``principal=True``, ``morph_targets=True``, ``weld_tolerance=``, ``space=``, ``obj_normals=``,
    ``obj_crease_angle=``, ``effects=`` (a list or comma-separated string), ``material=`` (a name or
    index, or a list), ``profile=`` (a profile file, or the dict :func:`calibrate` returns),
    ``max_memory=`` (``"8G"`` or bytes), ``scale=`` (``"0.02d"`` or a length), ``scale_from=``
    (a baked file whose recorded scale to reuse), ``from_=`` (``--from``: a baked file whose
    values to sample at the closest surface point), ``report=`` (a path for the JSON report),
    ``allow_external_uris=True``, ``overwrite_input=True``; and ``threads=``.

    The output is written atomically (nothing is written on error). Returns the report (the JSON
    ``--report`` writes: per primitive counts, fallbacks, value statistics, timings; plus
    ``baked`` and ``skipped`` counts). Raises :class:`InputError`, :class:`ResourceError`,
    :class:`UsageError` or :class:`IoError` with the CLI's message.
    """
    return _curvbake.bake(os.fspath(input), os.fspath(output), **options)


def bake_many(inputs: Iterable[PathLike], out_dir: PathLike, **options: Any) -> List[dict]:
    """Bakes many assets into ``out_dir``, as ``curvbake bake INPUT... --out-dir DIR``.

    ``inputs``: files and folders (a folder's .gltf/.glb/.obj files). Each input becomes
    ``out_dir/<stem>.glb`` (``<stem>.gltf`` for a .gltf input). Files are baked in parallel; a file
    that fails is reported and the others go on. Options as :func:`bake` (without ``report=``), and
    ``same_scale=True``: every file at the scale of the first input in path order (``--same-scale``).

    Returns one entry per input, the entries of the CLI's ``--summary`` JSON: ``input``,
    ``output``, ``status`` (``"ok"`` or ``"failed"``), ``baked``/``skipped`` primitive counts and
    ``warnings``, or ``error`` (the CLI's message) and ``kind`` (``"input"``, ``"resource"``,
    ``"usage"``, ``"io"``, ``"resource_limit"``); ``seconds``. Raises only for a problem with the call itself (bad
    options, a missing input, an unwritable ``out_dir``); Ctrl-C stops before the next file.
    """
    return _curvbake.bake_many([os.fspath(p) for p in inputs], os.fspath(out_dir), **options)


def inspect(path: PathLike, *, allow_external_uris: bool = False) -> str:
    """What ``curvbake inspect FILE`` prints: meshes, primitives, attributes with value ranges and
    curvbake's bake records, as text tables."""
    return _curvbake.inspect(os.fspath(path), allow_external_uris)


def calibrate(
    input: PathLike,
    output: PathLike,
    *,
    effects: Union[str, Iterable[str]] = "diffuse-gain,ambient-attenuation",
    material: Union[None, str, Iterable[str]] = None,
    radius: Union[None, float, Iterable[float]] = None,
    rays: Optional[int] = None,
    ao_distance: Optional[float] = None,
    albedo: Optional[float] = None,
    seed: Optional[int] = None,
    weld_tolerance: Optional[float] = None,
    allow_external_uris: bool = False,
    threads: Optional[int] = None,
) -> dict:
    """Fits the lighting model per material against ray-traced references, as ``curvbake
    calibrate INPUT -o OUTPUT``: writes the profile to ``output`` and returns it (a dict), which
    ``bake(..., profile=output)`` (or ``profile=`` the dict) accepts. Options as the CLI's flags:
    ``material=`` names or indices, ``radius=`` candidate radii (fractions of the diagonal),
    ``rays=``, ``ao_distance=``, ``albedo=``, ``seed=``."""
    if not isinstance(effects, str):
        effects = ",".join(effects)
    mats = [material] if isinstance(material, str) else [str(m) for m in (material or [])]
    radii = [radius] if isinstance(radius, (int, float)) else list(radius or [])
    return _curvbake.calibrate(
        os.fspath(input),
        os.fspath(output),
        effects,
        mats,
        [float(r) for r in radii],
        rays,
        ao_distance,
        albedo,
        seed,
        weld_tolerance,
        allow_external_uris,
        threads,
    )


def shader(lang: str, effects: Union[str, Iterable[str]] = "diffuse-gain,ambient-attenuation") -> str:
    """The lighting snippet ``curvbake shader --lang LANG --effects LIST`` prints (``"wgsl"`` or
    ``"glsl"``; effects ``diffuse-gain``, ``ambient-attenuation``, comma-separated or a list)."""
    if not isinstance(effects, str):
        effects = ",".join(effects)
    return _curvbake.shader(lang, effects)


__all__ = [
    "curvature",
    "bake",
    "bake_many",
    "inspect",
    "calibrate",
    "shader",
    "CurvbakeError",
    "InputError",
    "ResourceError",
    "UsageError",
    "IoError",
]
