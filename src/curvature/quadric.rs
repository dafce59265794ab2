//! Quadric (and cubic/quartic jet) height-function fits: the default estimator.
//!
//! At each vertex: a local frame (t1, t2, n) from the vertex normal, neighbourhood points
//! centred on the vertex and scaled by the neighbourhood extent (so conditioning does not
//! depend on mesh units or offset), a weighted least-squares fit of the height
//! `z = a u^2 + b uv + c v^2 + d u + e v (+ cubic, quartic terms) (+ f)` by Householder QR in
//! f64 (never the normal equations), optionally a second fit in the frame of the fitted
//! normal, then mean and principal curvatures from the fitted surface's shape operator at
//! the vertex, linear terms included. Sign: H > 0 where convex w.r.t. the normal.
//!
//! Fallback chain per vertex (recorded in [`Quality`]): requested degree -> degree 2 ->
//! isotropic paraboloid `z = a (u^2 + v^2)` -> H = 0. A model is skipped when it has fewer
//! points than unknowns ([`Fallback::TooFewPoints`]) or its condition estimate exceeds
//! [`MAX_CONDITION`] ([`Fallback::Degenerate`]).

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::batch::{self, Batch};
use super::{Fallback, Quality};
use crate::mesh::neighborhood::{k_ring, metric_ball, Scratch};
use crate::mesh::normals::vertex_normal;
use crate::mesh::topology::Topology;
use crate::mesh::{add, cross, dot, normalized, scale, sub, CHUNK};
use rayon::prelude::*;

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

/// Local orthonormal frame (t1, t2, n) around unit `n`; deterministic.
pub(super) fn frame(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let axis = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t1 = normalized(sub(axis, scale(n, dot(axis, n)))).unwrap_or([0.0, 0.0, 1.0]);
    (t1, cross(n, t1))
}

/// Least-squares plane normal of the points (smallest-eigenvalue eigenvector of their
/// covariance); used only when the vertex normal is undefined. Orientation is arbitrary.
fn pca_normal(positions: &[[f64; 3]], points: &[u32]) -> Option<[f64; 3]> {
    if points.len() < 3 {
        return None;
    }
    let o = positions[points[0] as usize];
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    let mut mean = nalgebra::Vector3::<f64>::zeros();
    for &i in points {
        let d = sub(positions[i as usize], o);
        mean += nalgebra::Vector3::from(d);
    }
    mean /= points.len() as f64;
    for &i in points {
        let d = nalgebra::Vector3::from(sub(positions[i as usize], o)) - mean;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let k = eig.eigenvalues.imin();
    let v = eig.eigenvectors.column(k);
    normalized([v[0], v[1], v[2]])
}

/// Height-function model: which monomials are fitted.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Model {
    /// Complete polynomial of this degree without constant term.
    Poly(u8),
    /// z = a (u^2 + v^2).
    Isotropic,
}

impl Model {
    /// The fallback chain of [`fit_vertex`] for a requested degree, first model first.
    pub(super) fn chain(degree: u8) -> &'static [Model] {
        match degree {
            0..=2 => &[Model::Poly(2), Model::Isotropic],
            3 => &[Model::Poly(3), Model::Poly(2), Model::Isotropic],
            _ => &[Model::Poly(4), Model::Poly(2), Model::Isotropic],
        }
    }

    /// The first model of [`Model::chain`].
    pub(super) fn first(degree: u8) -> Model {
        Model::chain(degree)[0]
    }

    /// Number of basis values (no constant term), as [`basis`] returns.
    pub(super) fn unknowns(self) -> usize {
        match self {
            Model::Isotropic => 1,
            Model::Poly(d) => unknowns(d),
        }
    }

    /// The jet of a solved fit: `x(k)` the k-th coefficient of the scaled fit, `inv` the
    /// inverse extent. Undoes the scaling: a coefficient of total order k scales by
    /// extent^(1 - k).
    #[inline]
    pub(super) fn jet(self, x: impl Fn(usize) -> f64, inv: f64, condition: f64) -> Jet {
        match self {
            Model::Isotropic => {
                let a = x(0) * inv;
                Jet {
                    fu: 0.0,
                    fv: 0.0,
                    fuu: 2.0 * a,
                    fuv: 0.0,
                    fvv: 2.0 * a,
                    condition,
                }
            }
            Model::Poly(_) => Jet {
                fu: x(0),
                fv: x(1),
                fuu: 2.0 * x(2) * inv,
                fuv: x(3) * inv,
                fvv: 2.0 * x(4) * inv,
                condition,
            },
        }
    }
}

/// Fills `row` with the basis values at (u, v); returns the count. Order: u, v, u^2, uv,
/// v^2, cubic, quartic. The constant (if any) is appended by the caller.
#[inline(always)]
pub(super) fn basis(model: Model, u: f64, v: f64, row: &mut [f64]) -> usize {
    match model {
        Model::Isotropic => {
            row[0] = u * u + v * v;
            1
        }
        Model::Poly(d) => {
            let (uu, uv, vv) = (u * u, u * v, v * v);
            row[..5].copy_from_slice(&[u, v, uu, uv, vv]);
            if d < 3 {
                return 5;
            }
            row[5..9].copy_from_slice(&[uu * u, uu * v, u * vv, vv * v]);
            if d < 4 {
                return 9;
            }
            row[9..14].copy_from_slice(&[uu * uu, uu * uv, uu * vv, uv * vv, vv * vv]);
            14
        }
    }
}

/// Result of one least-squares fit in a given frame (coefficients in mesh units).
pub(super) struct Jet {
    /// First derivatives f_u, f_v and second derivatives f_uu, f_uv, f_vv at the vertex.
    fu: f64,
    fv: f64,
    fuu: f64,
    fuv: f64,
    fvv: f64,
    condition: f64,
}

enum FitError {
    TooFewPoints,
    Degenerate,
}

/// Householder QR least squares on `rows` (m rows of width W; columns `0..p` the design
/// matrix, column `p` the right-hand side, the rest zero). Writes the solution into `x[..p]`
/// and returns the condition estimate max|R_ii| / min|R_ii| (infinite when rank-deficient or
/// above [`MAX_CONDITION`]). `h` is a reusable work vector (grown to m).
///
/// Reflections are applied to whole fixed-width rows, so the inner loops are branch-free
/// W-wide multiply-adds the compiler vectorises; entries below the diagonal are left as
/// garbage that is never read again.
#[inline(always)]
pub(super) fn householder_solve<const W: usize>(
    rows: &mut [[f64; W]],
    p: usize,
    h: &mut Vec<f64>,
    x: &mut [f64; 16],
) -> f64 {
    let m = rows.len();
    let mut rmax: f64 = 0.0;
    let mut rmin = f64::INFINITY;
    if h.len() < m {
        h.resize(m, 0.0);
    }
    // Squared norm of column k below the diagonal; the update loop of step k computes the
    // one for column k + 1 on the way, saving a pass over the rows.
    let mut norm2: f64 = rows.iter().map(|r| r[0] * r[0]).sum();
    // Iterators over `k..m` (not indices): the same operations in the same order, without a
    // bounds check per element.
    let h = &mut h[..m];
    for k in 0..p.min(W) {
        for (hi, r) in h[k..].iter_mut().zip(&rows[k..]) {
            *hi = r[k];
        }
        let norm = norm2.sqrt();
        if !(norm > 0.0) {
            return f64::INFINITY;
        }
        let x0 = h[k];
        let alpha = if x0 > 0.0 { -norm } else { norm };
        // v = x - alpha e1, |v|^2 = 2 norm (norm + |x0|).
        h[k] -= alpha;
        let inv_vnorm2 = 1.0 / (2.0 * norm * (norm + x0.abs()));
        let mut acc = [0.0f64; W];
        for (&hi, r) in h[k..].iter().zip(&rows[k..]) {
            for j in 0..W {
                acc[j] += hi * r[j];
            }
        }
        for a in acc.iter_mut() {
            *a *= 2.0 * inv_vnorm2;
        }
        let next = (k + 1).min(W - 1);
        let mut next2 = 0.0;
        let (pivot, below) = rows[k..].split_at_mut(1);
        {
            let (hi, r) = (h[k], &mut pivot[0]);
            for j in 0..W {
                r[j] -= hi * acc[j];
            }
        }
        for (&hi, r) in h[k + 1..].iter().zip(below.iter_mut()) {
            for j in 0..W {
                r[j] -= hi * acc[j];
            }
            next2 += r[next] * r[next];
        }
        norm2 = next2;
        rows[k][k] = alpha;
        rmax = rmax.max(norm);
        rmin = rmin.min(norm);
    }
    let cond = rmax / rmin;
    if !(cond <= MAX_CONDITION) {
        return f64::INFINITY;
    }
    for k in (0..p).rev() {
        let mut s = rows[k][p];
        for j in k + 1..p {
            s -= rows[k][j] * x[j];
        }
        x[k] = s / rows[k][k];
    }
    cond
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

/// Builds the scaled, weighted design rows (width W) from local coordinates and solves.
///
/// Dispatches to an AVX2 build of the same code when the CPU has it (twice the SIMD width
/// for the row updates). Results are bit-identical either way: the operations and their
/// order are the same, only the vector width differs, and FMA contraction is not enabled.
#[allow(clippy::too_many_arguments)]
fn fill_and_solve<const W: usize>(
    local: &[[f64; 4]],
    inv: f64,
    model: Model,
    params: &FitParams,
    p: usize,
    rows: &mut Vec<[f64; W]>,
    h: &mut Vec<f64>,
    x: &mut [f64; 16],
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { fill_and_solve_avx2::<W>(local, inv, model, params, p, rows, h, x) };
        }
    }
    fill_and_solve_impl::<W>(local, inv, model, params, p, rows, h, x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn fill_and_solve_avx2<const W: usize>(
    local: &[[f64; 4]],
    inv: f64,
    model: Model,
    params: &FitParams,
    p: usize,
    rows: &mut Vec<[f64; W]>,
    h: &mut Vec<f64>,
    x: &mut [f64; 16],
) -> f64 {
    fill_and_solve_impl::<W>(local, inv, model, params, p, rows, h, x)
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn fill_and_solve_impl<const W: usize>(
    local: &[[f64; 4]],
    inv: f64,
    model: Model,
    params: &FitParams,
    p: usize,
    rows: &mut Vec<[f64; W]>,
    h: &mut Vec<f64>,
    x: &mut [f64; 16],
) -> f64 {
    let inv_2sigma2 = 1.0 / (2.0 * GAUSS_SIGMA * GAUSS_SIGMA);
    // Rows are written in place (assembling on the stack and copying stalls on
    // store-to-load forwarding); resize once instead of pushing per row.
    rows.clear();
    rows.resize(local.len(), [0.0f64; W]);
    for (r, l) in rows.iter_mut().zip(local) {
        let (u, v, z) = (l[0] * inv, l[1] * inv, l[2] * inv);
        let mut q = basis(model, u, v, &mut r[..]);
        if params.offset {
            r[q] = 1.0;
            q += 1;
        }
        r[q] = z;
        if params.gaussian_weights {
            // sqrt of exp(-d^2 / (2 sigma^2)), d the 3-D distance relative to the extent.
            let w = (-(l[3] * inv * inv) * (0.5 * inv_2sigma2)).exp();
            for e in r[..=q].iter_mut() {
                *e *= w;
            }
        }
    }
    householder_solve::<W>(rows, p, h, x)
}

/// Mean and principal curvatures of the graph z = f(u, v) at the origin, world directions.
pub(super) fn shape_operator(
    directions: bool,
    j: &Jet,
    t1: [f64; 3],
    t2: [f64; 3],
    n: [f64; 3],
) -> (f64, f64, f64, [f64; 3], [f64; 3]) {
    let (d, e) = (j.fu, j.fv);
    let (ee, ff, gg) = (1.0 + d * d, d * e, 1.0 + e * e);
    let w2 = 1.0 + d * d + e * e;
    // One division for all of them (this runs once per vertex on the hot path).
    let inv_w = 1.0 / w2.sqrt();
    let (l, m, nn) = (j.fuu * inv_w, j.fuv * inv_w, j.fvv * inv_w);
    // S = -I^{-1} II (our sign: positive where the surface bends away from +n).
    let k = -(inv_w * inv_w);
    let s00 = k * (gg * l - ff * m);
    let s01 = k * (gg * m - ff * nn);
    let s10 = k * (ee * m - ff * l);
    let s11 = k * (ee * nn - ff * m);
    let h = 0.5 * (s00 + s11);
    let det = s00 * s11 - s01 * s10;
    let disc = (h * h - det).max(0.0).sqrt();
    let (k1, k2) = (h + disc, h - disc);
    if !directions {
        return (h, k1, k2, [0.0; 3], [0.0; 3]);
    }
    let x_a = [s01, k1 - s00];
    let x_b = [k1 - s11, s10];
    let na = x_a[0] * x_a[0] + x_a[1] * x_a[1];
    let nb = x_b[0] * x_b[0] + x_b[1] * x_b[1];
    let x = if na.max(nb) <= 1e-24 * (k1 * k1 + k2 * k2) || na.max(nb) == 0.0 {
        [1.0, 0.0] // umbilic: any tangent direction
    } else if na >= nb {
        x_a
    } else {
        x_b
    };
    // Tangent x_u = (1, 0, d), x_v = (0, 1, e) in the local frame.
    let tl = [x[0], x[1], x[0] * d + x[1] * e];
    let to_world = |v: [f64; 3]| add(add(scale(t1, v[0]), scale(t2, v[1])), scale(n, v[2]));
    let dir1 = normalized(to_world(tl)).unwrap_or(t1);
    let nf = normalized(to_world([-d, -e, 1.0])).unwrap_or(n);
    let dir2 = normalized(cross(nf, dir1)).unwrap_or(t2);
    (h, k1, k2, dir1, dir2)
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

/// The curvature of the `len` vertices from `start`, each handed to
/// `out(offset from start, result)`; the results are [`curvature_at`]'s to the bit, in any
/// order. Vertices are fitted [`batch::LANES`] at a time by [`Batch`] when [`batch::supports`] the
/// parameters, else one by one. Cost: O(len m p^2); one scratch set per call.
fn estimate_chunk(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    params: &FitParams,
    start: usize,
    len: usize,
    out: &mut impl FnMut(usize, VertexCurvature),
) {
    let mut s = FitScratch::new();
    if !batch::supports(params) {
        for k in 0..len {
            out(
                k,
                curvature_at(positions, topo, normals, start + k, params, &mut s),
            );
        }
        return;
    }
    let mut b = Batch::new();
    for k in 0..len {
        let v = start + k;
        if topo.is_isolated(v) {
            out(k, VertexCurvature::zero(1, Fallback::Isolated));
            continue;
        }
        gather(positions, topo, v, params, &mut s);
        let normal = match normals.get(v) {
            Some(&n) => n,
            None => vertex_normal(positions, topo, v),
        };
        if b.push(k, normal, &mut s.points) {
            b.flush(positions, params, &mut s, out);
        }
    }
    b.flush(positions, params, &mut s, out);
}

/// (k1, k2), dir1, dir2 of one vertex.
type Principal = ([f64; 2], [f64; 3], [f64; 3]);

/// Vertices per work chunk of [`estimate_all`]: [`CHUNK`], or fewer on small meshes so that
/// there are at least 32 chunks to share between the threads (10k vertices made 5 chunks of
/// 2048: one thread fitted 3 of them). Each vertex's result does not depend on its chunk, so
/// this changes no value. A multiple of [`batch::LANES`], at least 256.
fn fit_chunk(n: usize) -> usize {
    (n / 32).clamp(256, CHUNK) / batch::LANES * batch::LANES
}

/// Per-vertex mean curvature and quality for all vertices; principal curvatures and
/// directions too when `principal`.
///
/// Requires `topo` built from `positions`, and `normals` from them too or empty (computed on
/// the fly). Deterministic and independent of the thread count (each vertex is a pure function of the mesh). Cost: O(V m p^2), parallel;
/// memory: the outputs plus one [`FitScratch`] per work chunk.
pub fn estimate_all(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    params: &FitParams,
    principal: bool,
) -> super::Curvature {
    let n = topo.vertex_count();
    per_vertex(n, fit_chunk(n), principal, |start, slots| {
        let len = slots.len();
        estimate_chunk(positions, topo, normals, params, start, len, &mut |k, r| {
            slots.set(k, r)
        });
    })
}

/// One work chunk's output slots of [`per_vertex`]: mean, quality and (when principal
/// curvatures are wanted) k1, k2 and directions of vertices `start..start + len`.
pub(super) struct Slots<'a> {
    mean: &'a mut [f64],
    quality: &'a mut [Quality],
    principal: &'a mut [Principal],
}

impl Slots<'_> {
    /// Vertices in this chunk.
    pub(super) fn len(&self) -> usize {
        self.mean.len()
    }

    /// Stores the result of the chunk's `k`-th vertex.
    #[inline(always)]
    pub(super) fn set(&mut self, k: usize, r: VertexCurvature) {
        self.mean[k] = r.mean;
        self.quality[k] = r.quality;
        if !self.principal.is_empty() {
            self.principal[k] = ([r.k1, r.k2], r.dir1, r.dir2);
        }
    }
}

/// The per-vertex loop shared by the fitted estimators ([`estimate_all`], `auto`'s per-vertex
/// balls): `fit(start, slots)` fills the slots of vertices `start..start + slots.len()`, over
/// fixed chunks of `chunk` vertices in parallel, and the results become a [`super::Curvature`]
/// (k1, k2 and directions only when `principal`). Deterministic whatever the thread count as
/// long as each vertex's result depends on the mesh alone. Cost: the outputs, plus 56 B per
/// vertex transient with `principal`.
pub(super) fn per_vertex(
    n: usize,
    chunk: usize,
    principal: bool,
    fit: impl Fn(usize, &mut Slots) + Sync,
) -> super::Curvature {
    let mut mean = vec![0.0; n];
    let mut quality = vec![Quality::UNSET; n];
    let mut prin: Vec<Principal> = if principal {
        vec![([0.0; 2], [0.0; 3], [0.0; 3]); n]
    } else {
        Vec::new()
    };
    let pchunk = if principal { chunk } else { 1 };
    let mut prin_chunks: Vec<&mut [Principal]> = prin.chunks_mut(pchunk).collect();
    prin_chunks.resize_with(n.div_ceil(chunk), Default::default);
    mean.par_chunks_mut(chunk)
        .zip(quality.par_chunks_mut(chunk))
        .zip(prin_chunks.into_par_iter())
        .enumerate()
        .for_each(|(c, ((mean, quality), principal))| {
            let mut slots = Slots {
                mean,
                quality,
                principal,
            };
            fit(c * chunk, &mut slots);
        });
    let (mut k1, mut k2, mut dir1, mut dir2) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    if principal {
        k1 = prin.iter().map(|p| p.0[0]).collect();
        k2 = prin.iter().map(|p| p.0[1]).collect();
        dir1 = prin.iter().map(|p| p.1).collect();
        dir2 = prin.iter().map(|p| p.2).collect();
    }
    super::Curvature {
        mean,
        k1,
        k2,
        dir1,
        dir2,
        quality,
        normalization_factor: 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{self, Sampling};
    use crate::mesh::TriMesh;

    /// Meshes with every hard case of a fit: boundaries, high-valence poles, irregular and
    /// graded triangulations, far-offset f32 positions, slivers, an isolated vertex, a flipped
    /// triangle, a lone triangle (too few points).
    fn meshes() -> Vec<TriMesh> {
        let mut out = vec![
            shapes::geodesic_sphere(6, 1.0).mesh,
            shapes::random_sphere(800, 2.0, Sampling::Graded, 3)
                .unwrap()
                .mesh,
            shapes::saddle(1.0, 12).mesh,
            shapes::cylinder(0.5, 3.0, 24, 4).mesh,
            shapes::uv_sphere(96, 12, 1.0).mesh,
            shapes::offset_to_f32(&shapes::torus(1.0, 0.3, 40, 16), [1e4, -2e4, 3e3]).mesh,
        ];
        let mut noisy = shapes::geodesic_sphere(5, 1.0);
        shapes::add_normal_noise(&mut noisy, 0.3, 5);
        out.push(noisy.mesh);
        // A sliver strip, a flipped triangle, a lone triangle and an isolated vertex.
        let mut p = Vec::new();
        let mut t = Vec::new();
        for i in 0..30u32 {
            p.push([i as f64, 0.0, 0.0]);
            p.push([i as f64 + 0.5, 1e-7 * (i as f64).sin(), 1e-9 * i as f64]);
        }
        for i in 0..29u32 {
            let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
            t.push([a, c, b]);
            t.push(if i == 10 { [b, d, c] } else { [b, c, d] });
        }
        let n = p.len() as u32;
        p.extend([
            [5.0, 5.0, 5.0],
            [6.0, 5.0, 5.0],
            [5.0, 6.0, 5.2],
            [9.0, 9.0, 9.0],
        ]);
        t.push([n, n + 1, n + 2]);
        out.push(TriMesh::new(p, t));
        out
    }

    #[test]
    fn estimate_all_equals_the_scalar_curvature_at_to_the_bit() {
        let params = |degree, hood, gaussian_weights, offset, directions| FitParams {
            degree,
            hood,
            gaussian_weights,
            refit: false,
            offset,
            directions,
        };
        let sets = [
            params(2, Hood::Rings(2), false, false, false),
            params(2, Hood::Rings(1), false, true, true),
            params(3, Hood::Rings(3), true, false, false),
            params(4, Hood::Rings(3), true, true, true),
            params(2, Hood::Ball(0.3), false, false, true),
        ];
        for (k, mesh) in meshes().iter().enumerate() {
            let topo = Topology::build(mesh).unwrap();
            for p in &sets {
                let c = estimate_all(&mesh.positions, &topo, &[], p, p.directions);
                let mut s = FitScratch::new();
                for v in 0..mesh.positions.len() {
                    let want = curvature_at(&mesh.positions, &topo, &[], v, p, &mut s);
                    let (got, exp) = (
                        (c.mean[v].to_bits(), c.quality[v]),
                        (want.mean.to_bits(), want.quality),
                    );
                    assert_eq!(got.0, exp.0, "mesh {k} {p:?} vertex {v}");
                    assert_eq!(
                        got.1.condition.to_bits(),
                        exp.1.condition.to_bits(),
                        "mesh {k} {p:?} vertex {v}"
                    );
                    assert_eq!(got.1.points, exp.1.points);
                    assert_eq!(got.1.fallback, exp.1.fallback);
                    if p.directions {
                        let b = |x: &[f64]| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
                        assert_eq!(b(&[c.k1[v], c.k2[v]]), b(&[want.k1, want.k2]));
                        assert_eq!(b(&c.dir1[v]), b(&want.dir1));
                        assert_eq!(b(&c.dir2[v]), b(&want.dir2));
                    }
                }
            }
        }
    }
}
