"""curvbake.ray on a local 2-CPU Ray cluster: 300 small assets (10 broken) bake with exactly the
broken ones failed and named, outputs byte-identical to `curvbake bake DIR --out-dir`; a re-run
after the driver was killed midway bakes only the assets its manifest does not have."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ray = pytest.importorskip("ray")

import curvbake.ray as cray
from conftest import run_cli, torus, uv_sphere, write_glb, write_obj

N_GOOD, N_BROKEN = 290, 10
FLAGS = {"preset": "fast"}


def broken_assets(folder: Path):
    """Ten different ways an asset is bad."""
    p, f = uv_sphere(1.0, 12, 8)
    good = folder / "tmp-good.glb"
    write_glb(good, p, f)
    data = good.read_bytes()
    good.unlink()
    bad = {
        "broken00_truncated.glb": data[: len(data) // 2],
        "broken01_noise.glb": bytes(range(256)) * 4,
        "broken02_empty.obj": b"",
        "broken03_badjson.glb": data[:20] + b"x" + data[21:],
        "broken04_wrongversion.glb": data[:4] + b"\x01" + data[5:],
        "broken05_index.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
        "broken06_text.gltf": b"this is not json",
        "broken07_nobuffer.gltf": json.dumps({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36, "uri": "missing.bin"}],
                                              "bufferViews": [{"buffer": 0, "byteLength": 36}],
                                              "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
                                              "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]}).encode(),
        "broken08_nan.obj": b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
    }
    write_glb(folder / "broken09_index.glb", p, np.where(f == 3, len(p) + 5, f))
    bad["broken09_index.glb"] = None
    for name, b in bad.items():
        if b is not None:
            (folder / name).write_bytes(b)
    return sorted(bad)


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    root = tmp_path_factory.mktemp("library")
    src = root / "in"
    src.mkdir()
    rng = np.random.default_rng(7)
    for i in range(N_GOOD):
        if i % 2:
            p, f = torus(1.0, rng.uniform(0.2, 0.45), int(rng.integers(16, 64)), int(rng.integers(10, 40)))
        else:
            p, f = uv_sphere(rng.uniform(0.5, 3), int(rng.integers(16, 64)), int(rng.integers(10, 40)))
        (write_glb if i % 3 else write_obj)(src / f"asset{i:03d}.{'glb' if i % 3 else 'obj'}", p, f)
    broken = broken_assets(src)
    cli = root / "cli"
    r = run_cli("bake", src, "--out-dir", cli, "-q", "--preset", FLAGS["preset"], "--summary", root / "cli.json", check=False)
    assert r.returncode == 1, r.stderr
    summary = json.loads((root / "cli.json").read_text())
    cli_failed = sorted(os.path.basename(f["input"]) for f in summary["files"] if f["status"] == "failed")
    assert cli_failed == broken, cli_failed  # the fixture's own check: exactly these are bad
    return src, cli, broken


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def assert_same_outputs(out: Path, cli: Path):
    names = sorted(p.name for p in cli.iterdir() if p.suffix in (".glb", ".gltf", ".bin"))
    assert len(names) >= N_GOOD
    for n in names:
        assert (out / n).read_bytes() == (cli / n).read_bytes(), n


def test_library_bakes_with_exactly_the_broken_assets_failed(library, cluster, tmp_path):
    src, cli, broken = library
    out = tmp_path / "out"
    s = cray.bake_library([src], out, max_memory="512M", progress=False, **FLAGS)
    failed = sorted(os.path.basename(f["input"]) for f in s["files"] if f["status"] == "failed")
    assert failed == broken
    assert (s["inputs"], s["ok"], s["failed"], s["skipped"]) == (N_GOOD + N_BROKEN, N_GOOD, N_BROKEN, 0)
    assert all(f["error"].startswith(str(src)) for f in s["files"] if f["status"] == "failed")
    assert_same_outputs(out, cli)
    lines = (out / cray.MANIFEST).read_text().splitlines()
    assert len(lines) == N_GOOD + N_BROKEN
    # A second run skips every baked asset and retries only the failed ones.
    again = cray.bake_library([src], out, max_memory="512M", progress=False, **FLAGS)
    assert (again["skipped"], again["failed"], again["ok"]) == (N_GOOD, N_BROKEN, 0)
    # Other options are another key: nothing is skipped.
    keys = {json.loads(l)["key"] for l in lines}
    assert cray.content_key(str(src / "asset001.glb"), {"preset": "accurate"}) not in keys


def session_pids(sid: int):
    pids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                stat = Path(f"/proc/{d}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[3]) == sid:
                pids.append(int(d))
    return pids


def test_rerun_after_killing_the_driver_completes_only_the_missing(library, cluster, tmp_path):
    src, cli, broken = library
    out = tmp_path / "out"
    manifest = out / cray.MANIFEST
    cmd = [sys.executable, "-m", "curvbake.ray", str(src), "--out-dir", str(out), "--num-cpus", "2",
           "--max-memory", "512M", "-q", "--preset", FLAGS["preset"]]
    env = dict(os.environ, RAY_ADDRESS="")
    driver = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    try:
        deadline = time.time() + 90
        while time.time() < deadline and driver.poll() is None:
            if manifest.exists() and len(manifest.read_text().splitlines()) >= 60:
                break
            time.sleep(0.05)
        assert driver.poll() is None, "the driver finished before it could be killed"
    finally:
        # The driver and the local cluster it started are this session's processes.
        for pid in session_pids(driver.pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        driver.wait()
    recorded = [json.loads(l) for l in manifest.read_text().splitlines() if l.strip().endswith("}")]
    baked_before = {r["input"] for r in recorded if r["status"] == "ok"}
    assert 60 <= len(recorded) < N_GOOD + N_BROKEN
    s = cray.bake_library([src], out, max_memory="512M", progress=False, **FLAGS)
    skipped = {f["input"] for f in s["files"] if f["status"] == "skipped"}
    assert skipped == baked_before
    assert s["ok"] == N_GOOD - len(baked_before) and s["failed"] == N_BROKEN
    assert sorted(os.path.basename(f["input"]) for f in s["files"] if f["status"] == "failed") == broken
    assert_same_outputs(out, cli)
