//! Quadric (and cubic/quartic jet) height-function fits at one vertex: the default estimator.
//!
//! At each vertex: a local frame (t1, t2, n) from the vertex normal, neighbourhood points
//! centred on the vertex and scaled by the neighbourhood extent (so conditioning does not
//! depend on mesh units or offset), a weighted least-squares fit of the height
//! `z = a u^2 + b uv + c v^2 + d u + e v (+ cubic, quartic terms) (+ f)` by Householder QR in
//! f64 (never the normal equations; `curvature/householder.rs`), optionally a second fit in the
//! frame of the fitted normal, then mean and principal curvatures from the fitted surface's
//! shape operator at the vertex, linear terms included (`curvature/jet.rs`). Sign: H > 0 where
//! convex w.r.t. the normal. The loop over all vertices is [`estimate_all`] (`curvature/per_vertex.rs`).
//!
//! Fallback chain per vertex (recorded in [`Quality`]): requested degree -> degree 2 ->
//! isotropic paraboloid `z = a (u^2 + v^2)` -> H = 0. A model is skipped when it has fewer
//! points than unknowns ([`Fallback::TooFewPoints`]) or its condition estimate exceeds
//! [`MAX_CONDITION`] ([`Fallback::Degenerate`]).

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::householder::fill_and_solve;
use super::jet::{basis, frame, pca_normal, shape_operator, Jet, Model};
use super::{Fallback, Quality};
use crate::mesh::neighborhood::{k_ring, metric_ball, Scratch};
use crate::mesh::normals::vertex_normal;
use crate::mesh::topology::Topology;
use crate::mesh::{add, dot, normalized, scale, sub};

pub use super::per_vertex::estimate_all;

/// Fits whose estimated condition number (max/min |R_ii| of the QR factor, columns scaled to
/// the unit neighbourhood) exceeds this are rejected: with f64 rounding ~1e-16 it still
/// leaves ~1e-8 relative accuracy in the coefficients.
pub const MAX_CONDITION: f64 = 1e8;

pub use crate::mesh::neighborhood::MAX_POINTS;

/// Neighbourhood rule resolved to mesh units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hood {
    Rings(u32),
    Ball(f64),
}

/// Everything a per-vertex fit needs to know.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitParams {
    /// 2, 3 or 4.
    pub degree: u8,
    pub hood: Hood,
    /// Gaussian weights exp(-d^2 / (2 sigma^2)), sigma = `GAUSS_SIGMA` x neighbourhood extent.
    pub gaussian_weights: bool,
    pub refit: bool,
    /// Fit a constant term too (approximating instead of interpolating the vertex).
    pub offset: bool,
    /// Compute principal directions (otherwise `dir1`/`dir2` are left zero: saves the
    /// normalisations when only curvature values are wanted).
    pub directions: bool,
}

/// Gaussian sigma relative to the neighbourhood extent (farthest tangent-plane distance).
pub const GAUSS_SIGMA: f64 = 0.6;

/// Curvature at one vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VertexCurvature {
    pub mean: f64,
    pub k1: f64,
    pub k2: f64,
    pub dir1: [f64; 3],
    pub dir2: [f64; 3],
    pub quality: Quality,
}

impl VertexCurvature {
    /// The value for a vertex with nothing to fit.
    pub fn zero(points: u32, fallback: Fallback) -> Self {
        VertexCurvature {
            mean: 0.0,
            k1: 0.0,
            k2: 0.0,
            dir1: [0.0; 3],
            dir2: [0.0; 3],
            quality: Quality {
                points,
                condition: 0.0,
                fallback,
            },
        }
    }
}

/// Number of polynomial unknowns of a height fit (no constant term).
pub fn unknowns(degree: u8) -> usize {
    match degree {
        0..=2 => 5,
        3 => 9,
        _ => 14,
    }
}

/// Points (centre included) a neighbourhood should hold for a well-posed fit: the unknowns
/// plus the centre plus a margin of 3 against near-degenerate configurations.
pub fn min_points(p: &FitParams) -> usize {
    unknowns(p.degree) + usize::from(p.offset) + 1 + 3
}

/// Reusable per-thread buffers; allocation happens only when a neighbourhood is larger than
/// any seen before.
#[derive(Debug, Default)]
pub struct FitScratch {
    pub hood: Scratch,
    pub points: Vec<u32>,
    local: Vec<[f64; 4]>,
    rows6: Vec<[f64; 6]>,
    rows8: Vec<[f64; 8]>,
    rows12: Vec<[f64; 12]>,
    rows16: Vec<[f64; 16]>,
    h: Vec<f64>,
}

impl FitScratch {
    pub fn new() -> Self {
        FitScratch::default()
    }
}

pub(super) enum FitError {
    TooFewPoints,
    Degenerate,
}

/// One weighted least-squares fit of `model` in frame (t1, t2, n) at origin `o`.
/// `points[0]` is the centre; it is used as a data row only when `offset` is set (otherwise
/// the surface interpolates it by construction).
#[allow(clippy::too_many_arguments)]
fn fit_in_frame(
    positions: &[[f64; 3]],
    points: &[u32],
    o: [f64; 3],
    t1: [f64; 3],
    t2: [f64; 3],
    n: [f64; 3],
    model: Model,
    params: &FitParams,
    s: &mut FitScratch,
) -> Result<Jet, FitError> {
    let first = if params.offset { 0 } else { 1 };
    s.local.clear();
    let mut extent2: f64 = 0.0;
    for &i in &points[first..] {
        let q = sub(positions[i as usize], o);
        let (u, v, z) = (dot(q, t1), dot(q, t2), dot(q, n));
        let r2 = u * u + v * v;
        // Plain compare (inputs are finite): f64::max's NaN handling lengthens this chain.
        if r2 > extent2 {
            extent2 = r2;
        }
        let d2 = if params.gaussian_weights {
            dot(q, q)
        } else {
            0.0
        };
        s.local.push([u, v, z, d2]);
    }
    let mut row = [0.0f64; 16];
    let p = basis(model, 0.0, 0.0, &mut row[..]) + usize::from(params.offset);
    if s.local.len() < p {
        return Err(FitError::TooFewPoints);
    }
    if !(extent2 > 0.0) {
        return Err(FitError::Degenerate);
    }
    let inv = 1.0 / extent2.sqrt();
    let mut x = [0.0f64; 16];
    let local = &s.local;
    let cond = match p + 1 {
        0..=6 => fill_and_solve::<6>(local, inv, model, params, p, &mut s.rows6, &mut s.h, &mut x),
        7..=8 => fill_and_solve::<8>(local, inv, model, params, p, &mut s.rows8, &mut s.h, &mut x),
        9..=12 => fill_and_solve::<12>(
            local,
            inv,
            model,
            params,
            p,
            &mut s.rows12,
            &mut s.h,
            &mut x,
        ),
        _ => fill_and_solve::<16>(
            local,
            inv,
            model,
            params,
            p,
            &mut s.rows16,
            &mut s.h,
            &mut x,
        ),
    };
    if !cond.is_finite() {
        return Err(FitError::Degenerate);
    }
    Ok(model.jet(|k| x[k], inv, cond))
}

/// Fits the chain of models at one vertex given its neighbourhood (`points[0]` = centre)
/// and unit normal `n` (zero = undefined: a PCA normal is used and the vertex is marked
/// [`Fallback::Degenerate`]).
///
/// Returns finite values always. Cost: O(m p^2) for m points and p unknowns, twice with
/// refit; no allocation once `s` is warm.
pub fn fit_vertex(
    positions: &[[f64; 3]],
    points: &[u32],
    normal: [f64; 3],
    params: &FitParams,
    s: &mut FitScratch,
) -> VertexCurvature {
    let count = points.len() as u32;
    let points = &points[..points.len().min(MAX_POINTS)]; // already capped by the gatherers
    let o = positions[points[0] as usize];
    let mut fallback = Fallback::None;
    let n = match normalized(normal) {
        Some(n) => n,
        None => match pca_normal(positions, points) {
            Some(n) => {
                fallback = Fallback::Degenerate;
                n
            }
            None => return VertexCurvature::zero(count, Fallback::TooFewPoints),
        },
    };
    let models = Model::chain(params.degree);
    let (t1, t2) = frame(n);
    for (level, &model) in models.iter().enumerate() {
        match fit_in_frame(positions, points, o, t1, t2, n, model, params, s) {
            Ok(jet) => {
                let mut best = (jet, t1, t2, n);
                if params.refit && model != Model::Isotropic {
                    let j = &best.0;
                    let to_world = add(add(scale(t1, -j.fu), scale(t2, -j.fv)), n);
                    if let Some(n2) = normalized(to_world) {
                        let (u1, u2) = frame(n2);
                        if let Ok(j2) =
                            fit_in_frame(positions, points, o, u1, u2, n2, model, params, s)
                        {
                            best = (j2, u1, u2, n2);
                        }
                    }
                }
                let (h, k1, k2, d1, d2) =
                    shape_operator(params.directions, &best.0, best.1, best.2, best.3);
                if !(h.is_finite() && k1.is_finite() && k2.is_finite()) {
                    continue;
                }
                return VertexCurvature {
                    mean: h,
                    k1,
                    k2,
                    dir1: d1,
                    dir2: d2,
                    quality: Quality {
                        points: count,
                        condition: best.0.condition,
                        fallback,
                    },
                };
            }
            Err(e) => {
                if level == 0 || fallback == Fallback::None {
                    fallback = match e {
                        FitError::TooFewPoints => Fallback::TooFewPoints,
                        FitError::Degenerate => Fallback::Degenerate,
                    };
                }
            }
        }
    }
    VertexCurvature::zero(count, fallback)
}

/// Gathers the neighbourhood of `v` into `s.points` (centre first, topped up to
/// [`min_points`]).
pub fn gather(
    positions: &[[f64; 3]],
    topo: &Topology,
    v: usize,
    params: &FitParams,
    s: &mut FitScratch,
) {
    let min = min_points(params);
    match params.hood {
        Hood::Rings(k) => k_ring(topo, v, k, min, &mut s.hood, &mut s.points),
        Hood::Ball(r) => metric_ball(topo, positions, v, r, min, &mut s.hood, &mut s.points),
    }
}

/// Curvature at vertex `v`: isolated vertices get zeros with [`Fallback::Isolated`].
/// `normals` may be empty: the vertex normal is then computed on the fly
/// ([`vertex_normal`]), which saves a pass and 24 B per vertex.
pub fn curvature_at(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    v: usize,
    params: &FitParams,
    s: &mut FitScratch,
) -> VertexCurvature {
    if topo.is_isolated(v) {
        return VertexCurvature::zero(1, Fallback::Isolated);
    }
    gather(positions, topo, v, params, s);
    let points = std::mem::take(&mut s.points);
    let normal = match normals.get(v) {
        Some(&n) => n,
        None => vertex_normal(positions, topo, v),
    };
    let r = fit_vertex(positions, &points, normal, params, s);
    s.points = points;
    r
}
