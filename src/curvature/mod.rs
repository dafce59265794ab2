//! Per-vertex mean curvature: options, presets and the one entry point [`estimate`].
//!
//! Sign convention (documented once, used everywhere): `H = (k1 + k2) / 2`, `k1 >= k2`,
//! positive where the surface is convex with respect to its outward normal; a sphere of
//! radius r with outward normals gives `H = +1/r`.

pub mod cotan;
pub mod quadric;
pub mod smooth;

/// Which estimator computes the raw per-vertex curvature.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Weighted least-squares height-function fit in a local frame (the seed paper's method).
    Quadric,
    /// Mixed-Voronoi cotangent Laplace-Beltrami (Meyer et al. 2003).
    Cotan,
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
    /// Polynomial degree of the quadric fit: 2 (quadric) or 3 (cubic jet).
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
    /// Also compute principal curvatures and directions (always computed by quadric).
    pub principal: bool,
}

/// Remembered combinations of options: fast, balanced (default), accurate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    Fast,
    #[default]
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
