//! The estimator options as types that hold only valid combinations: the method carries its
//! own settings ([`Method::Auto`] its overrides, [`Method::Quadric`] its fit and smoothing,
//! [`Method::Cotan`] the fit its fallback vertices take and smoothing); only float ranges are
//! left to [`Options::validate`]. The presets are named option sets ([`Preset`]).

use super::auto::AutoOverrides;
use super::quadric;
use crate::{bail, Result};
use serde::{Deserialize, Serialize};
use std::num::NonZeroU32;

/// Polynomial degree of the height-function fit (recorded as the number).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
#[serde(into = "u8", try_from = "u8")]
pub enum Degree {
    /// The quadric `z = a u^2 + b uv + c v^2 + d u + e v` (the seed paper's fit).
    #[default]
    Two = 2,
    /// Cubic jet.
    Three = 3,
    /// Quartic jet (the `accurate` preset).
    Four = 4,
}

impl Degree {
    /// The degree as a number.
    pub const fn get(self) -> u8 {
        self as u8
    }
}

impl From<Degree> for u8 {
    fn from(d: Degree) -> u8 {
        d.get()
    }
}

impl TryFrom<u8> for Degree {
    type Error = crate::Error;
    fn try_from(d: u8) -> Result<Degree> {
        match d {
            2 => Ok(Degree::Two),
            3 => Ok(Degree::Three),
            4 => Ok(Degree::Four),
            _ => bail!("curvature degree must be 2, 3 or 4, got {d}"),
        }
    }
}

impl std::fmt::Display for Degree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.get())
    }
}

/// The neighbourhood a quadric fit uses around each vertex (recorded as `{"rings": k}`,
/// `{"radius": r}`, `{"radius_edges": x}` or `{"radius_diagonal": x}`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Neighborhood {
    /// All vertices within `k >= 1` edge hops.
    Rings(NonZeroU32),
    /// Metric ball grown over mesh edges, radius in mesh units.
    Radius(f64),
    /// Metric ball with radius as a multiple of the mean edge length.
    RadiusEdges(f64),
    /// Metric ball with radius as a fraction of the mesh's bounding-box diagonal (the
    /// lighting calibration's curvature scale: the same relative size on any mesh).
    RadiusDiagonal(f64),
}

impl Neighborhood {
    /// The `k`-ring; `None` for `k = 0`.
    pub const fn rings(k: u32) -> Option<Neighborhood> {
        match NonZeroU32::new(k) {
            Some(k) => Some(Neighborhood::Rings(k)),
            None => None,
        }
    }

    /// The 2-ring (the presets' and the seed paper's neighbourhood).
    pub const TWO_RINGS: Neighborhood = Neighborhood::Rings(NonZeroU32::new(2).unwrap());
}

/// Field smoothing applied after estimation (recorded as `{iterations, step, robust}`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Smoothing {
    /// Iterations of area-weighted Laplacian smoothing (0 = off).
    pub iterations: u32,
    /// Step size in (0, 1].
    pub step: f64,
    /// Outlier-rejecting variant (neighbour median / MAD based).
    pub robust: bool,
}

impl Smoothing {
    /// No smoothing (the step is the one `iterations` would use).
    pub const OFF: Smoothing = Smoothing {
        iterations: 0,
        step: 0.5,
        robust: false,
    };

    /// `iterations` plain steps of 0.5.
    pub const fn steps(iterations: u32) -> Smoothing {
        Smoothing {
            iterations,
            ..Smoothing::OFF
        }
    }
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

/// A weighted least-squares height-function fit (see [`quadric`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadricFit {
    /// Polynomial degree of the height function.
    pub degree: Degree,
    /// The vertices each fit uses.
    pub neighborhood: Neighborhood,
    /// Gaussian distance weights in the fit.
    pub gaussian_weights: bool,
    /// Re-fit in the frame of the first fit's normal.
    pub refit: bool,
    /// Fit a constant term too, so the fitted surface approximates rather than interpolates
    /// the vertex itself; reduces the effect of noise on the vertex's own position.
    pub offset: bool,
}

impl QuadricFit {
    /// Degree 2 on the 2-ring, unweighted, through the vertex: the seed paper's fit (and
    /// libigl's), the `fast` preset's.
    pub const FAST: QuadricFit = QuadricFit {
        degree: Degree::Two,
        neighborhood: Neighborhood::TWO_RINGS,
        gaussian_weights: false,
        refit: false,
        offset: false,
    };

    /// The per-vertex fit parameters, with ball radii resolved to mesh units (`RadiusEdges`
    /// by the mean edge length, `RadiusDiagonal` by the bounding-box diagonal); `directions`:
    /// also compute principal directions.
    pub fn params(
        &self,
        mean_edge_length: f64,
        diagonal: f64,
        directions: bool,
    ) -> quadric::FitParams {
        let hood = match self.neighborhood {
            Neighborhood::Rings(k) => quadric::Hood::Rings(k.get()),
            Neighborhood::Radius(r) => quadric::Hood::Ball(r),
            Neighborhood::RadiusEdges(x) => quadric::Hood::Ball(x * mean_edge_length),
            Neighborhood::RadiusDiagonal(x) => quadric::Hood::Ball(x * diagonal),
        };
        quadric::FitParams {
            degree: self.degree.get(),
            hood,
            gaussian_weights: self.gaussian_weights,
            refit: self.refit,
            offset: self.offset,
            directions,
        }
    }
}

/// [`Method::Quadric`]: the fit at every vertex, then smoothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadricOptions {
    /// The fit run at every vertex.
    pub fit: QuadricFit,
    /// Smoothing of the estimated field.
    pub smoothing: Smoothing,
}

/// [`Method::Cotan`]: the cotan formula, the quadric fit at vertices it has no valid
/// one-ring for (boundary, non-manifold, zero-area), then smoothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CotanOptions {
    /// The fit at vertices without a valid one-ring.
    pub fallback: QuadricFit,
    /// Smoothing of the estimated field.
    pub smoothing: Smoothing,
}

/// The length scale of [`Method::Scale`] (`--scale LEN`, `--scale Xd` or `--scale auto`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScaleLength {
    /// In mesh units (world units after `--space world`'s scaling).
    Units(f64),
    /// A fraction of the mesh's bounding-box diagonal (the same relative size on any mesh).
    Diagonal(f64),
    /// Chosen from the data, per welded mesh ([`super::scale_auto`]); the estimate reports
    /// the length it chose.
    Auto,
}

impl ScaleLength {
    /// The length in mesh units on a mesh of bounding-box diagonal `diagonal`; `None` for
    /// [`ScaleLength::Auto`], whose length only the mesh's data decide.
    pub fn resolve(self, diagonal: f64) -> Option<f64> {
        match self {
            ScaleLength::Units(l) => Some(l),
            ScaleLength::Diagonal(x) => Some(x * diagonal),
            ScaleLength::Auto => None,
        }
    }

    /// The neighbourhood of the same radius (the record's and bench ids' flat form); for
    /// [`ScaleLength::Auto`] the smallest ball it may choose, in mean edges (the chosen length
    /// is recorded beside it).
    pub fn neighborhood(self) -> Neighborhood {
        match self {
            ScaleLength::Units(l) => Neighborhood::Radius(l),
            ScaleLength::Diagonal(x) => Neighborhood::RadiusDiagonal(x),
            ScaleLength::Auto => Neighborhood::RadiusEdges(super::scale_auto::FLOOR_EDGES),
        }
    }
}

/// [`Method::Scale`]: the Gaussian- and area-weighted fit at one length scale
/// ([`super::scale`]); weights, offset and the ball come from the scale, no smoothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleOptions {
    /// The length scale: in bake units, or a fraction of the bounding-box diagonal.
    pub length: ScaleLength,
    /// Degree of the fitted height function (2 by default; 4 has less bias, more noise).
    pub degree: Degree,
}

/// Which estimator computes the raw per-vertex curvature, with its own settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Measures the mesh and chooses neighbourhood, degree and smoothing ([`super::auto`]);
    /// the overrides fix single aspects.
    Auto(AutoOverrides),
    /// Weighted least-squares height-function fit in a local frame (the seed paper's method).
    Quadric(QuadricOptions),
    /// Mixed-Voronoi cotangent Laplace-Beltrami (Meyer et al. 2003).
    Cotan(CotanOptions),
    /// Curvature of the surface at one length scale, the same on every tessellation of it.
    Scale(ScaleOptions),
}

/// The estimator family a [`Method`] runs, as spelled by `--method` and recorded
/// (`quadric`, `cotan`; `scale` is recorded, set by `--scale`): auto is a chooser of
/// quadric fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimator {
    /// Height-function fits ([`Method::Quadric`], and what [`Method::Auto`] chooses).
    Quadric,
    /// The cotangent Laplace-Beltrami formula ([`Method::Cotan`]).
    Cotan,
    /// The fit at one length scale ([`Method::Scale`]).
    Scale,
}

/// What a [`Method`] runs in flat form (the `extras.curvbake.options` record, bench ids):
/// auto's overrides over the `fast` fit (the fit auto starts from), cotan's fallback fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodSummary {
    /// The estimator family.
    pub estimator: Estimator,
    /// The quadric fit it runs (cotan: at its fallback vertices).
    pub fit: QuadricFit,
    /// Smoothing of the estimated field.
    pub smoothing: Smoothing,
}

impl Method {
    /// The estimator family (auto: quadric).
    pub fn estimator(&self) -> Estimator {
        match self {
            Method::Auto(_) | Method::Quadric(_) => Estimator::Quadric,
            Method::Cotan(_) => Estimator::Cotan,
            Method::Scale(_) => Estimator::Scale,
        }
    }

    /// The flat form of this method (see [`MethodSummary`]).
    pub fn summary(&self) -> MethodSummary {
        let estimator = self.estimator();
        let (fit, smoothing) = match *self {
            Method::Auto(a) => (
                QuadricFit {
                    degree: a.degree.unwrap_or(Degree::Two),
                    neighborhood: a.neighborhood.unwrap_or(Neighborhood::TWO_RINGS),
                    ..QuadricFit::FAST
                },
                Smoothing::steps(a.smoothing.unwrap_or(0)),
            ),
            Method::Quadric(q) => (q.fit, q.smoothing),
            Method::Cotan(c) => (c.fallback, c.smoothing),
            Method::Scale(s) => (
                QuadricFit {
                    degree: s.degree,
                    neighborhood: s.length.neighborhood(),
                    gaussian_weights: true,
                    refit: false,
                    offset: true,
                },
                Smoothing::OFF,
            ),
        };
        MethodSummary {
            estimator,
            fit,
            smoothing,
        }
    }

    /// This method run by estimator `e`: `Cotan` takes the fit of this method's flat form
    /// for its fallback vertices (and its smoothing), `Quadric` keeps `Auto` and `Quadric`
    /// as they are and turns `Cotan` into its fallback fit. `Scale` needs a length no other
    /// method holds: this method is returned as it is (build [`Method::Scale`] directly).
    pub fn with_estimator(self, e: Estimator) -> Method {
        let MethodSummary { fit, smoothing, .. } = self.summary();
        match (e, self) {
            (Estimator::Scale, m) => m,
            (Estimator::Quadric, Method::Cotan(_)) => {
                Method::Quadric(QuadricOptions { fit, smoothing })
            }
            (Estimator::Quadric, m) => m,
            (Estimator::Cotan, _) => Method::Cotan(CotanOptions {
                fallback: fit,
                smoothing,
            }),
        }
    }

    /// The same aspects fixed as this method's: `Quadric` and `Cotan` replace their fit's
    /// neighbourhood and degree and their smoothing iterations, `Auto` records them as
    /// overrides (auto chooses the rest); `Scale` takes the degree only (its ball and
    /// weights come from its length). The CLI flags and the calibrated bake use it.
    pub fn with_fixed(
        self,
        neighborhood: Option<Neighborhood>,
        degree: Option<Degree>,
        smoothing: Option<u32>,
    ) -> Method {
        let fix = |fit: QuadricFit, s: Smoothing| {
            (
                QuadricFit {
                    neighborhood: neighborhood.unwrap_or(fit.neighborhood),
                    degree: degree.unwrap_or(fit.degree),
                    ..fit
                },
                Smoothing {
                    iterations: smoothing.unwrap_or(s.iterations),
                    ..s
                },
            )
        };
        match self {
            Method::Auto(a) => Method::Auto(AutoOverrides {
                neighborhood: neighborhood.or(a.neighborhood),
                degree: degree.or(a.degree),
                smoothing: smoothing.or(a.smoothing),
            }),
            Method::Quadric(q) => {
                let (fit, smoothing) = fix(q.fit, q.smoothing);
                Method::Quadric(QuadricOptions { fit, smoothing })
            }
            Method::Cotan(c) => {
                let (fallback, smoothing) = fix(c.fallback, c.smoothing);
                Method::Cotan(CotanOptions {
                    fallback,
                    smoothing,
                })
            }
            Method::Scale(s) => Method::Scale(ScaleOptions {
                degree: degree.unwrap_or(s.degree),
                ..s
            }),
        }
    }
}

/// All estimator options. Build from a [`Preset`] and override fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The estimator and its settings.
    pub method: Method,
    /// Clamp values to [p, 100 - p] robust percentiles (e.g. Some(1.0)).
    pub clamp_percentile: Option<f64>,
    /// How the stored values are scaled.
    pub normalize: Normalize,
    /// Also return principal curvatures k1 >= k2 (every method) and directions (quadric
    /// fits, and cotan's fallback vertices). The quadric fit computes them anyway; this
    /// controls whether they are stored (64 B per vertex).
    pub principal: bool,
}

/// Remembered combinations of options: auto (default), fast, balanced, accurate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    /// Measures the mesh and chooses (see [`super::auto`]).
    #[default]
    Auto,
    /// The seed paper's fit ([`QuadricFit::FAST`]) without smoothing.
    Fast,
    /// The `Fast` fit followed by Laplacian smoothing, for noisy or coarse meshes.
    Balanced,
    /// A Gaussian-weighted quartic jet on the 3-ring, for clean meshes.
    Accurate,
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
    /// - `Auto` (default): measures the mesh and chooses ([`super::auto`]).
    /// - `Fast`: [`QuadricFit::FAST`], no smoothing; the fastest fit, but a 2-ring is too
    ///   small to average noise out.
    /// - `Balanced`: the `Fast` fit followed by 15 plain area-weighted Laplacian smoothing
    ///   steps (step 0.5), for scanned, noisy or coarse meshes; about 1.25x `Fast`.
    /// - `Accurate`: degree-4 jet on the 3-ring, Gaussian weights, for clean (CAD, procedural,
    ///   subdivided) meshes; it amplifies noise.
    ///
    /// All presets: no clamping, `Normalize::None`, no principal output. The measurements
    /// behind the choice (and the candidates left out) are in `bench/results/presets.md`.
    pub fn from_preset(preset: Preset) -> Options {
        let quadric = |fit, smoothing| Method::Quadric(QuadricOptions { fit, smoothing });
        let method = match preset {
            Preset::Auto => Method::Auto(AutoOverrides::default()),
            Preset::Fast => quadric(QuadricFit::FAST, Smoothing::OFF),
            Preset::Balanced => quadric(QuadricFit::FAST, Smoothing::steps(15)),
            Preset::Accurate => quadric(
                QuadricFit {
                    degree: Degree::Four,
                    neighborhood: Neighborhood::Rings(NonZeroU32::new(3).unwrap()),
                    gaussian_weights: true,
                    ..QuadricFit::FAST
                },
                Smoothing::OFF,
            ),
        };
        Options {
            method,
            clamp_percentile: None,
            normalize: Normalize::None,
            principal: false,
        }
    }

    /// [`Method::Cotan`] with the `fast` fit at its fallback vertices and no smoothing.
    pub fn cotan() -> Options {
        Options {
            method: Method::Cotan(CotanOptions {
                fallback: QuadricFit::FAST,
                smoothing: Smoothing::OFF,
            }),
            ..Options::from_preset(Preset::Fast)
        }
    }

    /// Checks the float ranges (everything else the types hold); returns a message naming
    /// the bad option.
    pub fn validate(&self) -> Result<()> {
        let MethodSummary { fit, smoothing, .. } = self.method.summary();
        match fit.neighborhood {
            Neighborhood::Radius(r)
            | Neighborhood::RadiusEdges(r)
            | Neighborhood::RadiusDiagonal(r)
                if !(r.is_finite() && r > 0.0) =>
            {
                bail!("neighbourhood radius must be finite and > 0, got {r}")
            }
            _ => {}
        }
        let s = smoothing;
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
