//! Invariants of the estimators as property tests over seeded random transforms, plus
//! bit-identical results for any rayon thread count.
//!
//! Tolerances: a rigid motion or uniform scale changes positions by rounding only, and the
//! fits run in centred, extent-scaled local frames, so values agree to ~1e-12 relative; we
//! allow 1e-9 relative (plus 1e-9 absolute for near-zero saddle values). A vertex reorder
//! changes only summation order: same tolerance.

use curvbake::curvature::{Curvature, Degree, Inputs, Options, Preset};
use curvbake::mesh::shapes::{add_normal_noise, ellipsoid, saddle, torus, Rng};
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
        Options {
            method: Preset::Fast
                .options()
                .method
                .with_fixed(None, Some(Degree::Three), None),
            principal: true,
            ..Preset::Fast.options()
        },
    ]
}

fn meshes() -> Vec<TriMesh> {
    vec![
        ellipsoid(3, [1.0, 0.7, 0.4]).mesh,
        torus(1.0, 0.4, 48, 24).mesh,
        saddle(1.0, 20).mesh,
    ]
}

/// Uniformly random rotation from a random unit quaternion.
fn random_rotation(rng: &mut Rng) -> [[f64; 3]; 3] {
    let mut q = [rng.normal(), rng.normal(), rng.normal(), rng.normal()];
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    q.iter_mut().for_each(|x| *x /= n);
    let [w, x, y, z] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

fn transform(m: &TriMesh, rot: [[f64; 3]; 3], scale: f64, shift: [f64; 3]) -> TriMesh {
    let positions = m
        .positions
        .iter()
        .map(|p| {
            let r = |i: usize| rot[i][0] * p[0] + rot[i][1] * p[1] + rot[i][2] * p[2];
            [
                scale * r(0) + shift[0],
                scale * r(1) + shift[1],
                scale * r(2) + shift[2],
            ]
        })
        .collect();
    TriMesh::new(positions, m.triangles.clone())
}

fn assert_close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-9 * y.abs() + 1e-9,
            "{what}: vertex {i}: {x} vs {y}"
        );
    }
}

#[test]
fn rigid_motions_leave_curvature_unchanged() {
    let mut rng = Rng::new(1);
    for m in meshes() {
        for opts in all_options() {
            let base = curvature_of(&m, &opts).unwrap();
            for trial in 0..3 {
                let rot = random_rotation(&mut rng);
                let shift = [
                    100.0 * rng.normal(),
                    100.0 * rng.normal(),
                    100.0 * rng.normal(),
                ];
                let c = curvature_of(&transform(&m, rot, 1.0, shift), &opts).unwrap();
                assert_close(
                    &c.mean,
                    &base.mean,
                    &format!("{:?} trial {trial}", opts.method),
                );
                if opts.principal {
                    assert_close(&c.k1, &base.k1, "k1");
                    assert_close(&c.k2, &base.k2, "k2");
                }
            }
        }
    }
}

#[test]
fn uniform_scale_divides_curvature() {
    let mut rng = Rng::new(2);
    for m in meshes() {
        for opts in all_options() {
            let base = curvature_of(&m, &opts).unwrap();
            for _ in 0..3 {
                let s = 10f64.powf(6.0 * rng.uniform() - 3.0); // 1e-3 .. 1e3
                let c = curvature_of(
                    &transform(&m, random_rotation(&mut rng), s, [0.0; 3]),
                    &opts,
                )
                .unwrap();
                let scaled: Vec<f64> = c.mean.iter().map(|h| h * s).collect();
                assert_close(&scaled, &base.mean, &format!("scale {s}"));
            }
        }
    }
}

#[test]
fn vertex_reorder_permutes_values() {
    let mut rng = Rng::new(3);
    for m in meshes() {
        let n = m.positions.len();
        // Fisher-Yates permutation: new index perm[old].
        let mut perm: Vec<u32> = (0..n as u32).collect();
        for i in (1..n).rev() {
            perm.swap(i, rng.below(i + 1));
        }
        let mut positions = vec![[0.0; 3]; n];
        for (old, &new) in perm.iter().enumerate() {
            positions[new as usize] = m.positions[old];
        }
        let mut triangles: Vec<[u32; 3]> = m
            .triangles
            .iter()
            .map(|t| t.map(|i| perm[i as usize]))
            .collect();
        // Triangle order and corner rotation change too (winding kept).
        for i in (1..triangles.len()).rev() {
            triangles.swap(i, rng.below(i + 1));
        }
        triangles
            .iter_mut()
            .for_each(|t| t.rotate_left(rng.below(3)));
        let shuffled = TriMesh::new(positions, triangles);
        for opts in all_options() {
            let base = curvature_of(&m, &opts).unwrap();
            let c = curvature_of(&shuffled, &opts).unwrap();
            let back: Vec<f64> = perm.iter().map(|&p| c.mean[p as usize]).collect();
            assert_close(&back, &base.mean, &format!("{:?} reorder", opts.method));
        }
    }
}

fn bits(c: &Curvature) -> Vec<u64> {
    c.mean
        .iter()
        .chain(&c.k1)
        .chain(&c.k2)
        .map(|x| x.to_bits())
        .chain(
            c.quality
                .iter()
                .map(|q| q.condition.to_bits() ^ u64::from(q.points)),
        )
        .collect()
}

#[test]
fn results_are_bit_identical_for_one_and_two_threads() {
    // Big enough for many parallel chunks (> 2048 vertices each).
    let m = torus(1.0, 0.4, 160, 80).mesh;
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let (one, two) = (pool(1), pool(2));
    let mut opts = all_options();
    let balls = Some(curvbake::curvature::Neighborhood::RadiusEdges(2.5));
    opts.push(Options {
        method: Preset::Balanced
            .options()
            .method
            .with_fixed(balls, None, None),
        clamp_percentile: Some(1.0),
        normalize: curvbake::curvature::Normalize::BBox,
        ..Preset::Balanced.options()
    });
    // Auto on the paths it can take: noisy (degree 2 + chosen smoothing), anisotropic
    // (tangent-plane balls, degree 4; the fan's slivers and hub on their 2-rings) and coarse
    // (degree 2 on the 2-ring).
    let mut noisy = torus(1.0, 0.4, 160, 80);
    add_normal_noise(&mut noisy, 0.1, 3);
    let aniso = torus(1.0, 0.4, 1024, 32).mesh;
    // Noisy and anisotropic at 32k vertices: the quartic's roughness switches it to degree 2.
    let mut aniso_noisy = torus(1.0, 0.4, 1024, 32);
    add_normal_noise(&mut aniso_noisy, 0.1, 5);
    let coarse = curvbake::mesh::shapes::uv_sphere(12, 6, 1.0).mesh;
    let n = 20_000u32;
    let fan = curvbake::mesh::TriMesh::new(
        std::iter::once([0.0, 0.0, 0.3])
            .chain((0..n).map(|i| {
                let a = std::f64::consts::TAU * f64::from(i) / f64::from(n);
                [a.cos(), a.sin(), 0.0]
            }))
            .collect(),
        (0..n).map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect(),
    );
    for m in [&noisy.mesh, &aniso, &aniso_noisy.mesh, &coarse, &fan] {
        let o = Preset::Auto.options();
        let a = one.install(|| curvature_of(m, &o).unwrap());
        let b = two.install(|| curvature_of(m, &o).unwrap());
        assert_eq!(bits(&a), bits(&b), "auto");
        assert!(a.mean.iter().all(|h| h.is_finite()));
    }
    for o in opts {
        let a = one.install(|| curvature_of(&m, &o).unwrap());
        let b = two.install(|| curvature_of(&m, &o).unwrap());
        assert_eq!(bits(&a), bits(&b), "{:?}", o.method);
        assert_eq!(
            a.normalization_factor.to_bits(),
            b.normalization_factor.to_bits()
        );
    }
}
