"""bake / bake_many / inspect / shader / calibrate: the CLI's outputs, reports and messages."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import curvbake
from conftest import ROOT, cli_error_line, run_cli, torus, uv_sphere, write_glb, write_obj

SPOT = ROOT / "fixtures" / "real-meshes" / "spot.obj"
SPHERE = ROOT / "fixtures" / "generated" / "seam_split_sphere.glb"


def test_bake_writes_the_cli_bytes_and_returns_the_report(tmp_path):
    for src, flags in [(SPOT, {}), (SPHERE, {"pack": "texcoord:1", "principal": True, "preset": "fast"})]:
        cli_out, py_out = tmp_path / "cli.glb", tmp_path / "py.glb"
        cli_flags = []
        for k, v in flags.items():
            cli_flags += [f"--{k.replace('_', '-')}"] + ([] if v is True else [str(v)])
        run_cli("bake", src, "-o", cli_out, "-q", *cli_flags)
        rep = curvbake.bake(src, py_out, **flags)
        assert py_out.read_bytes() == cli_out.read_bytes(), src
        assert rep["baked"] >= 1 and rep["skipped"] >= 0
        assert rep["output"] == str(py_out) and rep["primitives"][0]["vertices"] > 0


def test_bake_report_option_writes_the_report_file(tmp_path):
    out, rp = tmp_path / "o.glb", tmp_path / "r.json"
    rep = curvbake.bake(SPOT, out, report=rp)
    import json

    on_disk = json.loads(rp.read_text())
    assert on_disk["input"] == str(SPOT) and on_disk["primitives"] == rep["primitives"]


def make_batch(folder, n=8, broken=("bad.glb",)):
    folder.mkdir()
    for i in range(n):
        p, f = (torus(nu=16 + 2 * i, nv=10) if i % 2 else uv_sphere(1 + i, 12 + i, 8))
        (write_glb if i % 3 else write_obj)(folder / f"m{i:02d}.{'glb' if i % 3 else 'obj'}", p, f)
    for b in broken:
        (folder / b).write_bytes(b"glTF\x02\x00\x00\x00 truncated")


def test_bake_many_matches_the_cli_batch(tmp_path):
    src = tmp_path / "in"
    make_batch(src)
    cli_dir, py_dir = tmp_path / "cli", tmp_path / "py"
    r = run_cli("bake", src, "--out-dir", cli_dir, "-q", "--preset", "fast", check=False)
    assert r.returncode == 1  # one input is broken
    import json

    cli = {os.path.basename(f["input"]): f for f in json.loads(r.stdout)["files"]}
    entries = curvbake.bake_many([src], py_dir, preset="fast", threads=2)
    assert len(entries) == len(cli) == 9
    for e in entries:
        c = cli[os.path.basename(e["input"])]
        assert e["status"] == c["status"], e
        if e["status"] == "ok":
            name = os.path.basename(e["output"])
            assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes()
            assert (e["baked"], e["skipped"]) == (c["baked"], c["skipped"])
        else:
            assert e["error"] == c["error"] and e["kind"] == "input"
            assert os.path.basename(e["input"]) == "bad.glb"


def test_exceptions_have_kinds_and_the_cli_message(tmp_path):
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"glTF\x02\x00\x00\x00 truncated")
    out = tmp_path / "o.glb"
    cases = [
        (curvbake.InputError, [bad, out], {}, []),
        (curvbake.IoError, [tmp_path / "missing.glb", out], {}, []),
        (curvbake.UsageError, [SPOT, out], {"preset": "quick"}, ["--preset", "quick"]),
        (curvbake.UsageError, [SPOT, out], {"pack": "colour"}, ["--pack", "colour"]),
        (curvbake.UsageError, [SPOT, out], {"method": "spline"}, ["--method", "spline"]),
        (curvbake.UsageError, [SPOT, out], {"normalize": "length=-1"}, ["--normalize", "length=-1"]),
        (curvbake.UsageError, [SPOT, out], {"max_memory": "lots"}, ["--max-memory", "lots"]),
        (curvbake.UsageError, [SPOT, out], {"degree": 7}, ["--degree", "7"]),
        (curvbake.InputError, [SPOT, tmp_path / "o.png"], {}, []),  # the library files it under input
        (curvbake.ResourceError, [SPOT, out], {"max_memory": "1K"}, ["--max-memory", "1K"]),
        (curvbake.IoError, [SPOT, tmp_path / "no" / "such" / "dir" / "o.glb"], {}, []),  # checked before any work
    ]
    for cls, (i, o), kw, flags in cases:
        with pytest.raises(cls) as e:
            curvbake.bake(i, o, **kw)
        assert isinstance(e.value, curvbake.CurvbakeError)
        r = run_cli("bake", i, "-o", o, *flags, check=False)
        assert r.returncode != 0
        assert str(e.value) == cli_error_line(r), (cls, kw)
        assert not out.exists()
    assert issubclass(curvbake.IoError, OSError) and issubclass(curvbake.UsageError, ValueError)
    with pytest.raises(curvbake.UsageError, match="unknown option 'presets'"):
        curvbake.bake(SPOT, out, presets="fast")


def test_inspect_and_shader_are_the_cli_output(tmp_path):
    assert curvbake.inspect(SPHERE) == run_cli("inspect", SPHERE).stdout
    for lang in ("wgsl", "glsl"):
        for eff in ("diffuse-gain", "diffuse-gain,ambient-attenuation", "none"):
            assert curvbake.shader(lang, eff) == run_cli("shader", "--lang", lang, "--effects", eff).stdout
    assert curvbake.shader("wgsl", ["diffuse-gain", "ambient-attenuation"]) == curvbake.shader("wgsl")
    with pytest.raises(curvbake.UsageError, match="unknown shader language 'hlsl'"):
        curvbake.shader("hlsl")
    with pytest.raises(curvbake.InputError):
        bad = tmp_path / "bad.glb"
        bad.write_bytes(b"not a glb")
        curvbake.inspect(bad)


def test_calibrate_is_the_cli_profile(tmp_path):
    src = tmp_path / "s.glb"
    p, f = uv_sphere(1.0, 24, 12)
    write_glb(src, p, f, material=True)
    cli = tmp_path / "cli.json"
    run_cli("calibrate", src, "-o", cli, "--rays", "16", "--effects", "ambient-attenuation", "-q")
    py = tmp_path / "py.json"
    prof = curvbake.calibrate(src, py, rays=16, effects=["ambient-attenuation"])
    assert py.read_bytes() == cli.read_bytes()
    assert isinstance(prof, dict) and prof


def test_ctrl_c_stops_bake_many_between_files(tmp_path):
    src = tmp_path / "in"
    make_batch(src, n=60, broken=())
    out = tmp_path / "out"
    code = f"import curvbake; curvbake.bake_many([{str(src)!r}], {str(out)!r}, preset='accurate', threads=1)"
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not (out.exists() and any(out.iterdir())):
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0 and "KeyboardInterrupt" in err
    assert 0 < len(list(out.glob("*.glb"))) < 60
