//! Accuracy of the curvature estimators on analytic surfaces (library level).
//!
//! Surfaces as in the curvature-core issue: icosphere subdivision 5 (r = 1), the same
//! scaled to an ellipsoid (1, 0.7, 0.4), torus R = 1, r = 0.4 on 256 x 128, an open
//! cylinder and a saddle patch; noise is Gaussian along the true normal with sigma in mean
//! edge lengths (seed 42). Metric: `relative_error` = sqrt(mean((|h| - |H|)^2)) / mean|H|
//! over scored vertices. Reference figures measured for libigl `principal_curvature`
//! (radius 2) on the clean surfaces: sphere 0.00126, ellipsoid 0.00263, torus 0.00206.
//!
//! Bounds are our measured values (in comments) with a margin of roughly 1.5-3x, so a
//! regression fails while rounding/platform differences do not.

use curvbake::curvature::{estimate, Method, Options, Preset};
use curvbake::mesh::shapes::{
    add_normal_noise, cylinder, ellipsoid, icosphere, relative_error, relative_error_p95, saddle,
    torus, uv_sphere, AnalyticSurface,
};

const LIBIGL: [(&str, f64); 3] = [
    ("sphere", 0.00126),
    ("ellipsoid", 0.00263),
    ("torus", 0.00206),
];

fn issue_surface(name: &str) -> AnalyticSurface {
    match name {
        "sphere" => icosphere(5, 1.0),
        "ellipsoid" => ellipsoid(5, [1.0, 0.7, 0.4]),
        "torus" => torus(1.0, 0.4, 256, 128),
        "cylinder" => cylinder(1.0, 4.0, 64, 64),
        "saddle" => saddle(1.0, 64),
        _ => unreachable!(),
    }
}

fn noisy(name: &str, sigma: f64) -> AnalyticSurface {
    let mut s = issue_surface(name);
    add_normal_noise(&mut s, sigma, 42);
    s
}

fn error(s: &AnalyticSurface, opts: &Options) -> f64 {
    let c = estimate(&s.mesh, opts).expect("analytic surfaces are valid");
    assert!(c.mean.iter().all(|h| h.is_finite()));
    relative_error(&c.mean, s)
}

fn cotan() -> Options {
    Options {
        method: Method::Cotan,
        ..Preset::Fast.options()
    }
}

#[test]
fn accurate_preset_is_at_most_half_of_libigl_on_clean_surfaces() {
    // Measured: sphere 0.000008, ellipsoid 0.000076, torus 0.000035 (degree-4 jet, 3-ring).
    let measured_bound = [3e-5, 2.5e-4, 1.2e-4];
    for ((name, igl), bound) in LIBIGL.iter().zip(measured_bound) {
        let e = error(&issue_surface(name), &Preset::Accurate.options());
        assert!(e <= 0.5 * igl, "{name}: {e} > half of libigl {igl}");
        assert!(e <= bound, "{name}: {e} > measured bound {bound}");
    }
}

#[test]
fn quadric_two_ring_is_no_worse_than_libigl() {
    // Measured (fast preset = unweighted degree-2 fit on the 2-ring): 0.001261, 0.002627,
    // 0.002057 — libigl's figures to their three reported digits (libigl fits the same
    // quadric), so the bound is the figure plus its rounding half-unit (5e-6).
    for (name, igl) in LIBIGL {
        let e = error(&issue_surface(name), &Preset::Fast.options());
        assert!(e <= igl + 5e-6, "{name}: {e} vs libigl {igl}");
    }
}

#[test]
fn cotan_matches_its_known_behaviour_on_clean_surfaces() {
    // Cotan is exact on the symmetric icosphere and cylinder tessellations (measured
    // 0.000001 and < 1e-6), near exact on the regular torus grid (0.000091), and limited by
    // the non-uniform triangles of the scaled icosphere (ellipsoid 0.002838) and the saddle
    // grid (0.000675). The cylinder's end rings take the documented quadric fallback.
    for (name, bound) in [
        ("sphere", 1e-5),
        ("ellipsoid", 0.0045),
        ("torus", 3e-4),
        ("cylinder", 1e-5),
        ("saddle", 0.0015),
    ] {
        let e = error(&issue_surface(name), &cotan());
        assert!(e <= bound, "{name}: cotan {e} > {bound}");
    }
}

#[test]
fn clean_open_patches_and_other_presets() {
    // Measured: fast cylinder 0.006333 saddle 0.011036; balanced (2-ring + 15 smoothing
    // steps) sphere 0.001261, ellipsoid 0.016793, torus 0.004507, cylinder 0.006396, saddle
    // 0.041006 (smoothing blurs the varying H of the ellipsoid and saddle; the previous
    // ball-based balanced preset measured 0.005215, 0.029736, 0.012592, 0.020658, 0.048550,
    // and the bounds stay below those); accurate cylinder 0.000157, saddle 0.000026.
    let cases = [
        ("cylinder", Preset::Fast, 0.01),
        ("saddle", Preset::Fast, 0.017),
        ("sphere", Preset::Balanced, 0.0025),
        ("ellipsoid", Preset::Balanced, 0.025),
        ("torus", Preset::Balanced, 0.0075),
        ("cylinder", Preset::Balanced, 0.01),
        ("saddle", Preset::Balanced, 0.048),
        ("cylinder", Preset::Accurate, 5e-4),
        ("saddle", Preset::Accurate, 1e-4),
    ];
    for (name, preset, bound) in cases {
        let e = error(&issue_surface(name), &preset.options());
        assert!(e <= bound, "{name} {preset:?}: {e} > {bound}");
    }
}

#[test]
fn balanced_stays_under_ten_percent_at_noise_sigma_0_05() {
    // Measured at sigma = 0.05 edge: balanced sphere 0.0296, ellipsoid 0.0412, torus 0.0633
    // (p95 0.128), cylinder 0.0580; the 2-ring fit (fast) is 0.71 - 1.48 (torus: 148 %),
    // cotan 2.3 - 5.4. Fifteen smoothing steps are what brings the 2-ring under 10 % here
    // (10 steps: torus 0.107).
    for name in ["sphere", "ellipsoid", "torus", "cylinder"] {
        let s = noisy(name, 0.05);
        let e = error(&s, &Preset::Balanced.options());
        assert!(e < 0.10, "{name}: balanced {e} at sigma 0.05");
        assert!(e < 0.085, "{name}: balanced {e} regressed from ~0.03-0.063");
        if name == "torus" {
            let c = estimate(&s.mesh, &Preset::Balanced.options()).unwrap();
            assert!(relative_error_p95(&c.mean, &s) < 0.2);
            let two_ring = error(&s, &Preset::Fast.options());
            assert!(two_ring > 1.0, "2-ring fits exceed 100 % here: {two_ring}");
        }
    }
}

#[test]
fn balanced_degrades_gracefully_at_noise_sigma_0_2() {
    // Measured at sigma = 0.2 edge: sphere 0.122, ellipsoid 0.176, torus 0.253, cylinder
    // 0.226 (fast: 2.8 - 6.4; the previous ball-based balanced preset 0.11 - 0.17, the one
    // place it was better).
    for name in ["sphere", "ellipsoid", "torus", "cylinder"] {
        let e = error(&noisy(name, 0.2), &Preset::Balanced.options());
        assert!(e < 0.35, "{name}: balanced {e} at sigma 0.2");
    }
}

#[test]
fn balanced_keeps_the_two_ring_accuracy_on_coarse_meshes() {
    // Game assets are often coarse. Measured: icosphere subdivision 2 (642 vertices) 0.0844,
    // subdivision 3 (2562) 0.0205, UV sphere 24 x 12 0.0583 (max |H - 1| 0.062) — within
    // 7 % of the unsmoothed 2-ring (0.0840, 0.0204, 0.0545); the previous ball-based
    // balanced preset measured 0.392, 0.086, 0.279 (its ball spanned too much arc).
    for (s, bound) in [
        (icosphere(2, 1.0), 0.11),
        (icosphere(3, 1.0), 0.03),
        (uv_sphere(24, 12, 1.0), 0.08),
    ] {
        let e = error(&s, &Preset::Balanced.options());
        assert!(
            e <= bound,
            "{} vertices: balanced {e} > {bound}",
            s.mean.len()
        );
        let two_ring = error(&s, &Preset::Fast.options());
        assert!(e <= 1.1 * two_ring, "balanced {e} vs 2-ring {two_ring}");
    }
}

#[test]
fn signs_follow_the_convention() {
    // Convex: every vertex of the sphere and ellipsoid is positive, for every method.
    for s in [icosphere(4, 1.0), ellipsoid(4, [1.0, 0.7, 0.4])] {
        for opts in [
            Preset::Fast.options(),
            Preset::Balanced.options(),
            Preset::Accurate.options(),
            cotan(),
        ] {
            let c = estimate(&s.mesh, &opts).unwrap();
            assert!(c.mean.iter().all(|&h| h > 0.0), "{:?}", opts.method);
        }
    }
    // Saddle: the sign follows the analytic H wherever |H| is not tiny.
    let s = saddle(1.0, 64);
    for opts in [Preset::Fast.options(), Preset::Accurate.options(), cotan()] {
        let c = estimate(&s.mesh, &opts).unwrap();
        let mut checked = 0;
        for v in 0..s.mean.len() {
            if s.interior[v] && s.mean[v].abs() > 0.02 {
                assert_eq!(c.mean[v] > 0.0, s.mean[v] > 0.0, "vertex {v}");
                checked += 1;
            }
        }
        assert!(checked > 1000);
    }
    // Torus with R < 2r: H < 0 on the inner ring (and positive outside).
    let s = torus(1.0, 0.6, 128, 64);
    for opts in [Preset::Fast.options(), Preset::Balanced.options(), cotan()] {
        let c = estimate(&s.mesh, &opts).unwrap();
        let mut negative = 0;
        for v in 0..s.mean.len() {
            if s.mean[v].abs() > 0.1 {
                assert_eq!(c.mean[v] > 0.0, s.mean[v] > 0.0, "vertex {v}");
                negative += usize::from(s.mean[v] < 0.0);
            }
        }
        assert!(negative > 500, "inner ring scored");
    }
}

#[test]
fn principal_curvatures_and_directions_on_the_cylinder_and_ellipsoid() {
    // Cylinder r = 1: k1 = 1 around, k2 = 0 along the axis (dir2 = +-z).
    let s = cylinder(1.0, 4.0, 64, 64);
    for method in [Method::Quadric, Method::Cotan] {
        let opts = Options {
            method,
            principal: true,
            ..Preset::Fast.options()
        };
        let c = estimate(&s.mesh, &opts).unwrap();
        for v in (0..s.mean.len()).filter(|&v| s.interior[v]) {
            assert!(c.k1[v] >= c.k2[v]);
            // Measured worst interior: quadric k1 0.987, |k2| 0.004; cotan exact.
            assert!((c.k1[v] - 1.0).abs() < 0.03, "{method:?} k1 {}", c.k1[v]);
            assert!(c.k2[v].abs() < 0.03, "{method:?} k2 {}", c.k2[v]);
            if method == Method::Quadric {
                assert!(
                    c.dir2[v][2].abs() > 0.999,
                    "dir2 along the axis: {:?}",
                    c.dir2[v]
                );
                let p = s.mesh.positions[v];
                let around = [-p[1], p[0], 0.0];
                let d = c.dir1[v];
                assert!((d[0] * around[0] + d[1] * around[1]).abs() > 0.999);
            }
        }
    }
    // Ellipsoid pole (0, 0, 0.4): k = c / a^2 = 0.4 and c / b^2 = 0.816 (accurate preset).
    let s = ellipsoid(5, [1.0, 0.7, 0.4]);
    let c = estimate(
        &s.mesh,
        &Options {
            principal: true,
            ..Preset::Accurate.options()
        },
    )
    .unwrap();
    let pole = (0..s.mean.len())
        .max_by(|&a, &b| s.mesh.positions[a][2].total_cmp(&s.mesh.positions[b][2]))
        .unwrap();
    assert!(s.mesh.positions[pole][2] > 0.3999);
    assert!((c.k1[pole] - 0.4 / 0.49).abs() < 1e-3, "{}", c.k1[pole]);
    assert!((c.k2[pole] - 0.4).abs() < 1e-3, "{}", c.k2[pole]);
    // k1 (the larger) bends along y (the shorter semi-axis b = 0.7).
    assert!(c.dir1[pole][1].abs() > 0.99, "{:?}", c.dir1[pole]);
}
