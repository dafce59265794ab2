"""Asset families through the package: ``from_=``, ``scale_from=`` and ``same_scale=`` give the
CLI's bytes (``--from``, ``--scale-from``, ``--same-scale``), and their errors are the CLI's."""

from __future__ import annotations

import pytest

import curvbake
from conftest import cli_error_line, read_glb, run_cli, torus, write_glb


def lods(folder):
    """A torus and a coarser tessellation of it (an LOD of the same surface)."""
    folder.mkdir()
    fine, coarse = folder / "a-lod0.glb", folder / "b-lod1.glb"
    write_glb(fine, *torus(nu=64, nv=32))
    write_glb(coarse, *torus(nu=32, nv=16))
    return fine, coarse


def record(path):
    """The first primitive's bake record (``extras.curvbake``)."""
    doc, _ = read_glb(path)
    return doc["meshes"][0]["primitives"][0]["extras"]["curvbake"]


def test_family_options_are_the_cli_flags(tmp_path):
    fine, coarse = lods(tmp_path / "in")
    lod0, cli0 = tmp_path / "lod0.glb", tmp_path / "c0.glb"
    curvbake.bake(fine, lod0, scale="0.1d")
    run_cli("bake", fine, "-o", cli0, "--scale", "0.1d", "-q")
    assert lod0.read_bytes() == cli0.read_bytes()
    for kw, flags in [({"from_": lod0}, ["--from", lod0]), ({"scale_from": lod0}, ["--scale-from", lod0])]:
        py, cli = tmp_path / "py.glb", tmp_path / "cli.glb"
        rep = curvbake.bake(coarse, py, **kw)
        run_cli("bake", coarse, "-o", cli, "-q", *flags)
        assert py.read_bytes() == cli.read_bytes(), kw
        assert rep["baked"] == 1
    # `from` itself, as a dict key, is the same option.
    py2, cli2 = tmp_path / "py2.glb", tmp_path / "cli2.glb"
    curvbake.bake(coarse, py2, **{"from": lod0})
    run_cli("bake", coarse, "-o", cli2, "-q", "--from", lod0)
    assert py2.read_bytes() == cli2.read_bytes()
    assert record(py2)["from"]["file"] == "lod0.glb"
    # The batch: every file at the first one's (in path order) scale, as the CLI.
    py_dir, cli_dir = tmp_path / "py", tmp_path / "cli"
    entries = curvbake.bake_many([coarse, fine], py_dir, scale="0.1d", same_scale=True)
    assert [e["status"] for e in entries] == ["ok", "ok"]
    run_cli("bake", coarse, fine, "--out-dir", cli_dir, "--scale", "0.1d", "--same-scale", "-q")
    for name in ("a-lod0.glb", "b-lod1.glb"):
        assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name
    # a-lod0 is first in path order (given second): its 0.1 x diagonal is both files' length.
    a, b = record(py_dir / "a-lod0.glb"), record(py_dir / "b-lod1.glb")
    assert a["scale"]["length"] == b["scale"]["length"] == record(lod0)["scale"]["length"]


def test_family_errors_are_the_cli_messages(tmp_path):
    fine, coarse = lods(tmp_path / "in")
    out = tmp_path / "o.glb"
    cases = [
        (curvbake.InputError, {"scale_from": fine}, ["--scale-from", fine]),  # no bake record
        (curvbake.IoError, {"from_": tmp_path / "missing.glb"}, ["--from", tmp_path / "missing.glb"]),
    ]
    for cls, kw, flags in cases:
        with pytest.raises(cls) as e:
            curvbake.bake(coarse, out, **kw)
        r = run_cli("bake", coarse, "-o", out, *flags, check=False)
        assert r.returncode == 1
        assert str(e.value) == cli_error_line(r), kw
        assert not out.exists()
    with pytest.raises(curvbake.UsageError, match="--same-scale is for several files"):
        curvbake.bake(coarse, out, scale="0.1d", same_scale=True)
    assert not out.exists()
