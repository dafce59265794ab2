//! Per-vertex mean curvature: options, presets and the one entry point [`estimate`].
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
mod names;
pub mod quadric;
pub mod scale;
pub mod smooth;

/// Which estimator computes the raw per-vertex curvature.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Weighted least-squares height-function fit in a local frame (the seed paper's method).
    Quadric,
    /// Mixed-Voronoi cotangent Laplace-Beltrami (Meyer et al. 2003).
    Cotan,
    /// Gaussian- and area-weighted quadric fit at one length scale ([`scale`]): the
    /// neighbourhood's radius (`Radius`, `RadiusDiagonal` or `RadiusEdges`) is the scale `s`;
    /// degree, weights, refit, offset and smoothing are the estimator's own.
    Scale,
}

/// The neighbourhood a quadric fit uses around each vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Neighborhood {
    /// All vertices within `k >= 1` edge hops.
    Rings(u32),
    /// Metric ball grown over mesh edges, radius in mesh units.
    Radius(f64),
    /// Metric ball with radius as a multiple of the mean edge length.
    RadiusEdges(f64),
    /// Metric ball with radius as a fraction of the mesh's bounding-box diagonal (the
    /// lighting calibration's curvature scale: the same relative size on any mesh).
    RadiusDiagonal(f64),
}

/// Field smoothing applied after estimation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smoothing {
    /// Iterations of area-weighted Laplacian smoothing (0 = off).
    pub iterations: u32,
    /// Step size in (0, 1].
    pub step: f64,
    /// Outlier-rejecting variant (neighbour median / MAD based).
    pub robust: bool,
}

/// How the stored values are scaled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Normalize {
    /// Values in 1 / mesh units.
    None,
    /// Values times the bounding-box diagonal (scale-free).
    BBox,
    /// Values times a given feature length (mesh units).
    Length(f64),
}

/// All estimator options. Build from a [`Preset`] and override fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub method: Method,
    /// Polynomial degree of the quadric fit: 2 (quadric), 3 (cubic jet) or 4 (quartic jet,
    /// the `accurate` preset).
    pub degree: u8,
    pub neighborhood: Neighborhood,
    /// Gaussian distance weights in the fit.
    pub gaussian_weights: bool,
    /// Re-fit in the frame of the first fit's normal.
    pub refit: bool,
    pub smoothing: Smoothing,
    /// Clamp values to [p, 100 - p] robust percentiles (e.g. Some(1.0)).
    pub clamp_percentile: Option<f64>,
    pub normalize: Normalize,
    /// Also return principal curvatures k1 >= k2 (both methods) and directions (quadric, and
    /// cotan's fallback vertices). The quadric fit computes them anyway; this controls
    /// whether they are stored (64 B per vertex).
    pub principal: bool,
    /// Fit a constant term too, so the fitted surface approximates rather than interpolates
    /// the vertex itself; reduces the effect of noise on the vertex's own position.
    pub offset: bool,
    /// `Some`: the auto estimator ([`auto`]) chooses neighbourhood, degree and smoothing per
    /// mesh (the fields `neighborhood`, `degree` and `smoothing` above are then ignored);
    /// the overrides fix single aspects. Applies to the quadric method only.
    pub auto: Option<auto::AutoOverrides>,
}

/// Remembered combinations of options: auto (default), fast, balanced, accurate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    /// Measures the mesh and chooses (see [`auto`]).
    #[default]
    Auto,
    Fast,
    Balanced,
    Accurate,
}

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
    pub k2: Vec<f64>,
    /// Principal directions (unit, tangent); empty unless requested/available.
    pub dir1: Vec<[f64; 3]>,
    pub dir2: Vec<[f64; 3]>,
    pub quality: Vec<Quality>,
    /// The factor the raw 1/mesh-unit values were multiplied by (1.0 for Normalize::None).
    pub normalization_factor: f64,
}

impl Preset {
    /// The options this preset stands for (see [`Options::from_preset`]).
    pub fn options(self) -> Options {
        Options::from_preset(self)
    }

    /// Every preset, default first.
    pub const ALL: [Preset; 4] = [
        Preset::Auto,
        Preset::Fast,
        Preset::Balanced,
        Preset::Accurate,
    ];

    /// Parses `auto`, `fast`, `balanced` or `accurate` (case-insensitive).
    pub fn parse(name: &str) -> Option<Preset> {
        match name.to_ascii_lowercase().as_str() {
            "auto" => Some(Preset::Auto),
            "fast" => Some(Preset::Fast),
            "balanced" => Some(Preset::Balanced),
            "accurate" => Some(Preset::Accurate),
            _ => None,
        }
    }

    /// The lower-case name accepted by [`Preset::parse`].
    pub fn name(self) -> &'static str {
        match self {
            Preset::Auto => "auto",
            Preset::Fast => "fast",
            Preset::Balanced => "balanced",
            Preset::Accurate => "accurate",
        }
    }
}

impl Options {
    /// The documented option set of each preset:
    ///
    /// - `Fast`: degree-2 quadric on the 2-ring, unweighted (the seed paper's fit, and
    ///   libigl's); the fastest fit, but a 2-ring is too small to average noise out.
    /// - `Balanced` (default): the `Fast` fit followed by 15 plain area-weighted Laplacian
    ///   smoothing steps (step 0.5), for scanned, noisy or coarse meshes; about 1.25x `Fast`.
    /// - `Accurate`: degree-4 jet on the 3-ring, Gaussian weights, for clean (CAD, procedural,
    ///   subdivided) meshes; it amplifies noise.
    ///
    /// All presets: quadric method, no clamping, `Normalize::None`, no principal output. The
    /// measurements behind the choice (and the candidates left out) are in `bench/README.md`,
    /// "Why these presets".
    pub fn from_preset(preset: Preset) -> Options {
        let base = Options {
            method: Method::Quadric,
            degree: 2,
            neighborhood: Neighborhood::Rings(2),
            gaussian_weights: false,
            refit: false,
            smoothing: Smoothing {
                iterations: 0,
                step: 0.5,
                robust: false,
            },
            clamp_percentile: None,
            normalize: Normalize::None,
            principal: false,
            offset: false,
            auto: None,
        };
        match preset {
            Preset::Auto => Options {
                auto: Some(auto::AutoOverrides::default()),
                ..base
            },
            Preset::Fast => base,
            Preset::Balanced => Options {
                smoothing: Smoothing {
                    iterations: 15,
                    step: 0.5,
                    robust: false,
                },
                ..base
            },
            Preset::Accurate => Options {
                degree: 4,
                neighborhood: Neighborhood::Rings(3),
                gaussian_weights: true,
                ..base
            },
        }
    }

    /// Checks the option ranges; returns a message naming the bad option.
    pub fn validate(&self) -> Result<()> {
        if !(2..=4).contains(&self.degree) {
            bail!("curvature degree must be 2, 3 or 4, got {}", self.degree);
        }
        match self.neighborhood {
            Neighborhood::Rings(0) => bail!("neighbourhood rings must be >= 1, got 0"),
            Neighborhood::Radius(r)
            | Neighborhood::RadiusEdges(r)
            | Neighborhood::RadiusDiagonal(r)
                if !(r.is_finite() && r > 0.0) =>
            {
                bail!("neighbourhood radius must be finite and > 0, got {r}")
            }
            _ => {}
        }
        if self.method == Method::Scale && matches!(self.neighborhood, Neighborhood::Rings(_)) {
            bail!("the scale method needs a length (a radius), not rings");
        }
        let s = self.smoothing;
        if s.iterations > 0 && !(s.step > 0.0 && s.step <= 1.0) {
            bail!("smoothing step must be in (0, 1], got {}", s.step);
        }
        if let Some(p) = self.clamp_percentile {
            if !(0.0..50.0).contains(&p) {
                bail!("clamp percentile must be in [0, 50), got {p}");
            }
        }
        if let Normalize::Length(l) = self.normalize {
            if !(l.is_finite() && l > 0.0) {
                bail!("normalisation length must be finite and > 0, got {l}");
            }
        }
        Ok(())
    }

    /// The length scale of [`Method::Scale`] in mesh units, resolved with the mesh's mean edge
    /// length and bounding-box diagonal (None for the other methods).
    pub fn scale_length(&self, mean_edge_length: f64, diagonal: f64) -> Option<f64> {
        if self.method != Method::Scale {
            return None;
        }
        match self.fit_params(mean_edge_length, diagonal).hood {
            quadric::Hood::Ball(r) => Some(r),
            quadric::Hood::Rings(_) => None,
        }
    }

    /// The per-vertex fit parameters, with ball radii resolved to mesh units (`RadiusEdges`
    /// by the mean edge length, `RadiusDiagonal` by the bounding-box diagonal).
    pub fn fit_params(&self, mean_edge_length: f64, diagonal: f64) -> quadric::FitParams {
        let hood = match self.neighborhood {
            Neighborhood::Rings(k) => quadric::Hood::Rings(k),
            Neighborhood::Radius(r) => quadric::Hood::Ball(r),
            Neighborhood::RadiusEdges(x) => quadric::Hood::Ball(x * mean_edge_length),
            Neighborhood::RadiusDiagonal(x) => quadric::Hood::Ball(x * diagonal),
        };
        quadric::FitParams {
            degree: self.degree,
            hood,
            gaussian_weights: self.gaussian_weights,
            refit: self.refit,
            offset: self.offset,
            directions: self.principal,
        }
    }
}

impl Default for Options {
    /// The auto preset.
    fn default() -> Self {
        Options::from_preset(Preset::Auto)
    }
}

impl From<Preset> for Options {
    fn from(p: Preset) -> Self {
        Options::from_preset(p)
    }
}

/// Per-vertex mean curvature of `mesh` (and optionally principal curvatures), following
/// `opts`: topology and normals, the chosen estimator, smoothing, percentile clamp, then
/// normalisation (factor returned in the result).
///
/// Requires a valid mesh (finite positions, in-range indices) and valid options, else an
/// error. Returns one finite value and [`Quality`] per vertex (isolated vertices: 0 with
/// [`Fallback::Isolated`]). Deterministic and bit-identical for any rayon thread count.
/// Cost: O(V m p^2) for the quadric (m points, p unknowns), O(T) for cotan; parallel.
pub fn estimate(mesh: &TriMesh, opts: &Options) -> Result<Curvature> {
    Ok(estimate_reported(mesh, opts)?.0)
}

/// [`estimate`], also returning what the auto preset measured and chose (`None` unless
/// `opts.auto` applies: the quadric method with `auto` set).
pub fn estimate_reported(
    mesh: &TriMesh,
    opts: &Options,
) -> Result<(Curvature, Option<auto::AutoChoice>)> {
    opts.validate()?;
    let topo = Topology::build(mesh)?;
    // Normals computed per vertex inside the estimators: one pass less, 24 B/vertex less.
    estimate_with_reported(mesh, &topo, &[], opts)
}

/// [`estimate`] with topology and normals supplied by the caller (e.g. to reuse them across
/// several option sets). Requires both built from `mesh`; `normals` may be empty, in which
/// case each vertex normal is computed on the fly ([`crate::mesh::normals::vertex_normals`] gives the same
/// values, so results are identical either way).
pub fn estimate_with(
    mesh: &TriMesh,
    topo: &Topology,
    normals: &[[f64; 3]],
    opts: &Options,
) -> Result<Curvature> {
    Ok(estimate_with_reported(mesh, topo, normals, opts)?.0)
}

/// [`estimate_with`], also returning the auto preset's choice (see [`estimate_reported`]).
pub fn estimate_with_reported(
    mesh: &TriMesh,
    topo: &Topology,
    normals: &[[f64; 3]],
    opts: &Options,
) -> Result<(Curvature, Option<auto::AutoChoice>)> {
    opts.validate()?;
    if topo.vertex_count() != mesh.positions.len()
        || !(normals.is_empty() || normals.len() == mesh.positions.len())
    {
        bail!("topology/normals do not match the mesh's vertex count");
    }
    let pos = &mesh.positions;
    let mel = match opts.neighborhood {
        Neighborhood::RadiusEdges(_) => topo.mean_edge_length(pos),
        _ => 0.0,
    };
    let diag = match opts.neighborhood {
        Neighborhood::RadiusDiagonal(_) => mesh.bbox_diagonal(),
        _ => 0.0,
    };
    let params = opts.fit_params(mel, diag);
    let mut choice = None;
    let mut c = match (opts.method, &opts.auto) {
        (Method::Quadric, Some(a)) => {
            let (c, ch) = auto::estimate_auto(pos, topo, normals, opts, a);
            choice = Some(ch);
            c
        }
        (Method::Quadric, None) => {
            quadric::estimate_all(pos, topo, normals, &params, opts.principal)
        }
        (Method::Cotan, _) => cotan::estimate_all(pos, topo, normals, &params, opts.principal),
        (Method::Scale, _) => {
            let scale = match params.hood {
                quadric::Hood::Ball(r) => r,
                quadric::Hood::Rings(_) => bail!("the scale method needs a length, not rings"),
            };
            let p = scale::ScaleParams {
                scale,
                degree: opts.degree,
                directions: opts.principal,
            };
            scale::estimate_all(pos, topo, &p, opts.principal)
        }
    };
    let s = opts.smoothing;
    if s.iterations > 0 && choice.is_none() {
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
    Ok((c, choice))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{icosphere, relative_error, saddle};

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
            let c = estimate(&s.mesh, &p.options()).unwrap();
            let e = relative_error(&c.mean, &s);
            assert!(e < bound, "{p:?}: {e}");
            assert!(
                c.mean.iter().all(|&h| h > 0.0),
                "outward normals give H > 0"
            );
        }
        let c = estimate(
            &s.mesh,
            &Options {
                method: Method::Cotan,
                ..Options::default()
            },
        )
        .unwrap();
        assert!(relative_error(&c.mean, &s) < 0.02);
    }

    #[test]
    fn flat_patch_is_zero_and_options_are_checked() {
        let mut s = saddle(1.0, 8);
        s.mesh.positions.iter_mut().for_each(|p| p[2] = 0.0);
        let c = estimate(&s.mesh, &Options::default()).unwrap();
        assert!(c.mean.iter().all(|h| h.abs() < 1e-9));
        let bad = Options {
            degree: 7,
            ..Options::default()
        };
        assert!(estimate(&s.mesh, &bad).is_err());
        let bad = Options {
            neighborhood: Neighborhood::Radius(f64::NAN),
            ..Options::default()
        };
        assert!(estimate(&s.mesh, &bad).is_err());
        let mut m = s.mesh.clone();
        m.triangles.push([0, 1, 100_000]);
        let e = estimate(&m, &Options::default()).unwrap_err();
        assert!(e.to_string().contains("out of range"), "{e}");
    }

    #[test]
    fn normalisation_scales_by_the_returned_factor() {
        let s = icosphere(2, 2.0);
        let raw = estimate(&s.mesh, &Options::default()).unwrap();
        assert_eq!(raw.normalization_factor, 1.0);
        let bb = Options {
            normalize: Normalize::BBox,
            ..Options::default()
        };
        let c = estimate(&s.mesh, &bb).unwrap();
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
        let c = estimate(&s.mesh, &l).unwrap();
        assert_eq!(c.normalization_factor, 0.25);
        assert!(estimate(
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
        for opts in [
            Options::default(),
            Options {
                method: Method::Cotan,
                ..Options::default()
            },
        ] {
            let a = estimate(&s.mesh, &opts).unwrap();
            let b = estimate_with(&s.mesh, &topo, &normals, &opts).unwrap();
            assert_eq!(a, b);
        }
        assert!(estimate_with(&s.mesh, &topo, &normals[1..], &Options::default()).is_err());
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
