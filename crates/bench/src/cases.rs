//! The benchmark's meshes: the core's analytic surfaces at a requested vertex count.

use curvbake::mesh::shapes::{self, AnalyticSurface, Sampling};
use curvbake::mesh::TriMesh;
use curvbake::Result;

/// An analytic surface family of the curvature core.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// Geodesic (class I) sphere, radius 1 (H = 1): any size 10 f^2 + 2.
    Sphere,
    /// Icosphere scaled by (1, 0.7, 0.4).
    Ellipsoid,
    /// Torus R = 1, r = 0.4 on a 2:1 grid (H < 0 on the inner ring).
    Torus,
    /// Open tube, radius 1, height 4, near-square quads (H = 1/2; end rings not scored).
    Cylinder,
    /// z = (x^2 - y^2)/2 over [-1, 1]^2 (H changes sign; boundary not scored).
    Saddle,
    /// Irregular: uniform random points on the unit sphere, hull-triangulated.
    SphereRandom,
    /// Irregular, graded: random points with density 10:1 (pole to pole), unit sphere.
    SphereGraded,
    /// Irregular, graded, stretched: the graded points mapped onto the ellipsoid (1, 0.7, 0.4).
    EllipsoidRandom,
    /// Anisotropic: torus R = 1, r = 0.4 on a 32:1 grid (1024 x 32 at 32k vertices):
    /// triangles 9:1 on the outer equator, 13:1 on top, 21:1 on the inner equator.
    TorusAniso,
    /// Far from the origin in f32: the geodesic sphere moved 1e4 away, positions rounded to f32.
    SphereFar,
}

impl Surface {
    pub const ALL: [Surface; 10] = [
        Surface::Sphere,
        Surface::Ellipsoid,
        Surface::Torus,
        Surface::Cylinder,
        Surface::Saddle,
        Surface::SphereRandom,
        Surface::SphereGraded,
        Surface::EllipsoidRandom,
        Surface::TorusAniso,
        Surface::SphereFar,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Surface::Sphere => "sphere",
            Surface::Ellipsoid => "ellipsoid",
            Surface::Torus => "torus",
            Surface::Cylinder => "cylinder",
            Surface::Saddle => "saddle",
            Surface::SphereRandom => "sphere-random",
            Surface::SphereGraded => "sphere-graded",
            Surface::EllipsoidRandom => "ellipsoid-random",
            Surface::TorusAniso => "torus-aniso",
            Surface::SphereFar => "sphere-far-f32",
        }
    }

    /// Parses a name printed by [`Surface::name`].
    pub fn parse(text: &str) -> Result<Surface> {
        let t = text.trim().to_ascii_lowercase();
        match Surface::ALL.into_iter().find(|s| s.name() == t) {
            Some(s) => Ok(s),
            None => curvbake::bail!(
                "unknown surface {text:?}: expected one of {}",
                Surface::ALL.map(Surface::name).join(", ")
            ),
        }
    }
}

/// One benchmark mesh with its ground truth.
#[derive(Debug, Clone)]
pub struct Case {
    pub surface: Surface,
    /// Noise sigma in mean edge lengths of the clean mesh (0 = clean).
    pub noise: f64,
    pub analytic: AnalyticSurface,
    pub mesh: TriMesh,
    /// Mean edge length of the clean mesh (the unit of `noise`).
    pub mean_edge: f64,
}

/// Seed of the random point sets (fixed: a case is the same mesh in every run).
const SEED: u64 = 2024;

/// Distance of the far-offset sphere's centre from the origin.
pub const FAR_OFFSET: f64 = 1e4;

/// Cylinder height over radius: long enough that most vertices are far from the open ends.
const CYLINDER_HEIGHT: f64 = 4.0;

/// Icosphere subdivision level whose vertex count (10 * 4^s + 2) is nearest to `target` in
/// ratio (log scale), within 1..=10.
pub fn icosphere_level(target: usize) -> u32 {
    (1..=10u32)
        .min_by(|&a, &b| {
            let ra = ((10 * 4usize.pow(a) + 2) as f64 / target as f64).ln().abs();
            let rb = ((10 * 4usize.pow(b) + 2) as f64 / target as f64).ln().abs();
            ra.total_cmp(&rb)
        })
        .unwrap_or(5)
}

/// Builds `surface` with about `target` vertices (the ellipsoid, a scaled icosphere: the
/// nearest subdivision level; the others: the nearest frequency or grid). Requires
/// `target >= 100`.
pub fn build(surface: Surface, target: usize) -> Result<Case> {
    if target < 100 {
        curvbake::bail!("bench size {target} is too small: use at least 100 vertices");
    }
    let t = target as f64;
    let analytic = match surface {
        // 10 f^2 + 2 vertices.
        Surface::Sphere => {
            let f = ((t - 2.0) / 10.0).sqrt().round().max(1.0) as u32;
            shapes::geodesic_sphere(f, 1.0)
        }
        Surface::Ellipsoid => shapes::ellipsoid(icosphere_level(target), [1.0, 0.7, 0.4]),
        // nu x nv vertices with nu = 2 nv (the core's 256 x 128 proportions).
        Surface::Torus => {
            let nv = (t / 2.0).sqrt().round().max(3.0) as u32;
            shapes::torus(1.0, 0.4, 2 * nv, nv)
        }
        // n_around x (n_along + 1) vertices, quads near square: n_along = n_around h / (2 pi).
        Surface::Cylinder => {
            let k = CYLINDER_HEIGHT / (2.0 * std::f64::consts::PI);
            let na = (t / k).sqrt().round().max(3.0) as u32;
            let nl = ((na as f64 * k).round() as u32).max(1);
            shapes::cylinder(1.0, CYLINDER_HEIGHT, na, nl)
        }
        Surface::Saddle => {
            let n = (t.sqrt().round() as u32).saturating_sub(1).max(2);
            shapes::saddle(1.0, n)
        }
        Surface::SphereRandom => shapes::random_sphere(target, 1.0, Sampling::Uniform, SEED)?,
        Surface::SphereGraded => shapes::random_sphere(target, 1.0, Sampling::Graded, SEED)?,
        Surface::EllipsoidRandom => {
            shapes::random_ellipsoid(target, [1.0, 0.7, 0.4], Sampling::Graded, SEED)?
        }
        Surface::TorusAniso => {
            let nv = (t / 32.0).sqrt().round().max(3.0) as u32;
            shapes::torus(1.0, 0.4, 32 * nv, nv)
        }
        Surface::SphereFar => {
            let f = ((t - 2.0) / 10.0).sqrt().round().max(1.0) as u32;
            let d = FAR_OFFSET / 3f64.sqrt();
            shapes::offset_to_f32(&shapes::geodesic_sphere(f, 1.0), [d, d, d])
        }
    };
    let mesh = analytic.mesh.clone();
    let mean_edge = shapes::mean_edge_length(&mesh);
    Ok(Case {
        surface,
        noise: 0.0,
        analytic,
        mesh,
        mean_edge,
    })
}

impl Case {
    /// This (clean) case with Gaussian noise of `sigma_edges` mean edge lengths along the
    /// true normal (the core's `add_normal_noise`, seeded). Ground truth stays the clean H.
    pub fn with_noise(&self, sigma_edges: f64, seed: u64) -> Result<Case> {
        if self.noise != 0.0 {
            curvbake::bail!("noise is added to clean cases only");
        }
        let mut analytic = self.analytic.clone();
        if sigma_edges > 0.0 {
            shapes::add_normal_noise(&mut analytic, sigma_edges, seed);
        }
        Ok(Case {
            surface: self.surface,
            noise: sigma_edges,
            mesh: analytic.mesh.clone(),
            analytic,
            mean_edge: self.mean_edge,
        })
    }

    /// The core's error metric and its 95th-percentile variant for the estimate `h`.
    pub fn errors(&self, h: &[f64]) -> (f64, f64) {
        (
            shapes::relative_error(h, &self.analytic),
            shapes::relative_error_p95(h, &self.analytic),
        )
    }

    /// Vertices the metric scores.
    pub fn evaluated(&self) -> usize {
        self.analytic.interior.iter().filter(|&&i| i).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_land_near_the_target() {
        assert_eq!(icosphere_level(10_000), 5);
        assert_eq!(icosphere_level(100_000), 7);
        assert_eq!(icosphere_level(1_000_000), 8);
        for s in [
            Surface::Sphere,
            Surface::Torus,
            Surface::Cylinder,
            Surface::Saddle,
            Surface::SphereRandom,
            Surface::EllipsoidRandom,
            Surface::TorusAniso,
            Surface::SphereFar,
        ] {
            for target in [2_000usize, 10_000, 100_000] {
                let n = build(s, target).unwrap().mesh.vertex_count() as f64;
                assert!(
                    (n / target as f64 - 1.0).abs() < 0.05,
                    "{s:?} {target}: {n}"
                );
            }
        }
        assert!(build(Surface::Sphere, 10).is_err());
        assert_eq!(Surface::parse("Torus").unwrap(), Surface::Torus);
        assert!(Surface::parse("cube").is_err());
    }

    #[test]
    fn noise_keeps_truth_and_edge_unit() {
        let clean = build(Surface::Torus, 2_000).unwrap();
        let noisy = clean.with_noise(0.2, 3).unwrap();
        assert_eq!(noisy.analytic.mean, clean.analytic.mean);
        assert_eq!(noisy.mean_edge, clean.mean_edge);
        assert_ne!(noisy.mesh.positions, clean.mesh.positions);
        assert_eq!(clean.with_noise(0.0, 3).unwrap().mesh, clean.mesh);
        assert!(noisy.with_noise(0.1, 3).is_err());
        let (e, p95) = clean.errors(&clean.analytic.mean);
        assert_eq!((e, p95), (0.0, 0.0));
    }
}
