//! Per-vertex mean curvature: the one entry point [`estimate`] over [`Options`].
//!
//! Sign convention (documented once, used everywhere): `H = (k1 + k2) / 2`, `k1 >= k2`,
//! positive where the surface is convex with respect to its outward normal; a sphere of
//! radius r with outward normals gives `H = +1/r`.

use crate::mesh::topology::Topology;
use crate::mesh::TriMesh;
use crate::{bail, Result};

pub mod auto;
pub mod batch;
pub mod cotan;
pub mod flags;
mod householder;
mod jet;
mod names;
mod options;
mod per_vertex;
pub mod quadric;
pub mod scale;
pub mod scale_auto;
pub mod smooth;

pub use options::{
    CotanOptions, Degree, Estimator, Method, MethodSummary, Neighborhood, Normalize, Options,
    Preset, QuadricFit, QuadricOptions, ScaleLength, ScaleOptions, Smoothing,
};

/// Why a vertex's value did not come from a normal fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fallback {
    /// Regular estimate.
    None,
    /// Not enough neighbourhood points for the fit; value from a lower-order fit or neighbours.
    TooFewPoints,
    /// Neighbourhood points collinear or otherwise rank-deficient.
    Degenerate,
    /// Vertex is in no valid triangle.
    Isolated,
    /// Boundary vertex handled by the documented boundary rule.
    Boundary,
}

/// Per-vertex record of how a value was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// Number of points in the fit (including the vertex itself).
    pub points: u32,
    /// Condition number of the fit's design matrix (0 when no fit was made).
    pub condition: f64,
    /// Which fallback, if any, replaced the fit at this vertex.
    pub fallback: Fallback,
}

impl Quality {
    /// The record of a vertex not yet estimated: no points, no fit, no fallback.
    pub const UNSET: Quality = Quality {
        points: 0,
        condition: 0.0,
        fallback: Fallback::None,
    };
}

/// The result of [`estimate`]: per-vertex values, all finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Curvature {
    /// Mean curvature H, already multiplied by `normalization_factor`.
    pub mean: Vec<f64>,
    /// Principal curvatures k1 >= k2 (times the factor); empty unless requested/available.
    pub k1: Vec<f64>,
    /// Smaller principal curvature (times the factor), same length as `k1`.
    pub k2: Vec<f64>,
    /// Principal directions (unit, tangent); empty unless requested/available.
    pub dir1: Vec<[f64; 3]>,
    /// Unit tangent principal direction of `k2`; empty unless requested/available.
    pub dir2: Vec<[f64; 3]>,
    /// How each vertex's fit went.
    pub quality: Vec<Quality>,
    /// The factor the raw 1/mesh-unit values were multiplied by (1.0 for Normalize::None).
    pub normalization_factor: f64,
}

/// What [`estimate`] may reuse instead of computing it (e.g. across several option sets).
#[derive(Debug, Clone, Copy, Default)]
pub struct Inputs<'a> {
    /// The mesh's topology (`None`: built from the mesh).
    pub topology: Option<&'a Topology>,
    /// Vertex normals (empty: each computed on the fly, the same values
    /// [`crate::mesh::normals::vertex_normals`] gives, so results are identical either way).
    pub normals: &'a [[f64; 3]],
}

/// The result of [`estimate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The per-vertex curvature.
    pub curvature: Curvature,
    /// What [`Method::Auto`] measured and chose (`None` for the other methods).
    pub auto: Option<auto::AutoChoice>,
    /// The length [`Method::Scale`] ran at (`None` for the other methods).
    pub scale: Option<ScaleUsed>,
}

/// The length scale an estimate ran at, and what `--scale auto` measured to choose it.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleUsed {
    /// In mesh units.
    pub length: f64,
    /// [`ScaleLength::Auto`]'s measurements (`None` for a given length).
    pub chosen: Option<scale_auto::ScaleChoice>,
}

/// Per-vertex mean curvature of `mesh` (and optionally principal curvatures), following
/// `opts`: topology and normals (from `inputs` when given), the chosen estimator, smoothing,
/// percentile clamp, then normalisation (factor returned in the result).
///
/// Requires a valid mesh (finite positions, in-range indices), valid options, and `inputs`
/// built from `mesh`, else an error. Returns one finite value and [`Quality`] per vertex
/// (isolated vertices: 0 with [`Fallback::Isolated`]). Deterministic and bit-identical for
/// any rayon thread count. Cost: O(V m p^2) for the quadric (m points, p unknowns), O(T) for
/// cotan; parallel.
pub fn estimate(mesh: &TriMesh, opts: &Options, inputs: Inputs) -> Result<Estimate> {
    opts.validate()?;
    let built;
    let topo = match inputs.topology {
        Some(t) => t,
        None => {
            built = Topology::build(mesh)?;
            &built
        }
    };
    let normals = inputs.normals;
    if topo.vertex_count() != mesh.positions.len()
        || !(normals.is_empty() || normals.len() == mesh.positions.len())
    {
        bail!("topology/normals do not match the mesh's vertex count");
    }
    let pos = &mesh.positions;
    // Ball radii in mesh units: the mean edge length and diagonal only when a fit needs them.
    let params = |fit: &QuadricFit| {
        let mel = match fit.neighborhood {
            Neighborhood::RadiusEdges(_) => topo.mean_edge_length(pos),
            _ => 0.0,
        };
        let diag = match fit.neighborhood {
            Neighborhood::RadiusDiagonal(_) => mesh.bbox_diagonal(),
            _ => 0.0,
        };
        fit.params(mel, diag, opts.principal)
    };
    let mut used = None;
    let (mut c, smoothing, choice) = match &opts.method {
        Method::Auto(a) => {
            let (c, ch) = auto::estimate_auto(pos, topo, normals, a, opts.principal);
            (c, None, Some(ch))
        }
        Method::Quadric(q) => {
            let c = quadric::estimate_all(pos, topo, normals, &params(&q.fit), opts.principal);
            (c, Some(q.smoothing), None)
        }
        Method::Cotan(q) => {
            let fallback = params(&q.fallback);
            let c = cotan::estimate_all(pos, topo, normals, &fallback, opts.principal);
            (c, Some(q.smoothing), None)
        }
        Method::Scale(s) => {
            let (length, chosen) = match s.length.resolve(mesh.bbox_diagonal()) {
                Some(l) => (l, None),
                None => {
                    let ch = scale_auto::choose(pos, topo);
                    (ch.length, Some(ch))
                }
            };
            let p = scale::ScaleParams {
                scale: length,
                degree: s.degree.get(),
                directions: opts.principal,
            };
            used = Some(ScaleUsed { length, chosen });
            (
                scale::estimate_all(pos, topo, &p, opts.principal),
                None,
                None,
            )
        }
    };
    if let Some(s) = smoothing.filter(|s| s.iterations > 0) {
        let areas = smooth::vertex_areas(pos, topo);
        c.mean = smooth::laplacian_smooth(&c.mean, topo, &areas, s.iterations, s.step, s.robust);
    }
    if let Some(p) = opts.clamp_percentile {
        smooth::clamp_percentiles(&mut c.mean, p);
    }
    let factor = match opts.normalize {
        Normalize::None => 1.0,
        Normalize::BBox => {
            let d = mesh.bbox_diagonal();
            // A single point has no extent; leave values unscaled rather than zero them.
            if d > 0.0 && d.is_finite() {
                d
            } else {
                1.0
            }
        }
        Normalize::Length(l) => l,
    };
    c.normalization_factor = factor;
    // Every value written is finite: anything that is not (overflow at absurd scales) is
    // zeroed and marked degenerate.
    for (i, h) in c.mean.iter_mut().enumerate() {
        *h *= factor;
        if !h.is_finite() {
            *h = 0.0;
            c.quality[i].fallback = Fallback::Degenerate;
        }
    }
    for k in c.k1.iter_mut().chain(c.k2.iter_mut()) {
        *k *= factor;
        if !k.is_finite() {
            *k = 0.0;
        }
    }
    Ok(Estimate {
        curvature: c,
        auto: choice,
        scale: used,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{icosphere, relative_error, saddle};

    fn run(mesh: &TriMesh, opts: &Options) -> Result<Curvature> {
        Ok(estimate(mesh, opts, Inputs::default())?.curvature)
    }

    #[test]
    fn sphere_is_one_over_r_for_both_methods_and_every_preset() {
        let s = icosphere(3, 2.0);
        // Subdivision 3 is coarse (edge ~0.1 r). Measured: fast 0.020, accurate 0.0021,
        // balanced 0.021 (smoothing a near-constant field changes it little).
        for (p, bound) in [
            (Preset::Fast, 0.03),
            (Preset::Balanced, 0.03),
            (Preset::Accurate, 0.004),
        ] {
            let c = run(&s.mesh, &p.options()).unwrap();
            let e = relative_error(&c.mean, &s);
            assert!(e < bound, "{p:?}: {e}");
            assert!(
                c.mean.iter().all(|&h| h > 0.0),
                "outward normals give H > 0"
            );
        }
        let c = run(&s.mesh, &Options::cotan()).unwrap();
        assert!(relative_error(&c.mean, &s) < 0.02);
    }

    #[test]
    fn flat_patch_is_zero_and_options_are_checked() {
        let mut s = saddle(1.0, 8);
        s.mesh.positions.iter_mut().for_each(|p| p[2] = 0.0);
        let c = run(&s.mesh, &Options::default()).unwrap();
        assert!(c.mean.iter().all(|h| h.abs() < 1e-9));
        assert!(Degree::try_from(7).is_err() && Neighborhood::rings(0).is_none());
        let nan = Some(Neighborhood::Radius(f64::NAN));
        for method in [Preset::Fast.options().method, Options::default().method] {
            let bad = Options {
                method: method.with_fixed(nan, None, None),
                ..Options::default()
            };
            assert!(run(&s.mesh, &bad).is_err());
        }
        let mut m = s.mesh.clone();
        m.triangles.push([0, 1, 100_000]);
        let e = run(&m, &Options::default()).unwrap_err();
        assert!(e.to_string().contains("out of range"), "{e}");
    }

    #[test]
    fn normalisation_scales_by_the_returned_factor() {
        let s = icosphere(2, 2.0);
        let raw = run(&s.mesh, &Options::default()).unwrap();
        assert_eq!(raw.normalization_factor, 1.0);
        let bb = Options {
            normalize: Normalize::BBox,
            ..Options::default()
        };
        let c = run(&s.mesh, &bb).unwrap();
        let d = s.mesh.bbox_diagonal();
        assert!((d - 4.0 * 3f64.sqrt()).abs() < 1e-9); // icosphere spans [-2, 2]^3
        assert_eq!(c.normalization_factor, d);
        for (a, b) in c.mean.iter().zip(&raw.mean) {
            assert_eq!(*a, b * d);
        }
        let l = Options {
            normalize: Normalize::Length(0.25),
            ..Options::default()
        };
        let c = run(&s.mesh, &l).unwrap();
        assert_eq!(c.normalization_factor, 0.25);
        assert!(run(
            &s.mesh,
            &Options {
                normalize: Normalize::Length(0.0),
                ..l
            }
        )
        .is_err());
    }

    #[test]
    fn precomputed_normals_give_bit_identical_results() {
        let s = icosphere(3, 1.0);
        let topo = Topology::build(&s.mesh).unwrap();
        let normals = crate::mesh::normals::vertex_normals(&s.mesh.positions, &topo);
        for opts in [Options::default(), Options::cotan()] {
            let a = estimate(&s.mesh, &opts, Inputs::default()).unwrap();
            let given = Inputs {
                topology: Some(&topo),
                normals: &normals,
            };
            let b = estimate(&s.mesh, &opts, given).unwrap();
            assert_eq!(a, b);
        }
        let short = Inputs {
            topology: Some(&topo),
            normals: &normals[1..],
        };
        assert!(estimate(&s.mesh, &Options::default(), short).is_err());
    }

    #[test]
    fn presets_round_trip_by_name() {
        for p in Preset::ALL {
            assert_eq!(Preset::parse(p.name()), Some(p));
            assert_eq!(Options::from(p), p.options());
        }
        assert_eq!(Options::default(), Preset::Auto.options());
        assert_eq!(Preset::default(), Preset::Auto);
    }
}
