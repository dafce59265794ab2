"""`curvbake-bench --quick`: its outputs are complete, consistent and describe what was measured.

Runs the real bench binary (crates/bench) once (module fixture, a few seconds) and checks properties of what it wrote:
row counts, finiteness, Pareto flags against the definition, the SVG's structure, the exported
meshes (noise really is sigma x mean edge length along the normal) and that an independent
Python implementation of the error metric reproduces curvbake's numbers from the exported values.
"""

import csv
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import _meshes as M

# Every surface class the bench builds by default: the five regular ones, then irregular,
# graded, anisotropic and far-offset f32.
SURFACES = ["sphere", "ellipsoid", "torus", "cylinder", "saddle", "sphere-random", "sphere-graded",
            "ellipsoid-random", "torus-aniso", "sphere-far-f32"]
NOISE = [0.0, 0.05, 0.2]
SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def quick(tmp_path_factory, bench_exe):
    out = tmp_path_factory.mktemp("bench")
    export = tmp_path_factory.mktemp("export")
    proc = M.run_bench("--quick", "--out", out, "--export-meshes", export, "--quiet", exe=bench_exe, timeout=300)
    return {
        "out": out,
        "export": export,
        "stdout": proc.stdout,
        "json": json.loads((out / "bench.json").read_text()),
        "csv": list(csv.DictReader((out / "bench.csv").open())),
        "md": (out / "bench.md").read_text(),
    }


def test_prints_the_files_it_wrote(quick):
    listed = {line.strip() for line in quick["stdout"].splitlines() if line.strip()}
    expected = {str(quick["out"] / n) for n in ("bench.md", "bench.csv", "bench.json", "bench-2k.svg")}
    assert listed == expected


def test_one_row_per_setting_surface_and_noise(quick):
    data, rows = quick["json"], quick["csv"]
    settings = [s["id"] for s in data["settings"]]
    assert len(settings) >= 5 and len(set(settings)) == len(settings)
    assert len(rows) == len(settings) * len(SURFACES) * len(NOISE) == len(data["records"])
    keys = {(r["surface"], float(r["noise"]), r["setting"]) for r in rows}
    assert keys == {(s, n, k) for s in SURFACES for n in NOISE for k in settings}
    assert data["summary"] and len(data["summary"]) == len(settings) * len(NOISE)
    # CSV and JSON carry the same numbers.
    by_key = {(r["surface"], r["noise"], r["setting"]): r for r in data["records"]}
    for r in rows:
        j = by_key[(r["surface"], float(r["noise"]), r["setting"])]
        assert float(r["error"]) == pytest.approx(j["error"], rel=1e-12)
        assert int(r["vertices"]) == j["vertices"] and r["pareto"] == str(j["pareto"]).lower()


def test_values_are_finite_and_plausible(quick):
    threads = quick["json"]["machine"]["threads"]
    assert threads >= 1
    for r in quick["json"]["records"]:
        assert np.isfinite(r["error"]) and r["error"] >= 0, r
        assert np.isfinite(r["error_p95"]) and r["error_p95"] >= 0, r
        assert r["ns_per_vertex"] > 0 and len(r["seconds"]) >= 1 and r["threads"] == threads
        assert 1000 <= r["vertices"] <= 4000, "quick meshes are ~2k vertices"
        assert 0 < r["evaluated"] <= r["vertices"]
        if r["surface"] in ("cylinder", "saddle"):
            assert r["evaluated"] < r["vertices"], "open patches exclude boundary vertices"
    # Sanity of the measurement itself: on clean closed surfaces the unsmoothed estimators
    # (quadric 2-ring, cotan) are within 10 % even on these coarse meshes, and noise makes
    # the 2-ring fit worse.
    recs = quick["json"]["records"]
    for r in recs:
        if r["noise"] == 0 and r["surface"] in ("sphere", "ellipsoid", "torus") and r["setting"] in ("quadric-d2-rings2", "cotan"):
            assert r["error"] < 0.1, r
    # (Not on the 13:1 torus: a k-ring spans 13x more along the short edges, and that bias,
    # ~1000 % here, dwarfs the noise's; auto uses tangent-plane balls there.)
    for s in SURFACES:
        e = {r["noise"]: r["error"] for r in recs if r["surface"] == s and r["setting"] == "quadric-d2-rings2"}
        if s == "torus-aniso":
            assert e[0.0] > 1.0, (s, e)
            continue
        assert e[0.0] < e[0.05] < e[0.2], (s, e)


def test_equal_options_give_identical_results(quick):
    """Settings with the same options (e.g. preset-fast and quadric-d2-rings2) must agree bit for
    bit: the estimator is deterministic."""
    opts = {s["id"]: s["options"] for s in quick["json"]["settings"]}
    recs = quick["json"]["records"]
    pairs = [(a, b) for a in opts for b in opts if a < b and opts[a] == opts[b]]
    for a, b in pairs:
        ea = {(r["surface"], r["noise"]): r["error"] for r in recs if r["setting"] == a}
        eb = {(r["surface"], r["noise"]): r["error"] for r in recs if r["setting"] == b}
        assert ea == eb, (a, b)


def _dominates(p, q):
    return p[0] <= q[0] and p[1] <= q[1] and (p[0] < q[0] or p[1] < q[1])


def _check_front(points, flags):
    for i, p in enumerate(points):
        dominated = any(_dominates(q, p) for j, q in enumerate(points) if j != i)
        assert flags[i] == (not dominated), (i, p, flags[i])


def test_pareto_flags_match_the_definition(quick):
    recs = quick["json"]["records"]
    for s in SURFACES:
        for n in NOISE:
            group = [r for r in recs if r["surface"] == s and r["noise"] == n]
            _check_front([(r["ns_per_vertex"], r["error"]) for r in group], [r["pareto"] for r in group])
    summary = quick["json"]["summary"]
    for n in NOISE:
        group = [r for r in summary if r["noise"] == n]
        assert any(r["pareto"] for r in group)
        _check_front([(r["ns_per_vertex"], r["geomean_error"]) for r in group], [r["pareto"] for r in group])
        # Summary rows are geometric means over the five surfaces.
        for row in group:
            errs = [r["error"] for r in recs if r["noise"] == n and r["setting"] == row["setting"]]
            assert len(errs) == len(SURFACES)
            assert row["geomean_error"] == pytest.approx(np.exp(np.mean(np.log(errs))), rel=1e-9)
            assert row["max_error"] == max(errs)


def test_svg_is_xml_with_a_point_per_summary_row(quick):
    root = ET.parse(quick["out"] / "bench-2k.svg").getroot()
    assert root.tag == SVG + "svg"
    summary = quick["json"]["summary"]
    series = [g for g in root.iter(SVG + "g") if g.get("class") == "series"]
    assert [g.get("data-label") for g in series] == ["clean", "noise σ=0.05·edge", "noise σ=0.2·edge"]
    for g, n in zip(series, NOISE):
        rows = [r for r in summary if r["noise"] == n]
        circles = [c for c in g.iter(SVG + "circle") if "pt" in c.get("class", "").split()]
        assert len(circles) == len(rows)
        fronts = [c for c in circles if "front" in c.get("class").split()]
        assert len(fronts) == sum(r["pareto"] for r in rows)
        # The front line joins the front points left to right (increasing time).
        line = [p for p in g.iter(SVG + "polyline") if p.get("class") == "front-line"]
        assert len(line) == 1
        xs = [float(pt.split(",")[0]) for pt in line[0].get("points").split()]
        assert len(xs) == len(fronts) and xs == sorted(xs)
    # Log axes: decade labels are powers of ten.
    labels = [t.text for g in root.iter(SVG + "g") if g.get("class") == "tick-labels" for t in g]
    assert labels and all(float(t) > 0 and np.isclose(np.log10(float(t)), round(np.log10(float(t)))) for t in labels)


def test_markdown_lists_every_setting(quick):
    for s in quick["json"]["settings"]:
        assert f"| `{s['id']}` |" in quick["md"]
    # Machine, date and command stated once each, as bench/README.md's generator requires.
    machine = quick["json"]["machine"]
    provenance = {label: [ln for ln in quick["md"].splitlines() if ln.startswith(f"- {label}: ")]
                  for label in ("Machine", "Date", "Command")}
    assert all(len(v) == 1 for v in provenance.values()), provenance
    assert f"{machine['threads']} threads" in provenance["Machine"][0] and machine["cpu"] in provenance["Machine"][0]
    assert provenance["Date"][0] == f"- Date: {machine['date']}"
    assert provenance["Command"][0] == f"- Command: `{' '.join(quick['json']['command'])}`"


def test_export_reproduces_the_metric_and_the_noise(quick):
    manifest = M.load_export(quick["export"])
    assert len(manifest["cases"]) == len(SURFACES) * len(NOISE)
    recs = {(r["surface"], r["noise"], r["setting"]): r for r in quick["json"]["records"]}
    clean = {}
    for case in manifest["cases"]:
        a = case["load"]()
        V, F, H, mask = a["positions"], a["triangles"], a["analytic"], a["mask"]
        assert V.shape == (case["vertices"], 3) and F.shape == (case["triangles"], 3)
        assert F.max() < len(V) and np.all(np.isfinite(H)) and mask.sum() == recs[(case["surface"], case["noise"], "cotan")]["evaluated"]
        assert case["estimates"], "default export settings include the presets"
        for setting in case["estimates"]:
            r = recs[(case["surface"], case["noise"], setting)]
            assert M.relative_error(a["h:" + setting], H, mask) == pytest.approx(r["error"], rel=1e-9)
            assert M.relative_error_p95(a["h:" + setting], H, mask) == pytest.approx(r["error_p95"], rel=0.05)
        if case["noise"] == 0:
            clean[case["surface"]] = (V, case["mean_edge_length"])
    for case in manifest["cases"]:
        if case["noise"] == 0:
            continue
        V0, edge = clean[case["surface"]]
        V = case["load"]()["positions"]
        d = np.linalg.norm(V - V0, axis=1)
        # |N(0, sigma^2)| has RMS sigma: the displacement is sigma x the clean mean edge length.
        assert np.sqrt(np.mean(d**2)) == pytest.approx(case["noise"] * edge, rel=0.1), case["dir"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--sizes", "10x"], 'invalid size "10x"'),
        (["--surfaces", "cube"], 'unknown surface "cube"'),
        (["--only", "quadric-d9-rings2"], 'unknown setting id "quadric-d9-rings2"'),
        (["--noise=-0.1"], "invalid --noise -0.1"),
        (["--sizes", "50"], "bench size 50 is too small"),
    ],
)
def test_bad_arguments_fail_with_one_line_and_write_nothing(tmp_path, bench_exe, args, message):
    import subprocess

    out = tmp_path / "results"
    proc = subprocess.run([str(bench_exe), "--quick", "--out", str(out), *args], capture_output=True, text=True)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("curvbake-bench: error:") and message in lines[0], proc.stderr
    assert not out.exists()
