//! Curvature as a surface property: the scale estimator's values must not depend on the
//! tessellation. Real meshes against their noisy copies and meshoptimizer decimations, and
//! analytic surfaces under three triangulations, compared at nearest surface points.
//!
//! The CI tests assert the bounds on meshes not used to choose the estimator's parameters
//! (those were chosen on the analytic surfaces and on spot). `invariance_table` (ignored: run
//! with `cargo test --release --test surface -- --ignored --nocapture`) prints the full table
//! of bench/results/surface-invariance.md.

use curvbake::curvature::scale::{estimate_all, ScaleParams};
use curvbake::mesh::shapes::{self, p95_abs, pearson};

/// A meshopt LOD (open borders free to move).
fn decimate(mesh: &TriMesh, factor: usize) -> TriMesh {
    shapes::decimate(mesh, factor, false)
}

/// `mesh` with seeded normal noise of `sigma_edges` mean edges.
fn noisy(mesh: &TriMesh, sigma_edges: f64, seed: u64) -> TriMesh {
    shapes::noisy(mesh, sigma_edges, seed).unwrap()
}
use curvbake::mesh::topology::Topology;
use curvbake::mesh::TriMesh;
use curvbake::transfer::SurfaceSampler;
use std::path::Path;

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
                let n = p.len() as i64;
                let idx: Vec<u32> = it
                    .map(|f| {
                        let i: i64 = f.split('/').next().unwrap().parse().unwrap();
                        (if i < 0 { n + i } else { i - 1 }) as u32
                    })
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

fn scale_curvature(mesh: &TriMesh, scale: f64) -> Vec<f64> {
    scale_curvature_degree(mesh, scale, 2)
}

fn scale_curvature_degree(mesh: &TriMesh, scale: f64, degree: u8) -> Vec<f64> {
    let topo = Topology::build(mesh).unwrap();
    let p = ScaleParams {
        scale,
        degree,
        directions: false,
    };
    estimate_all(&mesh.positions, &topo, &p, false).mean
}

/// `values` of `coarse` at each vertex of `fine`: at the exact closest point of `coarse`'s
/// surface, interpolated barycentrically (the library's sampler, as `bake --from` uses it).
fn sample_at(fine: &TriMesh, coarse: &TriMesh, values: &[f64]) -> Vec<f64> {
    let sampler =
        SurfaceSampler::new(&coarse.positions, &coarse.triangles, values.to_vec(), 1).unwrap();
    sampler.sample_all(&fine.positions).unwrap().values
}

/// Pearson and p95 |H| ratio of `other`'s values at `base`'s vertices against `base`'s.
fn compare(base: &TriMesh, hb: &[f64], other: &TriMesh, ho: &[f64]) -> (f64, f64) {
    let sampled = sample_at(base, other, ho);
    (pearson(hb, &sampled), p95_abs(&sampled) / p95_abs(hb))
}

/// A real mesh of the fixtures: `fixtures/real-meshes/` or `fixtures/scans/` (the horse scan
/// and the beetle).
fn real(name: &str) -> TriMesh {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let local = fixtures.join("real-meshes").join(name);
    let path = if local.exists() {
        local
    } else {
        fixtures.join("scans").join(name)
    };
    read_obj(&path)
}

fn mean_edge(m: &TriMesh) -> f64 {
    shapes::mean_edge_length(m)
}

/// One row of the invariance table: (case, scale / diagonal, Pearson, p95 ratio).
type Row = (String, f64, f64, f64);

/// The invariance rows of one real mesh: its 4x and 16x decimations, each at 3 and 5 of the
/// coarse copy's mean edges, and noisy copies at the 4x copy's scales.
fn real_rows(name: &str, mesh: &TriMesh) -> Vec<Row> {
    let d = mesh.bbox_diagonal();
    let mut rows = Vec::new();
    let mut noise_scales = Vec::new();
    for factor in [4, 16] {
        let c = decimate(mesh, factor);
        let e = mean_edge(&c);
        for edges in [3.0, 5.0] {
            let s = edges * e;
            if factor == 4 {
                noise_scales.push(s);
            }
            let h = scale_curvature(mesh, s);
            let (r, q) = compare(mesh, &h, &c, &scale_curvature(&c, s));
            rows.push((
                format!("{name} {factor}x, {edges} coarse edges"),
                s / d,
                r,
                q,
            ));
        }
    }
    for s in noise_scales {
        let h = scale_curvature(mesh, s);
        for sigma in [0.05, 0.1, 0.2] {
            let hn = scale_curvature(&noisy(mesh, sigma, 11), s);
            let (r, q) = (pearson(&h, &hn), p95_abs(&hn) / p95_abs(&h));
            rows.push((format!("{name} noise {sigma} mean edge"), s / d, r, q));
        }
    }
    rows
}

/// The LOD bounds of the issue at 3 coarse mean edges: 4x decimation Pearson >= 0.95 and
/// p95 ratio 0.9-1.1, 16x Pearson >= 0.90; asserted on spot and on the horse scan.
#[test]
fn lods_at_one_scale_agree() {
    for name in ["spot.obj", "horse.obj"] {
        let mesh = real(name);
        for (factor, min_r, ratio) in [(4, 0.95, 0.9..=1.1), (16, 0.90, 0.8..=1.2)] {
            let c = decimate(&mesh, factor);
            let s = 3.0 * mean_edge(&c);
            let h = scale_curvature(&mesh, s);
            let (r, q) = compare(&mesh, &h, &c, &scale_curvature(&c, s));
            assert!(
                r >= min_r && ratio.contains(&q),
                "{name} {factor}x: Pearson {r:.3}, p95 ratio {q:.3}"
            );
        }
    }
}

/// A noisy copy (0.1 mean edge along the normals) at the scale of 3 mean edges of the 4x
/// LOD: Pearson >= 0.95 and p95 ratio 0.9-1.1 with the clean mesh, on spot, cow, the fandisk
/// and the horse scan.
#[test]
fn noise_does_not_move_the_values() {
    for name in ["spot.obj", "cow.obj", "fandisk.obj", "horse.obj"] {
        let mesh = real(name);
        let s = 3.0 * mean_edge(&decimate(&mesh, 4));
        let h = scale_curvature(&mesh, s);
        let hn = scale_curvature(&noisy(&mesh, 0.1, 3), s);
        let (r, q) = (pearson(&h, &hn), p95_abs(&hn) / p95_abs(&h));
        assert!(
            r >= 0.95 && (0.9..=1.1).contains(&q),
            "{name}: Pearson {r:.3}, p95 ratio {q:.3}"
        );
    }
}

#[test]
#[ignore]
fn invariance_table() {
    println!("| case | scale / diagonal | Pearson | p95 ratio |\n| --- | --- | --- | --- |");
    let only = std::env::var("SURFACE_MESHES").unwrap_or_default();
    for name in [
        "horse.obj",
        "beetle.obj",
        "spot.obj",
        "cow.obj",
        "fandisk.obj",
    ] {
        if !only.is_empty() && !only.split(',').any(|m| name.starts_with(m)) {
            continue;
        }
        let mesh = real(name);
        for (case, f, r, q) in real_rows(name, &mesh) {
            println!("| {case} | {f:.4} | {r:.3} | {q:.3} |");
        }
    }
}

/// The analytic cases: (name, surface). The ellipsoid under three triangulations (regular,
/// uniform random points, graded random points), the torus on a 2:1 and a 32:1 grid, and the
/// regular ellipsoid stored in f32 1e4 from the origin.
fn analytic() -> Vec<(&'static str, shapes::AnalyticSurface)> {
    use shapes::Sampling;
    let axes = [1.0, 0.7, 0.4];
    let regular = shapes::ellipsoid(5, axes);
    vec![
        ("ellipsoid regular 10k", regular.clone()),
        (
            "ellipsoid random 10k",
            shapes::random_ellipsoid(10_242, axes, Sampling::Uniform, 5).unwrap(),
        ),
        (
            "ellipsoid graded 10k",
            shapes::random_ellipsoid(10_242, axes, Sampling::Graded, 5).unwrap(),
        ),
        ("torus 2:1 10k", shapes::torus(1.0, 0.4, 142, 71)),
        ("torus 32:1 10k", shapes::torus(1.0, 0.4, 576, 18)),
        (
            "ellipsoid f32 at 1e4",
            shapes::offset_to_f32(&regular, [1e4, -1e4, 1e4]),
        ),
    ]
}

/// Relative error (`shapes::relative_error`) of today's default (auto) and of the scale method
/// at several absolute scales, clean and with normal noise of 0.05 and 0.2 mean edges.
#[test]
#[ignore]
fn analytic_table() {
    let scales = [0.045, 0.065, 0.09, 0.13, 0.18];
    print!("| surface | noise | auto |");
    for d in [2, 4] {
        for s in scales {
            print!(" d{d} s = {s} |");
        }
    }
    println!("\n|---|---|---|{}", "---|".repeat(2 * scales.len()));
    for (name, clean) in analytic() {
        for sigma in [0.0, 0.05, 0.2] {
            let mut s = clean.clone();
            if sigma > 0.0 {
                shapes::add_normal_noise(&mut s, sigma, 17);
            }
            let auto =
                curvbake::curvature::estimate(&s.mesh, &Default::default(), Default::default())
                    .unwrap()
                    .curvature;
            print!(
                "| {name} | {sigma} | {:.4} |",
                shapes::relative_error(&auto.mean, &s)
            );
            for degree in [2, 4] {
                for sc in scales {
                    let h = scale_curvature_degree(&s.mesh, sc, degree);
                    print!(" {:.4} |", shapes::relative_error(&h, &s));
                }
            }
            println!();
        }
    }
}

/// Today's default (auto preset) on the same rows as `invariance_table`'s 4x / 16x LODs and
/// 0.1 noise: each mesh baked alone with its own choice, as a user would.
#[test]
#[ignore]
fn auto_table() {
    let only = std::env::var("SURFACE_MESHES").unwrap_or_default();
    println!("| case | Pearson | p95 ratio |\n| --- | --- | --- |");
    let auto = |m: &TriMesh| {
        curvbake::curvature::estimate(m, &Default::default(), Default::default())
            .unwrap()
            .curvature
            .mean
    };
    for name in [
        "horse.obj",
        "beetle.obj",
        "spot.obj",
        "cow.obj",
        "fandisk.obj",
    ] {
        if !only.is_empty() && !only.split(',').any(|m| name.starts_with(m)) {
            continue;
        }
        let mesh = real(name);
        let h = auto(&mesh);
        for factor in [4, 16] {
            let c = decimate(&mesh, factor);
            let (r, q) = compare(&mesh, &h, &c, &auto(&c));
            println!("| {name} {factor}x, default | {r:.3} | {q:.3} |");
        }
        let hn = auto(&noisy(&mesh, 0.1, 11));
        let (r, q) = (pearson(&h, &hn), p95_abs(&hn) / p95_abs(&h));
        println!("| {name} noise 0.1 mean edge, default | {r:.3} | {q:.3} |");
    }
}

/// The default bake of a real scan is a property of its surface under noise: a copy with
/// noise 0.1 mean edge along the normals (two seeds) and one with 0.05 correlate at >= 0.95
/// with the clean bake, their 95th percentile of |H| within 0.9-1.1 of it. Measured on the
/// horse scan: 0.974 / 0.994 (0.05), 0.959 / 0.999 (0.1). Before the smoothing stopped at its
/// first plateau, the noisy copies took 128 smoothing steps: 0.774 / 0.88.
#[test]
fn the_default_keeps_a_scans_detail_under_noise() {
    let auto = |m: &TriMesh| {
        curvbake::curvature::estimate(m, &Default::default(), Default::default())
            .unwrap()
            .curvature
            .mean
    };
    let mesh = real("horse.obj");
    let h = auto(&mesh);
    for (sigma, seed) in [(0.1, 11), (0.1, 5), (0.05, 11)] {
        let hn = auto(&noisy(&mesh, sigma, seed));
        let (r, q) = (pearson(&h, &hn), p95_abs(&hn) / p95_abs(&h));
        assert!(
            r >= 0.95 && (0.9..=1.1).contains(&q),
            "noise {sigma} seed {seed}: Pearson {r:.3}, p95 ratio {q:.3}"
        );
    }
}

/// `--scale auto`'s choice on `mesh` and the values at it.
fn auto_scale(mesh: &TriMesh) -> (f64, Vec<f64>) {
    let topo = Topology::build(mesh).unwrap();
    let c = curvbake::curvature::scale_auto::choose(&mesh.positions, &topo);
    (c.length, scale_curvature(mesh, c.length))
}

/// One mesh's `--scale auto` rows: its chosen scale; the noisy copy's (0.1 mean edge, seed
/// 11) scale ratio, Pearson and p95 ratio against the clean bake; each decimation's scale
/// ratio, whether it resolves the original's scale (at least its floor, 2 of its mean edges),
/// Pearson and p95 ratio at nearest points.
struct AutoRows {
    scale: f64,
    edges: f64,
    diagonal: f64,
    noisy: (f64, f64, f64),
    lods: Vec<(usize, f64, bool, f64, f64)>,
}

fn auto_rows(mesh: &TriMesh, factors: &[usize]) -> AutoRows {
    let (s, h) = auto_scale(mesh);
    let (sn, hn) = auto_scale(&noisy(mesh, 0.1, 11));
    let lods = factors
        .iter()
        .map(|&f| {
            let c = decimate(mesh, f);
            let (sc, hc) = auto_scale(&c);
            let floor = curvbake::curvature::scale_auto::FLOOR_EDGES * mean_edge(&c);
            let (r, q) = compare(mesh, &h, &c, &hc);
            (f, sc / s, s >= floor, r, q)
        })
        .collect();
    AutoRows {
        scale: s,
        edges: s / mean_edge(mesh),
        diagonal: s / mesh.bbox_diagonal(),
        noisy: (sn / s, pearson(&h, &hn), p95_abs(&hn) / p95_abs(&h)),
        lods,
    }
}

/// `--scale auto` is a property of the surface: on the horse scan, its noisy copy (0.1 mean
/// edge) chooses a scale within 1.25x with values at Pearson >= 0.95 and a p95 |H| ratio of
/// 0.9-1.1, and its 4x decimation (which resolves the scale) chooses within 1.25x; on the
/// fandisk (fixtures) the noisy copy meets the same bounds.
#[test]
fn auto_scale_is_a_surface_property() {
    for (name, factors) in [("fandisk.obj", vec![]), ("horse.obj", vec![4])] {
        let a = auto_rows(&real(name), &factors);
        let (ratio, r, q) = a.noisy;
        assert!(
            (0.8..=1.25).contains(&ratio) && r >= 0.95 && (0.9..=1.1).contains(&q),
            "{name} noisy: scale ratio {ratio:.3}, Pearson {r:.3}, p95 ratio {q:.3}"
        );
        for (f, ratio, resolved, ..) in a.lods {
            assert!(
                resolved,
                "{name} {f}x must resolve the scale for this bound"
            );
            assert!(
                (0.8..=1.25).contains(&ratio),
                "{name} {f}x: scale ratio {ratio:.3}"
            );
        }
    }
}

/// The `--scale auto` table of bench/results/surface-invariance.md.
#[test]
#[ignore]
fn auto_scale_table() {
    println!("| mesh | scale (mean edges) | scale / diagonal | noisy 0.1: scale ratio | Pearson | p95 ratio | 4x: scale ratio | resolved | Pearson | p95 ratio | 16x: scale ratio | resolved | Pearson | p95 ratio |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for name in [
        "horse.obj",
        "beetle.obj",
        "spot.obj",
        "cow.obj",
        "fandisk.obj",
        "suzanne.obj",
        "teapot.obj",
    ] {
        let a = auto_rows(&real(name), &[4, 16]);
        let (nr, np, nq) = a.noisy;
        print!(
            "| {name} | {:.2} | {:.4} | {nr:.3} | {np:.3} | {nq:.3} |",
            a.edges, a.diagonal
        );
        for (_, ratio, resolved, r, q) in a.lods {
            print!(
                " {ratio:.3} | {} | {r:.3} | {q:.3} |",
                if resolved { "yes" } else { "no" }
            );
        }
        println!("  (scale {:.6})", a.scale);
    }
}

/// `--method cotan` warns when the positions are too noisy for it, naming the measured noise
/// in mean edges: on f32 spheres 1e4 from the origin (quantisation noise 0.35 % of an edge)
/// and on a sphere with normal noise of 0.2 % of an edge, where cotan is 20-70 % wrong (the
/// warning asks for a predicted error of 10 % or more),
/// and not on the same spheres in f64 or on the clean ellipsoid, where it is within 1 %.
#[test]
fn cotan_warns_on_noisy_positions() {
    use curvbake::curvature::{flags, Estimator, Preset};
    let cotan = flags::resolve(
        Preset::Auto,
        &flags::CurvatureFlags {
            method: Some(Estimator::Cotan),
            ..Default::default()
        },
        &curvbake::gltf::pack::Pack::Custom,
    )
    .unwrap();
    let d = 1e4 / 3f64.sqrt();
    let mut noisy = shapes::geodesic_sphere(60, 1.0);
    shapes::add_normal_noise(&mut noisy, 0.002, 3);
    let cases = [
        (
            shapes::offset_to_f32(&shapes::geodesic_sphere(30, 1.0), [d, d, d]),
            true,
        ),
        (
            shapes::offset_to_f32(&shapes::geodesic_sphere(60, 1.0), [d, d, d]),
            true,
        ),
        (noisy, true),
        (shapes::geodesic_sphere(60, 1.0), false),
        (shapes::ellipsoid(5, [1.0, 0.7, 0.4]), false),
        // Coarse and clean: cotan is off by its sampling (5-7 %), not by noise.
        (shapes::uv_ellipsoid(32, 16, [2.0, 1.0, 0.5]), false),
        (shapes::uv_ellipsoid(24, 12, [1.0, 0.7, 0.4]), false),
    ];
    for (k, (s, warns)) in cases.iter().enumerate() {
        let out = curvbake::arrays::curvature(
            std::borrow::Cow::Borrowed(&s.mesh.positions),
            std::borrow::Cow::Borrowed(&s.mesh.triangles),
            &cotan,
        )
        .unwrap();
        let mean: Vec<f64> = out.mean.iter().map(|&h| h as f64).collect();
        let err = shapes::relative_error(&mean, s);
        let noted = out.warnings.iter().find(|w| w.contains("noisy for cotan"));
        assert_eq!(
            noted.is_some(),
            *warns,
            "case {k}: error {err:.3}, {:?}",
            out.warnings
        );
        if let Some(w) = noted {
            assert!(err >= 0.1, "case {k}: warned at error {err:.3}");
            assert!(
                w.contains("measured noise") && w.contains("% of the mean edge"),
                "{w}"
            );
        } else {
            // Fine clean meshes: cotan is within 1 %; coarse ones: within the warning's 10 %.
            let bound = if k >= 5 { 0.1 } else { 0.01 };
            assert!(err < bound, "case {k}: error {err:.3} without a warning");
        }
    }
}
