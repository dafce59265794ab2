//! `--preset auto`: measure the mesh, then choose the neighbourhood, fit degree and smoothing.
//!
//! 1. **Local sampling.** Per vertex: the mean, longest and shortest incident edge. A mesh
//!    whose median longest/shortest ratio exceeds [`ANISOTROPIC`] is anisotropic.
//! 2. **Noise.** On a fixed, evenly strided subsample of vertices, a quartic height function
//!    with a constant term is fitted (Householder QR) in a metric ball of 2.5 mean edges;
//!    `sqrt(RSS / (m - 15))` over the local mean edge is that vertex's noise, and the mesh's
//!    noise `nu` the median (robust to creases and boundaries). A quartic leaves only
//!    6th-order terms of a smooth surface in the residual, so clean meshes read ~1e-5 and
//!    normal noise of sigma mean edges reads ~sigma.
//!    The same samples give the H noise a quartic fit would have (`sigma |w|`, w the fit's
//!    linear weights of H, the centre's noise included) over the median |H|: `rho4`.
//!    **Resolution:** a quadratic fit in the same ball gives each sample's mean edge x largest
//!    |principal curvature|; above [`RES_COARSE`] the ball spans most of a curvature radius and
//!    the residual is shape, not noise. A mesh with more than [`COARSE_SHARE`] such samples is
//!    *coarse* (a game-style UV sphere of 12 x 6): degree 2 on the 2-ring, no smoothing.
//! 3. **Degree.** `rho4 <= RHO4_CLEAN` or `nu <= NU_CLEAN`: clean, no smoothing (it only adds
//!    bias), and a degree-4 jet (the least bias) unless [`QUARTIC_MARGIN`] x `rho4` exceeds the
//!    quadratic's relative bias measured on the same samples (median |H2 - H4| / median |H|):
//!    then degree 2 (f32 rounding of dense meshes is such a case). Otherwise degree 2 (a
//!    quartic amplifies noise), except on anisotropic meshes ([`ANISOTROPIC_MAX_STEPS`]).
//! 4. **Neighbourhood.** Isotropic meshes: k-rings (topological, so unbiased under normal
//!    noise, where metric balls are not). Anisotropic meshes: balls in the tangent plane sized
//!    from the local mean and longest edge, so a fit spans several rows across long edges (a
//!    k-ring spans far more along the short edges); slivers and hubs ([`SLIVER`]) keep
//!    their 2-ring, so a fan's fits stay bounded. Size: 2 rings (2.5 mean edges)
//!    on clean meshes; on noisy ones `3 (nu / 0.05)^(1/5)` clamped to 2..4, since a fit's H
//!    noise falls as radius^-3 while its bias grows as radius^2 (minimum-MSE radius
//!    ~ nu^(1/5)).
//! 5. **Smoothing** (noisy meshes): the scale minimising the discrepancy between consecutive
//!    doublings of Laplacian smoothing (`select_smoothing`) up to its first plateau (a
//!    doubling that removes surface detail along with the noise, [`PLATEAU`]), at most 16
//!    steps where the residuals are mostly surface detail ([`DETAIL_RATIO`]).
//!
//! The measurements behind each threshold are in `bench/results/auto.md`. Explicit options
//! override single aspects (see [`AutoOverrides`]); auto still measures and
//! chooses the rest. Deterministic for any thread count (fixed chunks, order-independent
//! medians); every value finite.

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::jet::frame;
use super::per_vertex::{estimate_all, per_vertex};
use super::quadric::{
    curvature_at, fit_vertex, min_points, FitParams, FitScratch, Hood, VertexCurvature,
};
use super::smooth::{percentile, vertex_areas, Smoother};
use super::{Curvature, Degree, Fallback, Neighborhood, QuadricFit};
use crate::mesh::neighborhood::{metric_ball, Scratch, MAX_EXPAND};
use crate::mesh::normals::vertex_normal;
use crate::mesh::topology::Topology;
use crate::mesh::{dot, norm, normalized, sub, CHUNK};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Ball radius in mean incident edges (clean meshes, and the noise measurement)...
pub const BALL_MEAN_EDGES: f64 = 2.5;
/// ...and at least this many longest incident edges on anisotropic meshes (a quartic needs
/// five rows of points across long edges).
pub const BALL_LONGEST_EDGES: f64 = 2.0;
/// Median longest/shortest incident edge above which a mesh counts as anisotropic (well above
/// regular and random triangulations).
pub const ANISOTROPIC: f64 = 6.0;
/// Roughness of the quartic's field (`rms(h - S^2 h) / median |h|`, S one smoothing step) on a
/// noisy anisotropic mesh above which auto fits degree 2 instead, with up to
/// [`ANISOTROPIC_QUADRATIC_MAX_STEPS`] steps: finer meshes make the same edge-unit noise rougher.
pub const ANISOTROPIC_ROUGH: f64 = 0.55;
/// See [`ANISOTROPIC_ROUGH`].
pub const ANISOTROPIC_QUADRATIC_MAX_STEPS: u32 = 64;
/// Longest/shortest incident edge above which a vertex of an anisotropic mesh is a sliver (a
/// fan's rim), fitted on its 2-ring so its ball does not span the mesh; so is a hub of valence
/// above [`MAX_EXPAND`] (a fan's centre), whose neighbourhood is sampled.
pub const SLIVER: f64 = 64.0;
/// Most smoothing steps on anisotropic meshes: the one-ring step blurs across long edges
/// faster than along short ones, a bias the discrepancy of `select_smoothing` does not see.
pub const ANISOTROPIC_MAX_STEPS: u32 = 8;
/// Residual p90/median above which residuals are unresolved surface detail, not noise (noise
/// is homogeneous); smoothing is then capped at [`DETAIL_MAX_STEPS`] so features survive.
pub const DETAIL_RATIO: f64 = 3.0;
/// Share of under-resolved samples ([`RES_COARSE`]) above which a mesh has detail at its
/// sampling scale; smoothing is capped as for [`DETAIL_RATIO`].
pub const DETAIL_SHARE: f64 = 0.2;
/// See [`DETAIL_RATIO`]: the balanced preset's amount.
pub const DETAIL_MAX_STEPS: u32 = 16;
/// A mesh counts as clean when a quartic fit's predicted H noise is at most this fraction of
/// the median |H|...
pub const RHO4_CLEAN: f64 = 0.002;
/// ...or its measured noise is at most this (mean edges): such residuals are the surface's own
/// higher-order terms, which the quartic does not amplify.
pub const NU_CLEAN: f64 = 0.001;
/// Margin of the clean degree choice (module comment, step 3): degree 4 needs `rho4` at most
/// 1/4 of the quadratic's measured bias (f32 rounding makes the quartic's error exceed its
/// prediction).
pub const QUARTIC_MARGIN: f64 = 4.0;
/// Smoothing scales (cumulative Laplacian steps of step 0.5) `select_smoothing` compares.
pub const SCALES: [u32; 9] = [0, 2, 4, 8, 16, 32, 64, 128, 256];
/// A doubling of the smoothing that lowers the discrepancy by less than this factor ends the
/// search (`select_smoothing`): midway between pure noise's `1/sqrt(2)` and no change.
pub const PLATEAU: f64 = 0.85;
/// Step of the smoothing scales.
pub const STEP: f64 = 0.5;
/// Resolution (local mean edge x largest |principal curvature| of a quadratic fit in the
/// noise ball) above which a sample's ball spans most of a curvature radius, so its residual
/// is the surface's own higher-order terms, not noise.
pub const RES_COARSE: f64 = 0.35;
/// Meshes with more than this share of under-resolved samples are coarse: degree 2 on the
/// 2-ring, no smoothing (noise cannot be told from shape there).
pub const COARSE_SHARE: f64 = 0.75;
/// Subsample size of the noise measurement: `min(V, SAMPLES_BASE + V / SAMPLES_PER, SAMPLES_MAX)`.
const SAMPLES_BASE: usize = 256;
const SAMPLES_PER: usize = 128;
const SAMPLES_MAX: usize = 4096;

/// Aspects of auto's choice the caller fixed explicitly (`None`: auto chooses).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AutoOverrides {
    /// Fixed neighbourhood instead of the chosen one.
    pub neighborhood: Option<Neighborhood>,
    /// Fixed fit degree instead of the chosen one.
    pub degree: Option<Degree>,
    /// Fixed smoothing iterations (step 0.5) instead of the chosen scale.
    pub smoothing: Option<u32>,
}

impl AutoChoice {
    /// Overrides that make auto repeat this choice (degree, smoothing, and the neighbourhood
    /// when it was a k-ring; auto's per-vertex balls are re-derived from the mesh): morph
    /// targets are estimated this way, so a delta is the shape's change, not a changed choice.
    pub fn frozen(&self) -> AutoOverrides {
        AutoOverrides {
            neighborhood: self
                .neighborhood
                .filter(|n| matches!(n, Neighborhood::Rings(_))),
            degree: Some(self.degree),
            smoothing: Some(self.smoothing),
        }
    }
}

/// What auto measured and chose for one mesh (recorded in `extras.curvbake.auto`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AutoChoice {
    /// Measured normal noise, median over the samples, in local mean edge lengths.
    pub noise: f64,
    /// 90th percentile of the per-sample noise (a hint of regionally noisier parts).
    pub noise_p90: f64,
    /// Vertices the noise was measured at.
    pub noise_samples: usize,
    /// Predicted relative H noise of a quartic fit (median H noise over median |H|).
    pub quartic_noise: f64,
    /// Share of the noise samples that are under-resolved ([`RES_COARSE`]).
    pub coarse_share: f64,
    /// Mesh classified as coarse (`coarse_share > COARSE_SHARE`): degree 2, 2-ring, no
    /// smoothing, whatever the noise reads.
    pub coarse: bool,
    /// Relative bias of a quadratic fit on the samples (median |H2 - H4| / median |H|); a
    /// clean mesh gets degree 4 only where [`QUARTIC_MARGIN`] x `quartic_noise` is at most this.
    pub quadratic_bias: f64,
    /// Mesh classified as clean (not coarse, and `quartic_noise <= RHO4_CLEAN` or
    /// `noise <= NU_CLEAN`).
    pub clean: bool,
    /// Median longest / shortest incident edge.
    pub anisotropy: f64,
    /// The fit degree used.
    pub degree: Degree,
    /// The neighbourhood used: `Rings(k)`, or `RadiusEdges(x)` for tangent-plane balls of x
    /// local mean edges (at least [`BALL_LONGEST_EDGES`] longest edges), or the override.
    pub neighborhood: Option<Neighborhood>,
    /// Laplacian smoothing steps (step 0.5) applied.
    pub smoothing: u32,
    /// Roughness of the quartic's field on noisy anisotropic meshes ([`ANISOTROPIC_ROUGH`]);
    /// 0 where not measured.
    pub roughness: f64,
    /// The caller's overrides that replaced auto's choice.
    pub overridden: Vec<&'static str>,
}

/// Mean, longest and shortest incident edge per vertex (0 for isolated vertices).
/// Cost O(E), parallel.
pub fn local_edges(positions: &[[f64; 3]], topo: &Topology) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; topo.vertex_count()];
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, ch)| {
        for (k, o) in ch.iter_mut().enumerate() {
            let v = c * CHUNK + k;
            let (mut sum, mut max, mut min) = (0.0f64, 0.0f64, f64::INFINITY);
            let nb = topo.neighbors(v);
            for &w in nb {
                let l = norm(sub(positions[w as usize], positions[v]));
                sum += l;
                max = max.max(l);
                min = min.min(l);
            }
            if !nb.is_empty() {
                *o = [sum / nb.len() as f64, max, min];
            }
        }
    });
    out
}

/// One sample of the noise measurement.
#[derive(Debug, Clone, Copy)]
struct NoiseSample {
    /// Residual standard deviation over the local mean edge.
    nu: f64,
    /// Standard deviation of a degree-4 fit's H under the measured noise (1/mesh units).
    sd4: f64,
    /// |H| of the quartic fit (1/mesh units): the signal the noise is compared with.
    h: f64,
    /// |H2 - H4| between the quadratic and the quartic fit: the quadratic's bias where the
    /// data are clean.
    bias2: f64,
    /// Resolution: the local mean edge times the largest |principal curvature| of a
    /// quadratic fit in the same ball (see [`RES_COARSE`]).
    res: f64,
}

/// Standard deviation of the H of a height fit with design `a` (scaled coordinates, columns
/// u, v, u^2, uv, v^2, ...; centre excluded) per unit noise in scaled heights: `H' = w . z'`
/// with `w = Q R^-T g`, and the centre's own noise enters every row (hence `sum w`).
fn h_noise_factor(a: DMatrix<f64>) -> Option<f64> {
    let m = a.nrows();
    let p = a.ncols();
    let (_, q, r, _) = qr_residual(a, &DVector::zeros(m))?;
    let mut g = DVector::zeros(p);
    g[2] = 1.0;
    g[4] = 1.0;
    let y = r.transpose().solve_lower_triangular(&g)?;
    let w = q * y;
    let sum_w: f64 = w.iter().sum();
    Some((w.norm_squared() + sum_w * sum_w).sqrt())
}

/// Least-squares residual norm of `a x = b` and the thin QR's Q, by Householder QR
/// (nalgebra); None when rank-deficient.
/// Returns (residual norm, Q, R, solution).
#[allow(clippy::type_complexity)]
fn qr_residual(
    a: DMatrix<f64>,
    b: &DVector<f64>,
) -> Option<(f64, DMatrix<f64>, DMatrix<f64>, DVector<f64>)> {
    let (m, p) = a.shape();
    if m <= p {
        return None;
    }
    let qr = a.qr();
    let r = qr.r();
    let d: Vec<f64> = (0..p).map(|i| r[(i, i)].abs()).collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
    if !(lo > 1e-8 * hi) {
        return None;
    }
    let mut qtb = b.clone();
    qr.q_tr_mul(&mut qtb);
    let rss: f64 = qtb.rows(p, m - p).iter().map(|x| x * x).sum();
    let x = r.solve_upper_triangular(&qtb.rows(0, p).into_owned())?;
    Some((rss.sqrt(), qr.q(), r, x))
}

/// Noise and H-noise factor at vertex `v` from its ball; None where undefined.
fn noise_at(
    positions: &[[f64; 3]],
    topo: &Topology,
    v: usize,
    edges: [f64; 3],
    hood: &mut Scratch,
    points: &mut Vec<u32>,
) -> Option<NoiseSample> {
    if topo.flags[v] != 0 || !(edges[0] > 0.0) {
        return None;
    }
    let n = normalized(vertex_normal(positions, topo, v))?;
    let radius = BALL_MEAN_EDGES * edges[0];
    metric_ball(topo, positions, v, radius, 24, hood, points);
    let (t1, t2) = frame(n);
    let o = positions[v];
    let m = points.len();
    let inv = 1.0 / radius;
    let mut a4 = DMatrix::<f64>::zeros(m, 15);
    let mut z = DVector::<f64>::zeros(m);
    // Designs of the H estimators (no constant, centre excluded: they interpolate v).
    let mut d4 = DMatrix::<f64>::zeros(m - 1, 14);
    for (i, &p) in points.iter().enumerate() {
        let q = sub(positions[p as usize], o);
        let (u, w, h) = (dot(q, t1) * inv, dot(q, t2) * inv, dot(q, n) * inv);
        let row = [
            1.0,
            u,
            w,
            u * u,
            u * w,
            w * w,
            u * u * u,
            u * u * w,
            u * w * w,
            w * w * w,
            u * u * u * u,
            u * u * u * w,
            u * u * w * w,
            u * w * w * w,
            w * w * w * w,
        ];
        for (j, &x) in row.iter().enumerate() {
            a4[(i, j)] = x;
        }
        z[i] = h;
        if i > 0 {
            for j in 0..14 {
                d4[(i - 1, j)] = row[j + 1];
            }
        }
    }
    // The quadratic part alone: barely moved by noise (its H noise is ~0.1 sigma / R^2 at 20
    // points), so its curvature tells a coarse surface from a noisy one.
    let (_, _, _, x2) = qr_residual(a4.columns(0, 6).into_owned(), &z)?;
    let kmax = ((x2[3] + x2[5]).abs() + ((x2[3] - x2[5]).powi(2) + x2[4] * x2[4]).sqrt()) * inv;
    let (rss, _, _, x) = qr_residual(a4, &z)?;
    let sigma = rss / ((m - 15) as f64).sqrt() * radius;
    // Scaled units: z' = z / R, H' = a' + c', H = H' / R; noise sigma' = sigma / R.
    let h4 = (x[3] + x[5]) * inv;
    let h = h4.abs();
    let bias2 = ((x2[3] + x2[5]) * inv - h4).abs();
    let sd4 = h_noise_factor(d4).map_or(f64::INFINITY, |f| f * inv * inv * sigma);
    let nu = sigma / edges[0];
    let res = kmax * edges[0];
    (nu.is_finite() && h.is_finite() && res.is_finite() && bias2.is_finite()).then_some(
        NoiseSample {
            nu,
            sd4,
            h,
            bias2,
            res,
        },
    )
}

/// What the subsample measured (medians over the samples).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Measured {
    pub(super) nu: f64,
    nu_p90: f64,
    /// Median degree-4 H noise over median |H|: the relative noise a quartic fit would show.
    rho4: f64,
    /// Median |H2 - H4| over median |H|: the relative bias of a quadratic fit on clean data.
    bias2: f64,
    samples: usize,
    /// Share of the measured samples that are under-resolved (`res > RES_COARSE`).
    coarse: f64,
    /// Median |H| of the quartic fits (1/mesh units).
    pub(super) h: f64,
    /// Median noise of the resolved samples alone (`res <= RES_COARSE`; 0 where fewer than a
    /// quarter are resolved): the noise without the residual of shape the sampling leaves.
    pub(super) nu_resolved: f64,
}

/// Measures noise and H-noise factors on the subsample (module comment, step 2).
pub(super) fn measure_noise(
    positions: &[[f64; 3]],
    topo: &Topology,
    edges: &[[f64; 3]],
) -> Measured {
    let n = topo.vertex_count();
    let count = n.min(SAMPLES_BASE + n / SAMPLES_PER).min(SAMPLES_MAX);
    if count == 0 {
        return Measured::default();
    }
    let stride = n as f64 / count as f64;
    let picks: Vec<usize> = (0..count).map(|i| (i as f64 * stride) as usize).collect();
    let samples: Vec<Option<NoiseSample>> = picks
        .par_chunks(64)
        .flat_map_iter(|ch| {
            let (mut hood, mut pts) = (Scratch::new(), Vec::new());
            ch.iter()
                .map(|&v| noise_at(positions, topo, v, edges[v], &mut hood, &mut pts))
                .collect::<Vec<_>>()
        })
        .collect();
    let ok: Vec<NoiseSample> = samples.into_iter().flatten().collect();
    let coarse = ok.iter().filter(|s| s.res > RES_COARSE).count() as f64 / ok.len().max(1) as f64;
    let col = |f: fn(&NoiseSample) -> f64| ok.iter().map(f).collect::<Vec<f64>>();
    let (nus, sd4, hs) = (col(|s| s.nu), col(|s| s.sd4), col(|s| s.h));
    let h = percentile(&hs, 50.0);
    let rho4 = percentile(&sd4, 50.0) / h;
    let bias2 = percentile(&col(|s| s.bias2), 50.0) / h;
    let resolved: Vec<f64> = ok
        .iter()
        .filter(|s| s.res <= RES_COARSE)
        .map(|s| s.nu)
        .collect();
    let nu_resolved = if resolved.len() * 4 >= ok.len().max(1) {
        percentile(&resolved, 50.0)
    } else {
        0.0
    };
    Measured {
        nu_resolved,
        nu: percentile(&nus, 50.0),
        nu_p90: percentile(&nus, 90.0),
        rho4: if rho4.is_finite() { rho4 } else { 0.0 },
        bias2: if bias2.is_finite() { bias2 } else { 0.0 },
        samples: ok.len(),
        coarse,
        h,
    }
}

/// The fit at `v` on the points within tangent-plane distance `radius` of it (centre first),
/// topped up with the nearest others to the fit's minimum. Tangent-plane distance, not 3-D
/// distance: under noise along the normal a 3-D ball keeps rim points displaced towards the
/// centre more often than those displaced away, which biases H; the tangent distance barely
/// depends on the normal displacement.
#[allow(clippy::too_many_arguments)]
fn tangent_ball_fit(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    v: usize,
    radius: f64,
    params: &FitParams,
    s: &mut FitScratch,
    kept: &mut Vec<(f64, u32)>,
) -> VertexCurvature {
    if topo.is_isolated(v) {
        return VertexCurvature::zero(1, Fallback::Isolated);
    }
    let normal = match normals.get(v) {
        Some(&n) => n,
        None => vertex_normal(positions, topo, v),
    };
    let min = min_points(params);
    metric_ball(
        topo,
        positions,
        v,
        GATHER * radius,
        min,
        &mut s.hood,
        &mut s.points,
    );
    if let Some(n) = normalized(normal) {
        let o = positions[v];
        kept.clear();
        kept.extend(s.points[1..].iter().map(|&p| {
            let q = sub(positions[p as usize], o);
            let h = dot(q, n);
            (dot(q, q) - h * h, p)
        }));
        let r2 = radius * radius;
        let inside = kept.iter().filter(|k| k.0 <= r2).count();
        if inside + 1 < min {
            kept.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            kept.truncate(min - 1);
        } else {
            kept.retain(|k| k.0 <= r2);
        }
        s.points.truncate(1);
        s.points.extend(kept.iter().map(|k| k.1));
    }
    let points = std::mem::take(&mut s.points);
    let r = fit_vertex(positions, &points, normal, params, s);
    s.points = points;
    r
}

/// The 3-D gather radius over the tangent-plane radius of [`tangent_ball_fit`]: points within
/// tangent distance R of a vertex are within 3-D distance `R sqrt(1 + (R k / 2)^2)` (k the
/// normal curvature), so 1.5 R covers every ball with R k < 2.2.
const GATHER: f64 = 1.5;

/// Per-vertex fits with per-vertex ball radii (or the caller's fixed neighbourhood).
fn fit_all(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    base: FitParams,
    radii: Option<&[f64]>,
    principal: bool,
) -> Curvature {
    let Some(radii) = radii else {
        // One neighbourhood for every vertex: the quadric estimator's own loop (batched).
        return estimate_all(positions, topo, normals, &base, principal);
    };
    // Vertices whose ball radius is 0 (slivers, see `SLIVER`) are fitted on their 2-ring.
    let slivers = FitParams {
        hood: Hood::Rings(2),
        ..base
    };
    per_vertex(topo.vertex_count(), CHUNK, principal, |start, slots| {
        let (mut s, mut kept) = (FitScratch::new(), Vec::new());
        for k in 0..slots.len() {
            let v = start + k;
            let r = if radii[v] > 0.0 {
                tangent_ball_fit(
                    positions, topo, normals, v, radii[v], &base, &mut s, &mut kept,
                )
            } else {
                curvature_at(positions, topo, normals, v, &slivers, &mut s)
            };
            slots.set(k, r);
        }
    })
}

/// Roughness of a field: `rms(h - S^2 h) / median |h|`, S one smoothing step (step 0.5).
/// Tracks the unsmoothed field's relative error under noise (measured on the noisy 13:1 torus
/// at 10k-100k vertices: roughness 0.1-0.97 for errors 0.18-1.1). Cost: two smoothing steps.
fn roughness(h: &[f64], topo: &Topology, op: &Smoother) -> f64 {
    let mut s = h.to_vec();
    op.run(topo, &mut s, &mut Vec::new(), 2, STEP);
    let abs: Vec<f64> = h.iter().map(|x| x.abs()).collect();
    let r = rms_diff(h, &s) / percentile(&abs, 50.0);
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// `sqrt(mean((a - b)^2))` over paired values; 0 when empty.
fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len().max(1) as f64).sqrt()
}

/// Chooses the smoothing scale of the whole mesh by the stability of the smoothed field
/// across scale doublings: `D(k) = rms(h_k - h_2k)`. Noise makes `D` fall with k (the noise
/// left at scale k is what the next doubling removes), smoothing bias makes it grow (it
/// roughly doubles with k), and `D(k)^2 ~ noise(k)^2 + bias(k)^2` tracks the error of `h_k`,
/// so the scale minimising `D` balances them (the principle of Lepski's method, 1991,
/// applied to the global discrepancy).
///
/// The walk up the doublings stops at the first one that does not lower `D` by the factor
/// [`PLATEAU`]: white noise smoothed by diffusion loses variance as 1/k, so a doubling that
/// removes only noise lowers `D` by about `1/sqrt(2)`; one that lowers it by less removes
/// surface detail as well as noise. A real scan's detail spans every scale, so its `D` keeps
/// falling slowly long after the noise is gone (measured on a horse scan with noise 0.1
/// mean edge: ratios 1.02, 0.99, 0.93, 0.87, 0.81, 0.80 from 2 steps on), and the global
/// minimum lies at 128 steps, which erases the detail; smooth analytic surfaces fall by 0.33-
/// 0.80 per doubling until the bias turns `D` up, so there the first plateau is the minimum.
/// Of the two scales at the plateau the one with the smaller `D` is taken. Scales beyond
/// `max_steps` are not considered. Returns the field and the chosen steps.
fn select_smoothing(h: &[f64], topo: &Topology, op: &Smoother, max_steps: u32) -> (Vec<f64>, u32) {
    let mut buf = Vec::new();
    let mut prev = h.to_vec();
    let mut best: Option<(f64, u32, Vec<f64>)> = None;
    let mut last = f64::INFINITY;
    for w in SCALES.windows(2).filter(|w| w[1] <= max_steps) {
        let mut next = prev.clone();
        op.run(topo, &mut next, &mut buf, w[1] - w[0], STEP);
        let d = rms_diff(&prev, &next);
        // h_k, not h_2k: where bias dominates, the smaller scale is the better one.
        if best.as_ref().is_none_or(|b| d < b.0) {
            best = Some((d, w[0], std::mem::take(&mut prev)));
        }
        // `!(d < ..)`: a NaN discrepancy stops the walk too.
        if !(d < PLATEAU * last) {
            break;
        }
        last = d;
        prev = next;
    }
    match best {
        Some((_, k, f)) => (f, k),
        None => (prev, 0),
    }
}

/// `3 (nu / 0.05)^(1/5)` clamped to 2..4: the noisy-mesh neighbourhood size in rings or
/// mean edges (module comment, step 4). Measured at 10k vertices, 2-ring -> 3-ring -> 4-ring
/// with smoothing: noise 0.05 ellipsoid 4.0 / 3.5 / 3.0 %, torus 2.9 / 3.4 / 3.8 %; noise
/// 0.2 ellipsoid 13.1 / 9.4 / 7.7 %, torus 7.5 / 6.8 / 6.1 %.
pub fn noisy_size(nu: f64) -> f64 {
    let x = 3.0 * (nu / 0.05).powf(0.2);
    if x.is_finite() {
        x.clamp(2.0, 4.0)
    } else {
        2.0
    }
}

/// The auto estimate (module comment) with `auto`'s aspects fixed (`principal`: also the
/// principal curvatures). Requires valid overrides; returns finite values and what was chosen. Cost: the noise subsample (quartic
/// fits at ~1/128 of the vertices), one fit per vertex, and on noisy meshes up to 256
/// smoothing steps.
pub fn estimate_auto(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    auto: &AutoOverrides,
    principal: bool,
) -> (Curvature, AutoChoice) {
    let edges = local_edges(positions, topo);
    let ms = measure_noise(positions, topo, &edges);
    let coarse = ms.coarse > COARSE_SHARE;
    let clean = !coarse && (ms.nu <= NU_CLEAN || ms.rho4 <= RHO4_CLEAN);
    let ratios: Vec<f64> = edges
        .iter()
        .filter(|e| e[2] > 0.0)
        .map(|e| e[1] / e[2])
        .collect();
    let anisotropy = percentile(&ratios, 50.0);
    let aniso = !coarse && anisotropy > ANISOTROPIC;
    let mut choice = AutoChoice {
        noise: ms.nu,
        noise_p90: ms.nu_p90,
        noise_samples: ms.samples,
        quartic_noise: ms.rho4,
        coarse_share: ms.coarse,
        quadratic_bias: ms.bias2,
        coarse,
        clean,
        anisotropy,
        // Clean: the quartic unless its predicted noise (f32 rounding counts) exceeds the
        // quadratic's measured bias, as on 1M-vertex f32 spheres (module comment, step 3).
        degree: auto.degree.unwrap_or(
            if (clean && QUARTIC_MARGIN * ms.rho4 <= ms.bias2) || aniso {
                Degree::Four
            } else {
                Degree::Two
            },
        ),
        ..AutoChoice::default()
    };
    let mel = topo.mean_edge_length(positions);
    let size = if clean || coarse {
        2.0
    } else {
        noisy_size(ms.nu)
    };
    let hood = match auto.neighborhood {
        Some(nb) => {
            choice.overridden.push("neighborhood");
            nb
        }
        None if aniso => Neighborhood::RadiusEdges(size.max(BALL_MEAN_EDGES)),
        None => Neighborhood::rings(size.round() as u32).unwrap_or(Neighborhood::TWO_RINGS),
    };
    choice.neighborhood = Some(hood);
    let base = QuadricFit {
        degree: choice.degree,
        neighborhood: hood,
        ..QuadricFit::FAST
    }
    .params(mel, crate::mesh::bbox_diagonal(positions), principal);
    // Auto's own balls are per vertex, in the tangent plane (an override keeps its meaning).
    let radii: Option<Vec<f64>> = match (auto.neighborhood, hood) {
        (None, Neighborhood::RadiusEdges(x)) => Some(
            edges
                .iter()
                .enumerate()
                .map(|(v, e)| {
                    if e[1] > SLIVER * e[2] || topo.neighbors(v).len() > MAX_EXPAND {
                        0.0
                    } else {
                        (x * e[0]).max(BALL_LONGEST_EDGES * e[1])
                    }
                })
                .collect(),
        ),
        _ => None,
    };
    if auto.degree.is_some() {
        choice.overridden.push("degree");
    }
    let mut c = fit_all(positions, topo, normals, base, radii.as_deref(), principal);
    let op = Smoother::new(topo, &vertex_areas(positions, topo));
    // Anisotropic and noisy: the quartic keeps its noise low only while the mesh is coarse
    // enough; its field's roughness tells (see `ANISOTROPIC_ROUGH`).
    let mut aniso_quadratic = false;
    if aniso && !clean && auto.degree.is_none() && auto.smoothing.is_none() {
        choice.roughness = roughness(&c.mean, topo, &op);
        if choice.roughness > ANISOTROPIC_ROUGH {
            aniso_quadratic = true;
            choice.degree = Degree::Two;
            let quadratic = FitParams { degree: 2, ..base };
            c = fit_all(
                positions,
                topo,
                normals,
                quadratic,
                radii.as_deref(),
                principal,
            );
        }
    }
    match auto.smoothing {
        Some(k) => {
            choice.overridden.push("smoothing");
            op.run(topo, &mut c.mean, &mut Vec::new(), k, STEP);
            choice.smoothing = k;
        }
        None if !clean && !coarse => {
            let detail = ms.nu_p90 > DETAIL_RATIO * ms.nu || ms.coarse > DETAIL_SHARE;
            let max = match (aniso, detail) {
                (true, _) if aniso_quadratic => ANISOTROPIC_QUADRATIC_MAX_STEPS,
                (true, _) => ANISOTROPIC_MAX_STEPS,
                (false, true) => DETAIL_MAX_STEPS,
                _ => u32::MAX,
            };
            let (h, k) = select_smoothing(&c.mean, topo, &op, max);
            c.mean = h;
            choice.smoothing = k;
        }
        None => {}
    }
    (c, choice)
}
