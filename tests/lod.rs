//! Asset families (LODs of one model) baked to shade alike: `--from` (the source's values at
//! the closest surface point), `--scale-from` (the scale a baked LOD0 recorded), `--same-scale`
//! (one scale for a batch) and one scale for all meshes of a file.

mod common;

use common::*;
use curvbake::lighting::bvh::{closest_on_triangle, NearestBvh};
use curvbake::mesh::TriMesh;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Positions and triangles of an OBJ file (`v` and `f` lines, polygons as fans).
fn read_obj(path: &Path) -> TriMesh {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut p, mut t) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(|x| x.parse().unwrap()).collect();
                p.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                let idx: Vec<u32> = it
                    .map(|f| f.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                    .collect();
                for k in 1..idx.len().saturating_sub(1) {
                    t.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    TriMesh::new(p, t)
}

/// A real mesh: fixtures first, then the shared scans.
fn real(name: &str) -> Option<TriMesh> {
    [
        root("fixtures/real-meshes"),
        PathBuf::from("/work/shared/real-meshes"),
    ]
    .iter()
    .map(|d| d.join(name))
    .find(|p| p.exists())
    .map(|p| read_obj(&p))
}

/// `mesh` decimated to ~1/`factor` of its triangles by meshoptimizer's simplifier (no error
/// bound), unreferenced vertices dropped.
fn decimate(mesh: &TriMesh, factor: usize) -> TriMesh {
    let bytes: Vec<u8> = mesh
        .positions
        .iter()
        .flat_map(|p| p.map(|c| c as f32))
        .flat_map(f32::to_le_bytes)
        .collect();
    let adapter = meshopt::VertexDataAdapter::new(&bytes, 12, 0).unwrap();
    let idx: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
    let target = (idx.len() / factor) / 3 * 3;
    let opts = meshopt::SimplifyOptions::None;
    let out = meshopt::simplify(&idx, &adapter, target, 1.0, opts, None);
    let mut remap = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    for &i in &out {
        if remap[i as usize] == u32::MAX {
            remap[i as usize] = positions.len() as u32;
            positions.push(mesh.positions[i as usize]);
        }
    }
    let triangles = out
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]].map(|i| remap[i as usize]))
        .collect();
    TriMesh::new(positions, triangles)
}

/// Writes `meshes` (one glTF mesh and node each) as a GLB at `path`.
fn write_glb(path: &Path, meshes: &[&TriMesh]) {
    let mut b = Builder::new();
    for (i, m) in meshes.iter().enumerate() {
        let prim = b.tri_primitive(&m.positions, &m.triangles);
        b.mesh(&format!("m{i}"), vec![prim]);
    }
    std::fs::write(path, b.glb()).unwrap();
}

/// `m` with positions rounded to f32 (what a GLB holds).
fn as_stored(m: &TriMesh) -> TriMesh {
    let p = m.positions.iter().map(|p| p.map(|c| c as f32 as f64));
    TriMesh::new(p.collect(), m.triangles.clone())
}

fn run(args: &[&str]) -> std::process::Output {
    curvbake(args, &[])
}

fn ok(args: &[&str]) {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

/// Mesh `m`'s record and `_CURVATURE` values in a baked GLB.
fn baked(path: &Path, m: usize) -> (Value, Vec<f64>) {
    let json = read_json_any(path);
    let prim = &json["meshes"][m]["primitives"][0];
    let acc = prim["attributes"]["_CURVATURE"].as_u64().unwrap() as usize;
    let v = read_f32_accessor(&json, &glb_bin(path).unwrap(), acc);
    (
        prim["extras"]["curvbake"].clone(),
        v.into_iter().map(f64::from).collect(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `values` of `source` at the closest source point of each vertex of `target`.
fn sampled(source: &TriMesh, values: &[f64], target: &TriMesh) -> Vec<f64> {
    let tree = NearestBvh::build(&source.positions, &source.triangles);
    target
        .positions
        .iter()
        .map(|&q| {
            let n = tree.nearest(q).unwrap();
            let t = source.triangles[n.triangle as usize];
            (0..3).map(|k| n.weights[k] * values[t[k] as usize]).sum()
        })
        .collect()
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt()
}

fn p95_abs(a: &[f64]) -> f64 {
    let mut v: Vec<f64> = a.iter().map(|x| x.abs()).collect();
    v.sort_by(f64::total_cmp);
    v[(v.len() - 1) * 95 / 100]
}

/// The 4x LOD's values against LOD0's at LOD0's vertices: (Pearson, p95 |H| ratio).
fn agreement(lod0: &TriMesh, h0: &[f64], lod: &TriMesh, h: &[f64]) -> (f64, f64) {
    let at = sampled(lod, h, lod0);
    (pearson(h0, &at), p95_abs(&at) / p95_abs(h0))
}

/// The LOD's vertices moved off LOD0's (LOD0's vertices would make the closest point a
/// vertex): a seeded jitter of `amount` x the mean edge of LOD0.
fn jittered(m: &TriMesh, amount: f64) -> TriMesh {
    let e = curvbake::mesh::shapes::mean_edge_length(m) * amount;
    let mut rng = curvbake::mesh::shapes::Rng::new(5);
    let p = m
        .positions
        .iter()
        .map(|p| p.map(|c| c + e * (2.0 * rng.uniform() - 1.0)));
    TriMesh::new(p.collect(), m.triangles.clone())
}

#[test]
fn from_samples_the_source_at_the_closest_point_to_f32_rounding() {
    let dir = temp_dir("lod-from");
    let lod0 = real("spot.obj").unwrap();
    let lod = jittered(&decimate(&lod0, 4), 0.3);
    let (p0, p1) = (dir.join("lod0.glb"), dir.join("lod1.glb"));
    write_glb(&p0, &[&lod0]);
    write_glb(&p1, &[&lod]);
    let (b0, b1, report) = (dir.join("b0.glb"), dir.join("b1.glb"), dir.join("r.json"));
    ok(&["bake", s(&p0), "-o", s(&b0), "--scale", "0.03d", "-q"]);
    ok(&[
        "bake",
        s(&p1),
        "-o",
        s(&b1),
        "--from",
        s(&b0),
        "--report",
        s(&report),
        "-q",
    ]);
    let (r0, h0) = baked(&b0, 0);
    let (r1, h1) = baked(&b1, 0);
    // Brute force over every source triangle (not the tree): the value at the closest point.
    let (src, dst) = (as_stored(&lod0), as_stored(&lod));
    let mut worst = 0.0f64;
    for (v, &q) in dst.positions.iter().enumerate() {
        let (mut best, mut at) = (f64::INFINITY, 0.0);
        let mut mag = 0.0;
        for t in &src.triangles {
            let (d2, w) = closest_on_triangle(q, t.map(|i| src.positions[i as usize]));
            if d2 < best {
                best = d2;
                at = (0..3).map(|k| w[k] * h0[t[k] as usize]).sum();
                mag = (0..3).map(|k| h0[t[k] as usize].abs()).fold(0.0, f64::max);
            }
        }
        // Within f32 rounding of the interpolated value (the output is f32).
        let err = (h1[v] - at).abs();
        assert!(
            err <= 2.0 * f32::EPSILON as f64 * mag + 1e-30,
            "vertex {v}: {} vs {at}",
            h1[v]
        );
        worst = worst.max(err / mag.max(1e-30));
    }
    assert!(
        worst > 0.0 || h1 == h0[..h1.len()],
        "the jitter puts closest points inside triangles"
    );
    // The record names the source and carries its settings; so do the report and inspect.
    assert_eq!(r1["from"]["file"], "b0.glb");
    assert_eq!(r1["from"]["values"], "recorded");
    assert_eq!(r1["from"]["mesh"], 0);
    assert!(r1["from"]["max_distance"].as_f64().unwrap() > 0.0);
    for key in ["method", "preset", "options", "scale", "normalization"] {
        assert_eq!(r1[key], r0[key], "{key}");
    }
    let rep: Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(rep["from"]["file"], "b0.glb");
    let o = run(&["inspect", s(&b1)]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("(from b0.glb mesh 0)"));
    // An unbaked source is baked now at the given settings: the same values as above.
    let b2 = dir.join("b2.glb");
    ok(&[
        "bake",
        s(&p1),
        "-o",
        s(&b2),
        "--from",
        s(&p0),
        "--scale",
        "0.03d",
        "-q",
    ]);
    let (r2, h2) = baked(&b2, 0);
    assert_eq!(r2["from"]["values"], "baked");
    assert_eq!(h2, h1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn family_flags_refuse_what_they_cannot_do_with_one_line() {
    let dir = temp_dir("lod-errors");
    let mesh = real("spot.obj").unwrap();
    let (plain, auto) = (dir.join("plain.glb"), dir.join("auto.glb"));
    write_glb(&plain, &[&mesh]);
    ok(&["bake", s(&plain), "-o", s(&auto), "-q"]);
    let out = dir.join("out.glb");
    let missing = dir.join("missing.glb");
    let cases: [(&[&str], &str); 5] = [
        (&["--scale-from", s(&plain)], "no bake record"),
        (&["--scale-from", s(&auto)], "hold no scale"),
        (&["--scale-from", s(&missing)], "missing.glb"),
        (&["--from", s(&auto), "--scale", "0.02d"], "baked already"),
        (&["--from", s(&missing)], "missing.glb"),
    ];
    for (flags, want) in cases {
        let mut args = vec!["bake", s(&plain), "-o", s(&out)];
        args.extend_from_slice(flags);
        let o = run(&args);
        let e = stderr(&o);
        assert!(!o.status.success(), "{flags:?} was accepted");
        assert!(
            e.contains(want) && e.trim().lines().count() == 1,
            "{flags:?}: {e}"
        );
        assert!(!out.exists(), "{flags:?} left an output");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The LOD bounds through the CLI: LOD0 baked at 3 coarse mean edges; the 4x LOD baked
/// with `--scale-from` LOD0, and both baked as a batch with `--same-scale`: Pearson >= 0.95
/// and p95 ratio 0.9-1.1 at LOD0's vertices, on spot and (where present) the horse scan.
#[test]
fn lods_at_a_shared_scale_agree_through_the_cli() {
    for name in ["spot.obj", "horse.obj"] {
        let Some(lod0) = real(name) else { continue };
        let dir = temp_dir(&format!("lod-scale-{name}"));
        let lod = decimate(&lod0, 4);
        let (p0, p1) = (dir.join("a-lod0.glb"), dir.join("b-lod1.glb"));
        write_glb(&p0, &[&lod0]);
        write_glb(&p1, &[&lod]);
        let x = 3.0 * curvbake::mesh::shapes::mean_edge_length(&lod) / lod0.bbox_diagonal();
        let scale = format!("{x}d");
        let (b0, b1) = (dir.join("b0.glb"), dir.join("b1.glb"));
        ok(&["bake", s(&p0), "-o", s(&b0), "--scale", &scale, "-q"]);
        ok(&["bake", s(&p1), "-o", s(&b1), "--scale-from", s(&b0), "-q"]);
        let (r0, h0) = baked(&b0, 0);
        let (r1, h1) = baked(&b1, 0);
        assert_eq!(r1["scale"]["length"], r0["scale"]["length"]);
        let (src, dst) = (as_stored(&lod0), as_stored(&lod));
        let (r, q) = agreement(&src, &h0, &dst, &h1);
        assert!(
            r >= 0.95 && (0.9..=1.1).contains(&q),
            "{name} --scale-from: Pearson {r:.3}, p95 ratio {q:.3}"
        );
        // The batch: both files at the scale of the first in path order (a-lod0, given last).
        let out = dir.join("out");
        ok(&[
            "bake",
            s(&p1),
            s(&p0),
            "--out-dir",
            s(&out),
            "--scale",
            &scale,
            "--same-scale",
            "-q",
            "--summary",
            s(&dir.join("sum.json")),
        ]);
        let (ra, ha) = baked(&out.join("a-lod0.glb"), 0);
        let (rb, hb) = baked(&out.join("b-lod1.glb"), 0);
        assert_eq!(ra["scale"]["length"], r0["scale"]["length"]);
        assert_eq!(rb["scale"]["length"], r0["scale"]["length"]);
        let (r, q) = agreement(&src, &ha, &dst, &hb);
        assert!(
            r >= 0.95 && (0.9..=1.1).contains(&q),
            "{name} --same-scale: Pearson {r:.3}, p95 ratio {q:.3}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn all_meshes_of_a_file_share_one_scale() {
    // Two meshes of different sizes: `--scale 0.05d` is 0.05 of the whole file's diagonal for
    // both, not of each mesh's own.
    let dir = temp_dir("lod-multi");
    let small = real("spot.obj").unwrap();
    let mut big = small.clone();
    big.positions.iter_mut().for_each(|p| {
        *p = [p[0] * 3.0 + 10.0, p[1] * 3.0, p[2] * 3.0];
    });
    let (input, out) = (dir.join("two.glb"), dir.join("out.glb"));
    write_glb(&input, &[&small, &big]);
    ok(&["bake", s(&input), "-o", s(&out), "--scale", "0.05d", "-q"]);
    let (ra, _) = baked(&out, 0);
    let (rb, _) = baked(&out, 1);
    let all: Vec<[f64; 3]> = as_stored(&small)
        .positions
        .into_iter()
        .chain(as_stored(&big).positions)
        .collect();
    let want = 0.05 * curvbake::mesh::bbox_diagonal(&all);
    for r in [&ra, &rb] {
        let l = r["scale"]["length"].as_f64().unwrap();
        assert!((l - want).abs() <= 1e-12 * want, "{l} vs {want}");
    }
    let fb = rb["scale"]["diagonal_fraction"].as_f64().unwrap();
    let fa = ra["scale"]["diagonal_fraction"].as_f64().unwrap();
    assert!(fa > fb && fb > 0.05, "each mesh's own fraction: {fa}, {fb}");
    let _ = std::fs::remove_dir_all(&dir);
}
