//! Numerical-stability suite: hard inputs, each asserting every value is finite AND the
//! expected value or fallback kind.

use curvbake::curvature::{Curvature, Estimator, Fallback, Inputs, Options, Preset};
use curvbake::mesh::shapes::{icosphere, relative_error, saddle, uv_sphere, AnalyticSurface};
use curvbake::mesh::topology::Topology;
use curvbake::mesh::weld::weld_by_position;
use curvbake::mesh::TriMesh;

/// The curvature of the one entry point, without precomputed inputs.
fn curvature_of(mesh: &TriMesh, opts: &Options) -> curvbake::Result<Curvature> {
    Ok(curvbake::curvature::estimate(mesh, opts, Inputs::default())?.curvature)
}

fn all_options() -> Vec<Options> {
    vec![
        Preset::Auto.options(),
        Preset::Fast.options(),
        Preset::Balanced.options(),
        Preset::Accurate.options(),
        Options::cotan(),
    ]
}

fn run(mesh: &TriMesh, opts: &Options) -> Curvature {
    let c = curvature_of(mesh, opts).expect("estimate succeeds");
    assert_eq!(c.mean.len(), mesh.positions.len());
    assert_eq!(c.quality.len(), mesh.positions.len());
    assert!(c.mean.iter().all(|h| h.is_finite()), "finite values");
    assert!(c.quality.iter().all(|q| q.condition.is_finite()));
    c
}

/// Hemisphere (z >= 0) of an icosphere, reindexed: an open patch with a boundary circle.
fn hemisphere(subdivisions: u32) -> (TriMesh, Vec<bool>) {
    let s = icosphere(subdivisions, 1.0);
    let keep: Vec<[u32; 3]> = s
        .mesh
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&i| s.mesh.positions[i as usize][2] >= -1e-12))
        .copied()
        .collect();
    let mut used = vec![u32::MAX; s.mesh.positions.len()];
    let mut pos = Vec::new();
    let tris = keep
        .iter()
        .map(|t| {
            t.map(|i| {
                if used[i as usize] == u32::MAX {
                    used[i as usize] = pos.len() as u32;
                    pos.push(s.mesh.positions[i as usize]);
                }
                used[i as usize]
            })
        })
        .collect();
    let m = TriMesh::new(pos, tris);
    let topo = Topology::build(&m).unwrap();
    let boundary = (0..m.positions.len())
        .map(|v| topo.is_boundary(v))
        .collect();
    (m, boundary)
}

#[test]
fn zero_area_and_repeated_index_triangles_are_filtered_and_counted() {
    let s = icosphere(3, 1.0);
    let mut m = s.mesh.clone();
    m.triangles.push([0, 0, 1]); // repeated index
    m.triangles.push([2, 3, 3]);
    let (a, b) = (m.positions[4], m.positions[5]);
    m.positions.push([
        (a[0] + b[0]) / 2.0,
        (a[1] + b[1]) / 2.0,
        (a[2] + b[2]) / 2.0,
    ]);
    let mid = (m.positions.len() - 1) as u32;
    m.triangles.push([4, 5, mid]); // zero area (collinear), mid otherwise unreferenced
    let topo = Topology::build(&m).unwrap();
    assert_eq!(topo.degenerate_triangles, 3);
    assert!(topo.is_isolated(mid as usize));
    for opts in all_options() {
        let clean = run(&s.mesh, &opts);
        let c = run(&m, &opts);
        // Degenerate triangles do not touch topology, so sphere values are bit-identical.
        assert_eq!(&c.mean[..clean.mean.len()], &clean.mean[..]);
        assert_eq!(c.mean[mid as usize], 0.0);
        assert_eq!(c.quality[mid as usize].fallback, Fallback::Isolated);
    }
}

#[test]
fn duplicate_coincident_vertices_weld_back_to_the_clean_result() {
    // Split every triangle into its own three vertices (as a loader with flat normals does).
    let s = icosphere(3, 1.0);
    let mut pos = Vec::new();
    let mut tris = Vec::new();
    for t in &s.mesh.triangles {
        let base = pos.len() as u32;
        for &i in t {
            pos.push(s.mesh.positions[i as usize]);
        }
        tris.push([base, base + 1, base + 2]);
    }
    let split = TriMesh::new(pos, tris);
    let w = weld_by_position(&split.positions, &split.triangles, 0.0).unwrap();
    assert_eq!(w.mesh.positions.len(), s.mesh.positions.len());
    for opts in all_options() {
        // Unwelded: every vertex is a corner of a lone triangle (finite, flat, 0).
        let raw = run(&split, &opts);
        assert!(raw.mean.iter().all(|&h| h.abs() < 1e-9));
        assert!(raw.quality.iter().all(|q| q.fallback != Fallback::None));
        // Welded: scattered back through remap, each split vertex gets the sphere's value.
        let c = run(&w.mesh, &opts);
        let back: Vec<f64> = w.remap.iter().map(|&r| c.mean[r as usize]).collect();
        let truth = AnalyticSurface {
            mesh: split.clone(),
            normals: vec![[0.0; 3]; back.len()],
            mean: vec![1.0; back.len()],
            interior: vec![true; back.len()],
        };
        assert!(relative_error(&back, &truth) < 0.1, "{:?}", opts.method);
    }
}

#[test]
fn unreferenced_vertices_get_zero_and_isolated() {
    let s = icosphere(2, 1.0);
    let mut m = s.mesh.clone();
    m.positions.push([5.0, 5.0, 5.0]);
    m.positions.push([1.0, 0.0, 0.0]); // coincides with nothing in use, still unreferenced
    for opts in all_options() {
        let c = run(&m, &opts);
        let n = m.positions.len();
        for v in [n - 2, n - 1] {
            assert_eq!(c.mean[v], 0.0);
            assert_eq!(c.quality[v].fallback, Fallback::Isolated);
        }
        assert!(c.mean[..n - 2].iter().all(|&h| h > 0.5));
    }
}

#[test]
fn lone_triangle_and_tiny_components_use_the_documented_fallbacks() {
    let tri = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2]],
    );
    for opts in all_options() {
        let c = run(&tri, &opts);
        assert!(c.mean.iter().all(|&h| h == 0.0), "a triangle is flat");
        assert!(c
            .quality
            .iter()
            .all(|q| q.fallback == Fallback::TooFewPoints || q.fallback == Fallback::Boundary));
    }
    // Regular tetrahedron inscribed in the unit sphere: 3 neighbours per vertex, fewer than
    // any fit needs; the isotropic fallback keeps the convex sign.
    let k = 1.0 / 3f64.sqrt();
    let tet = TriMesh::new(
        vec![[k, k, k], [k, -k, -k], [-k, k, -k], [-k, -k, k]],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    );
    for opts in all_options() {
        let c = run(&tet, &opts);
        for v in 0..4 {
            assert!(c.mean[v] > 0.0, "{:?} {v}: {}", opts.method, c.mean[v]);
            if opts.method.estimator() == Estimator::Quadric {
                assert_eq!(c.quality[v].fallback, Fallback::TooFewPoints);
            }
        }
        // All four vertices are equivalent: same value.
        assert!((c.mean[0] - c.mean[3]).abs() <= 1e-12 * c.mean[0]);
    }
}

#[test]
fn collinear_needle_fan_falls_back_instead_of_blowing_up() {
    // Centre vertex whose neighbours lie (to 1e-13) on one line through it: the height fit
    // is rank-deficient in v.
    let mut p = vec![[0.0, 0.0, 0.0]];
    for i in 1..=6 {
        let x = i as f64 * 0.25;
        p.push([x, 1e-13 * i as f64, 0.3 * x * x]);
        p.push([-x, -1e-13 * i as f64, 0.3 * x * x]);
    }
    let mut t = Vec::new();
    for i in 0..5u32 {
        let (a, b) = (1 + 2 * i, 3 + 2 * i);
        t.push([0, a, b]);
        t.push([0, b + 1, a + 1]);
    }
    let m = TriMesh::new(p, t);
    for opts in all_options() {
        let c = run(&m, &opts);
        if opts.method.estimator() == Estimator::Quadric {
            assert_ne!(c.quality[0].fallback, Fallback::None, "{:?}", c.quality[0]);
        }
        assert!(c.mean[0].abs() < 10.0, "bounded: {}", c.mean[0]);
    }
}

#[test]
fn open_hemisphere_boundary_stays_near_one() {
    let (m, boundary) = hemisphere(4);
    assert!(boundary.iter().filter(|&&b| b).count() > 30);
    for opts in all_options() {
        let c = run(&m, &opts);
        for v in (0..m.positions.len()).filter(|&v| boundary[v]) {
            // Not 15: cotan takes the quadric fallback on the boundary, recorded as such.
            assert!(
                (c.mean[v] - 1.0).abs() < 0.15,
                "{:?} v{v}: {}",
                opts.method,
                c.mean[v]
            );
            if opts.method.estimator() == Estimator::Cotan {
                assert_eq!(c.quality[v].fallback, Fallback::Boundary);
            }
        }
    }
}

#[test]
fn non_manifold_fin_edge_is_flagged_and_finite() {
    let s = icosphere(3, 1.0);
    let mut m = s.mesh.clone();
    let [a, b, _] = m.triangles[0];
    let (pa, pb) = (m.positions[a as usize], m.positions[b as usize]);
    m.positions.push([
        (pa[0] + pb[0]) * 0.8,
        (pa[1] + pb[1]) * 0.8,
        (pa[2] + pb[2]) * 0.8,
    ]);
    let fin = (m.positions.len() - 1) as u32;
    m.triangles.push([a, b, fin]); // third face on edge (a, b)
    let topo = Topology::build(&m).unwrap();
    assert!(topo.is_non_manifold(a as usize) && topo.is_non_manifold(b as usize));
    for opts in all_options() {
        let c = run(&m, &opts);
        if opts.method.estimator() == Estimator::Cotan {
            assert_eq!(c.quality[a as usize].fallback, Fallback::Boundary);
        }
        // Vertices away from the fin are untouched by it: still ~1.
        let far = m
            .positions
            .iter()
            .position(|p| p[0] * pa[0] + p[1] * pa[1] + p[2] * pa[2] < -0.5)
            .unwrap();
        assert!((c.mean[far] - 1.0).abs() < 0.1);
    }
}

#[test]
fn inconsistent_winding_keeps_the_majority_orientation() {
    let s = icosphere(4, 1.0);
    let mut m = s.mesh.clone();
    for t in m.triangles.iter_mut().step_by(37) {
        t.swap(1, 2);
    }
    for opts in all_options() {
        let clean = relative_error(&run(&s.mesh, &opts).mean, &s);
        let c = run(&m, &opts);
        let e = relative_error(&c.mean, &s);
        assert!(
            c.mean.iter().all(|&h| h > 0.0),
            "{:?}: sign kept",
            opts.method
        );
        assert!(
            e <= clean * 1.5 + 1e-3,
            "{:?}: {e} vs clean {clean}",
            opts.method
        );
    }
}

#[test]
fn exact_planes_give_zero_never_nan() {
    let mut s = saddle(1.0, 16);
    s.mesh.positions.iter_mut().for_each(|p| p[2] = 0.0);
    let mut tilted = s.mesh.clone();
    tilted
        .positions
        .iter_mut()
        .for_each(|p| *p = [p[0], p[1] * 0.6, p[1] * 0.8 + 0.3 * p[0] + 7.0]);
    for m in [&s.mesh, &tilted] {
        for opts in all_options() {
            let c = run(m, &opts);
            assert!(c.mean.iter().all(|h| h.abs() < 1e-9), "{:?}", opts.method);
        }
    }
}

#[test]
fn cone_apex_is_finite_and_convex() {
    // Cone of half-angle 45 degrees, apex at the origin pointing +z: 64 segments, 16 rings.
    let n = 64;
    let mut p = vec![[0.0, 0.0, 0.0]];
    for ring in 1..=16 {
        let r = ring as f64 * 0.05;
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            p.push([r * a.cos(), r * a.sin(), -r]);
        }
    }
    let id = |ring: u32, i: u32| 1 + (ring - 1) * n + (i % n);
    let mut t = Vec::new();
    for i in 0..n {
        t.push([0, id(1, i), id(1, i + 1)]);
        for ring in 1..16 {
            t.push([id(ring, i), id(ring + 1, i), id(ring + 1, i + 1)]);
            t.push([id(ring, i), id(ring + 1, i + 1), id(ring, i + 1)]);
        }
    }
    let m = TriMesh::new(p, t);
    for opts in all_options() {
        let c = run(&m, &opts);
        assert!(c.mean[0] > 0.0, "{:?}: apex {}", opts.method, c.mean[0]);
        // Away from the apex (ring 12, r = 0.6: farther than any neighbourhood reaches) the
        // cone has H = 1 / (2 sqrt(2) r).
        let v = id(12, 5) as usize;
        let want = 1.0 / (2.0 * 2f64.sqrt() * 0.6);
        assert!(
            (c.mean[v] - want).abs() < 0.1 * want,
            "{:?}: {} vs {want}",
            opts.method,
            c.mean[v]
        );
    }
}

#[test]
fn valence_256_pole_is_accurate() {
    let s = uv_sphere(256, 128, 1.0);
    let topo = Topology::build(&s.mesh).unwrap();
    assert_eq!(topo.neighbors(0).len(), 256);
    for opts in all_options() {
        let c = run(&s.mesh, &opts);
        let south = s.mesh.positions.len() - 1;
        for v in [0, south] {
            assert!(
                (c.mean[v] - 1.0).abs() < 0.05,
                "{:?}: pole {}",
                opts.method,
                c.mean[v]
            );
        }
    }
}

#[test]
fn extreme_scales_scale_exactly() {
    let unit = icosphere(3, 1.0);
    for opts in all_options() {
        let base = run(&unit.mesh, &opts);
        for scale in [1e-6, 1e6] {
            let s = icosphere(3, scale);
            let c = run(&s.mesh, &opts);
            for (h, h1) in c.mean.iter().zip(&base.mean) {
                // Centred, extent-scaled fits: H scales as 1 / s up to rounding.
                assert!(
                    (h * scale - h1).abs() <= 1e-9 * h1.abs(),
                    "{scale}: {h} vs {h1}"
                );
            }
        }
    }
}

#[test]
fn far_offset_f32_positions_stay_accurate() {
    // (a) Rounded to f32 near the origin, then offset by 1e6 in f64: the centred local frame
    // must keep the same accuracy as without the offset.
    let s = icosphere(4, 1.0);
    let mut rounded = s.clone();
    rounded
        .mesh
        .positions
        .iter_mut()
        .for_each(|p| *p = p.map(|x| x as f32 as f64));
    let mut far = rounded.clone();
    far.mesh
        .positions
        .iter_mut()
        .for_each(|p| *p = p.map(|x| x + 1e6));
    for opts in all_options() {
        let e0 = relative_error(&run(&rounded.mesh, &opts).mean, &s);
        let e1 = relative_error(&run(&far.mesh, &opts).mean, &s);
        assert!((e1 - e0).abs() < 1e-4, "{:?}: {e1} vs {e0}", opts.method);
    }
    // (b) Offset by 1e6 first, then stored as f32 (spacing 0.0625): a sphere of radius 1000
    // still measures H = 0.001 to a few percent.
    let big = icosphere(4, 1000.0);
    let mut stored = big.clone();
    stored
        .mesh
        .positions
        .iter_mut()
        .for_each(|p| *p = p.map(|x| (x + 1e6) as f32 as f64));
    for opts in all_options() {
        let e = relative_error(&run(&stored.mesh, &opts).mean, &big);
        assert!(e < 0.1, "{:?}: {e}", opts.method);
    }
}

#[test]
fn invalid_input_is_an_error_naming_the_problem() {
    let m = TriMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 3]],
    );
    let e = curvature_of(&m, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("triangle 0") && e.contains("out of range"),
        "{e}"
    );
    let m = TriMesh::new(vec![[0.0, f64::INFINITY, 0.0]], vec![]);
    let e = curvature_of(&m, &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("vertex 0") && e.contains("non-finite"), "{e}");
    // Empty mesh: nothing to do, not an error.
    let c = curvature_of(&TriMesh::default(), &Options::default()).unwrap();
    assert!(c.mean.is_empty());
}
