//! Curvature at one length scale: a Gaussian- and area-weighted quadric fit over the metric ball
//! of the scale, in the frame of the ball-averaged normal (the osculating jet of Cazals & Pouget
//! 2005 at degree 2, with the scale-space weighting of Yang, Lai et al. 2006 and Kalogerakis et
//! al. 2007).
//!
//! At each vertex, for a scale `s` in mesh units: sigma = `max(s / 2, local mean edge)`, the
//! points reached over edges within `3 sigma` ([`CUTOFF_SIGMAS`]), each weighted by its vertex
//! area times `exp(-d^2 / (2 sigma^2))` (d the 3-D distance to the vertex). The area weights
//! make the fit an integral over the surface instead of a sum over samples, and the Gaussian
//! makes the boundary of the ball carry no weight (a hard ball's edge moves with the
//! tessellation), so the result depends on the surface within ~s, not on how it is
//! triangulated. The frame's normal is the same weighted average of the vertex normals (the
//! vertex's own normal is one noisy sample), the height function
//! `z = a u^2 + b uv + c v^2 + d u + e v + f` has tilt terms (the ball normal is not the
//! fitted surface's) and an offset (the vertex itself is noisy); H comes from the shape
//! operator of that graph at the origin, tilt included. f64, the frame centred on the vertex
//! and scaled by the ball's extent, Householder QR (the one solver of [`super::quadric`]).
//!
//! The 3-sigma cutoff leaves out 1.1 % of a plane's Gaussian mass (exp(-4.5)); a cutoff at
//! 2 sigma would leave out 13.5 % with a weight step of 0.135 at the edge. A ball expected to
//! hold more than [`MAX_POINTS`] points (a large scale on a dense mesh) is subsampled: the whole
//! ball is walked, and a vertex is kept when a hash of its index falls in 1 of `k` classes
//! (`k` from the mesh's mean vertex density), so the kept set is an even, area-unbiased sample
//! that neighbouring vertices share; every kept point stands for the same `k` vertex areas,
//! which leaves the weighted fit unchanged.
//!
//! Fallbacks per vertex (in [`Quality`]): the requested degree -> quadric -> isotropic
//! paraboloid, each with offset -> H = 0
//! ([`Fallback::TooFewPoints`] below the model's unknowns, [`Fallback::Degenerate`] above
//! [`super::quadric::MAX_CONDITION`] or without a normal). Every value is finite.

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::householder::householder_solve;
use super::jet::{basis, frame, shape_operator, Model};
use super::per_vertex::per_vertex;
use super::quadric::VertexCurvature;
use super::smooth::vertex_areas;
use super::{Curvature, Fallback, Quality};
use crate::mesh::neighborhood::{metric_ball, metric_ball_sampled, Scratch, MAX_POINTS};
use crate::mesh::normals::vertex_normals;
use crate::mesh::topology::Topology;
use crate::mesh::{dot, normalized, sub, CHUNK};

/// Gaussian sigma as a fraction of the scale: the scale is the diameter-like length the fit
/// sees (weight exp(-2) = 0.135 at distance s).
pub const SIGMA_PER_SCALE: f64 = 0.5;
/// Ball radius in sigmas (see the module doc for why 3).
pub const CUTOFF_SIGMAS: f64 = 3.0;
/// Points a subsampled ball aims at: three quarters of [`MAX_POINTS`], so that density
/// variation rarely reaches the cap.
const TARGET_POINTS: f64 = 0.75 * MAX_POINTS as f64;
/// Points (centre included) the ball is topped up to with further rings: the 6 unknowns of
/// the quadric with offset plus a margin of 4 against near-degenerate configurations.
pub const MIN_POINTS: usize = 10;

/// What a scale fit needs to know.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleParams {
    /// The length scale in mesh units (finite, > 0).
    pub scale: f64,
    /// Height-function degree 2, 3 or 4 (with offset); a quartic jet has bias O(s^4) instead
    /// of O(s^2) but several times the noise at the same scale.
    pub degree: u8,
    /// Compute principal directions (otherwise they are left zero).
    pub directions: bool,
}

/// Per-mesh data every vertex's fit reads: unit vertex normals, vertex areas over their mean
/// (so weights are O(1) in any unit), and the subsampling class count (1 = whole balls).
pub struct Prepared {
    normals: Vec<[f64; 3]>,
    areas: Vec<f64>,
    classes: u64,
    /// Mean vertex area (mesh units squared; 0 when undefined).
    mean_area: f64,
}

impl Prepared {
    /// Normals, areas and the subsampling for `scale` (mesh units). Cost: O(V + T), parallel.
    pub fn new(positions: &[[f64; 3]], topo: &Topology, scale: f64) -> Prepared {
        let normals = vertex_normals(positions, topo);
        let mut areas = vertex_areas(positions, topo);
        let total: f64 = areas.iter().sum();
        let n = areas.len().max(1) as f64;
        let mean = total / n;
        if mean > 0.0 && mean.is_finite() {
            areas.iter_mut().for_each(|a| *a /= mean);
        } else {
            areas.iter_mut().for_each(|a| *a = 1.0);
        }
        let mut pre = Prepared {
            normals,
            areas,
            classes: 1,
            mean_area: if mean.is_finite() { mean } else { 0.0 },
        };
        pre.set_scale(scale);
        pre
    }

    /// Sets the subsampling for balls of `scale` (mesh units), keeping normals and areas.
    pub fn set_scale(&mut self, scale: f64) {
        // Expected points in the ball: its disc's area over the mean area per vertex.
        let r = CUTOFF_SIGMAS * SIGMA_PER_SCALE * scale;
        let expected = std::f64::consts::PI * r * r / self.mean_area;
        self.classes = if expected.is_finite() && expected > TARGET_POINTS {
            (expected / TARGET_POINTS).ceil().min(1e9) as u64
        } else {
            1
        };
    }

    /// Vertex `v`'s area over the mean vertex area.
    pub fn area(&self, v: usize) -> f64 {
        self.areas[v]
    }

    /// Whether vertex `w` is in the kept class of a subsampled ball (a fixed hash of its index).
    #[inline]
    fn keeps(&self, w: u32) -> bool {
        let h = (u64::from(w) ^ 0x5851_F42D_4C95_7F2D).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        (h >> 32) % self.classes == 0
    }
}

/// Reusable per-chunk buffers.
#[derive(Default)]
pub struct ScaleScratch {
    hood: Scratch,
    points: Vec<u32>,
    walked: Vec<u32>,
    /// Per point: offset from the centre and weight.
    local: Vec<([f64; 3], f64)>,
    rows: Vec<[f64; 8]>,
    rows16: Vec<[f64; 16]>,
    h: Vec<f64>,
}

/// Mean length of the edges at `v` (0 for an isolated vertex).
fn local_edge(positions: &[[f64; 3]], topo: &Topology, v: usize) -> f64 {
    let nb = topo.neighbors(v);
    if nb.is_empty() {
        return 0.0;
    }
    let p = positions[v];
    let sum: f64 = nb
        .iter()
        .map(|&w| {
            let d = sub(positions[w as usize], p);
            dot(d, d).sqrt()
        })
        .sum();
    sum / nb.len() as f64
}

/// The fitting ball of `v`: its Gaussian sigma (mesh units), the points gathered into
/// `s.points` (centre first), and their offsets and weights in `s.local`. Returns sigma and
/// the weighted average normal (not normalised).
fn gather(
    positions: &[[f64; 3]],
    topo: &Topology,
    pre: &Prepared,
    v: usize,
    scale: f64,
    s: &mut ScaleScratch,
) -> [f64; 3] {
    let sigma = (SIGMA_PER_SCALE * scale).max(local_edge(positions, topo, v));
    let radius = CUTOFF_SIGMAS * sigma;
    if pre.classes > 1 {
        let keep = |w: u32| pre.keeps(w);
        metric_ball_sampled(
            topo,
            positions,
            v,
            radius,
            keep,
            &mut s.hood,
            &mut s.walked,
            &mut s.points,
        );
    } else {
        metric_ball(
            topo,
            positions,
            v,
            radius,
            MIN_POINTS,
            &mut s.hood,
            &mut s.points,
        );
    }
    let o = positions[v];
    let inv_2s2 = 1.0 / (2.0 * sigma * sigma);
    let mut nsum = [0.0; 3];
    s.local.clear();
    for &i in &s.points {
        let q = sub(positions[i as usize], o);
        let w = pre.areas[i as usize] * (-dot(q, q) * inv_2s2).exp();
        let n = pre.normals[i as usize];
        for k in 0..3 {
            nsum[k] += w * n[k];
        }
        s.local.push((q, w));
    }
    nsum
}

/// The weighted, scaled design rows of `model` with offset (width W >= unknowns + 1) over
/// `local` in `frame`, solved by [`householder_solve`]; returns its condition estimate.
fn solve<const W: usize>(
    model: Model,
    local: &[([f64; 3], f64)],
    (t1, t2, n): ([f64; 3], [f64; 3], [f64; 3]),
    inv: f64,
    rows: &mut Vec<[f64; W]>,
    h: &mut Vec<f64>,
    x: &mut [f64; 16],
) -> f64 {
    rows.clear();
    rows.resize(local.len(), [0.0; W]);
    for (r, &(q, w)) in rows.iter_mut().zip(local) {
        let (u, v, z) = (dot(q, t1) * inv, dot(q, t2) * inv, dot(q, n) * inv);
        let k = basis(model, u, v, &mut r[..]);
        r[k] = 1.0;
        r[k + 1] = z;
        let sw = w.sqrt();
        for e in r[..=k + 1].iter_mut() {
            *e *= sw;
        }
    }
    let p = basis(model, 0.0, 0.0, &mut [0.0; 16]) + 1;
    householder_solve::<W>(rows, p, h, x)
}

/// One weighted fit of `model` (with offset) over `s.local` in frame (t1, t2, n): the jet's
/// shape-operator values, or the fallback it hit.
fn fit_model(
    model: Model,
    t1: [f64; 3],
    t2: [f64; 3],
    n: [f64; 3],
    directions: bool,
    s: &mut ScaleScratch,
) -> Result<(VertexCurvature, f64), Fallback> {
    let p = basis(model, 0.0, 0.0, &mut [0.0; 16]) + 1;
    if s.local.len() < p {
        return Err(Fallback::TooFewPoints);
    }
    let mut extent2: f64 = 0.0;
    for &(q, _) in &s.local {
        let (u, v) = (dot(q, t1), dot(q, t2));
        extent2 = extent2.max(u * u + v * v);
    }
    if !(extent2 > 0.0) {
        return Err(Fallback::Degenerate);
    }
    let inv = 1.0 / extent2.sqrt();
    let mut x = [0.0f64; 16];
    let frame = (t1, t2, n);
    let cond = if p < 8 {
        solve::<8>(model, &s.local, frame, inv, &mut s.rows, &mut s.h, &mut x)
    } else {
        solve::<16>(model, &s.local, frame, inv, &mut s.rows16, &mut s.h, &mut x)
    };
    if !cond.is_finite() {
        return Err(Fallback::Degenerate);
    }
    let jet = model.jet(|k| x[k], inv, cond);
    let (h, k1, k2, dir1, dir2) = shape_operator(directions, &jet, t1, t2, n);
    if !(h.is_finite() && k1.is_finite() && k2.is_finite()) {
        return Err(Fallback::Degenerate);
    }
    let r = VertexCurvature {
        mean: h,
        k1,
        k2,
        dir1,
        dir2,
        quality: Quality {
            points: s.local.len() as u32,
            condition: cond,
            fallback: Fallback::None,
        },
    };
    Ok((r, cond))
}

/// Curvature of vertex `v` at `params.scale` (see the module doc). Finite always.
pub fn curvature_at(
    positions: &[[f64; 3]],
    topo: &Topology,
    pre: &Prepared,
    v: usize,
    params: &ScaleParams,
    s: &mut ScaleScratch,
) -> VertexCurvature {
    if topo.is_isolated(v) {
        return VertexCurvature::zero(1, Fallback::Isolated);
    }
    let nsum = gather(positions, topo, pre, v, params.scale, s);
    let count = s.points.len() as u32;
    let n = match normalized(nsum).or_else(|| normalized(pre.normals[v])) {
        Some(n) => n,
        None => return VertexCurvature::zero(count, Fallback::Degenerate),
    };
    let (t1, t2) = frame(n);
    let mut fallback = Fallback::None;
    for &model in Model::chain(params.degree) {
        match fit_model(model, t1, t2, n, params.directions, s) {
            Ok((mut r, _)) => {
                r.quality.fallback = fallback;
                return r;
            }
            Err(f) => {
                if fallback == Fallback::None {
                    fallback = f;
                }
            }
        }
    }
    VertexCurvature::zero(count, fallback)
}

/// What the scale chooser ([`super::scale_auto`]) reads of the degree-2 fit at one vertex and
/// scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// Mean curvature (1/mesh units).
    pub h: f64,
    /// Principal curvatures, `k1 >= k2`.
    pub k1: f64,
    /// See `k1`.
    pub k2: f64,
    /// Standard deviation of `h` per unit of independent normal noise on the points (1/mesh
    /// units squared): `sd(h) = sigma * factor`, from the fit's linear weights
    /// `w = W^(1/2) Q R^-T g` (g picks `a + c`).
    pub factor: f64,
    /// Weighted RMS residual of the fit (mesh units).
    pub resid: f64,
}

/// The degree-2 fit at `v` for `scale` with its noise factor and residual ([`Probe`]); None
/// where the fit is undefined.
pub fn probe(
    positions: &[[f64; 3]],
    topo: &Topology,
    pre: &Prepared,
    v: usize,
    scale: f64,
    s: &mut ScaleScratch,
) -> Option<Probe> {
    if topo.is_isolated(v) {
        return None;
    }
    let nsum = gather(positions, topo, pre, v, scale, s);
    let n = normalized(nsum).or_else(|| normalized(pre.normals[v]))?;
    let (t1, t2) = frame(n);
    let (r, _) = fit_model(Model::Poly(2), t1, t2, n, false, s).ok()?;
    let m = s.local.len();
    let mut extent2: f64 = 0.0;
    for &(q, _) in &s.local {
        extent2 = extent2.max(dot(q, t1).powi(2) + dot(q, t2).powi(2));
    }
    let inv = 1.0 / extent2.sqrt();
    let mut a = nalgebra::DMatrix::<f64>::zeros(m, 6);
    let mut z = nalgebra::DVector::<f64>::zeros(m);
    let mut wsum = 0.0;
    for (i, &(q, w)) in s.local.iter().enumerate() {
        let (u, t) = (dot(q, t1) * inv, dot(q, t2) * inv);
        let sw = w.sqrt();
        for (j, x) in [u, t, u * u, u * t, t * t, 1.0].into_iter().enumerate() {
            a[(i, j)] = x * sw;
        }
        z[i] = dot(q, n) * sw;
        wsum += w;
    }
    let qr = a.qr();
    let rr = qr.r();
    let mut g = nalgebra::DVector::zeros(6);
    g[2] = 1.0;
    g[4] = 1.0;
    let y = rr.transpose().solve_lower_triangular(&g)?;
    let q = qr.q();
    let t = &q * y;
    let var: f64 = t.iter().zip(&s.local).map(|(t, &(_, w))| w * t * t).sum();
    let factor = inv * inv * var.sqrt();
    let proj = q.transpose() * &z;
    let rss = (z.norm_squared() - proj.norm_squared()).max(0.0);
    let resid = (rss / wsum).sqrt();
    let ok = [r.mean, r.k1, r.k2, factor, resid]
        .iter()
        .all(|x| x.is_finite());
    ok.then_some(Probe {
        h: r.mean,
        k1: r.k1,
        k2: r.k2,
        factor,
        resid,
    })
}

/// Per-vertex mean curvature at one length scale for all vertices (principal curvatures and
/// directions too when `principal`).
///
/// Requires `topo` built from `positions` and `params.scale` finite and > 0. Deterministic for
/// any thread count (each vertex a pure function of the mesh, fixed chunks). Cost: O(V m),
/// m ~ pi (1.5 s)^2 / (area per vertex) points, capped near [`MAX_POINTS`] by subsampling.
pub fn estimate_all(
    positions: &[[f64; 3]],
    topo: &Topology,
    params: &ScaleParams,
    principal: bool,
) -> Curvature {
    let pre = Prepared::new(positions, topo, params.scale);
    let n = topo.vertex_count();
    let chunk = (n / 32).clamp(256, CHUNK);
    let params = ScaleParams {
        directions: params.directions || principal,
        ..*params
    };
    per_vertex(n, chunk, principal, |start, slots| {
        let mut s = ScaleScratch::default();
        for k in 0..slots.len() {
            let r = curvature_at(positions, topo, &pre, start + k, &params, &mut s);
            slots.set(k, r);
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{self, Sampling};
    use crate::mesh::TriMesh;

    fn run(mesh: &TriMesh, scale: f64) -> Curvature {
        let topo = Topology::build(mesh).unwrap();
        let p = ScaleParams {
            scale,
            degree: 2,
            directions: false,
        };
        estimate_all(&mesh.positions, &topo, &p, false)
    }

    /// A sphere of radius 1 at scale 0.1: a paraboloid with offset fitted to a sphere cap is
    /// biased by ~(s / 2)^2 / r^2 (a quartic term absorbed by the offset); every triangulation
    /// must give H = 1 within 1 %.
    #[test]
    fn sphere_is_one_over_r_on_every_triangulation() {
        let meshes = [
            shapes::geodesic_sphere(24, 1.0),
            shapes::random_sphere(6000, 1.0, Sampling::Uniform, 7).unwrap(),
            shapes::random_sphere(6000, 1.0, Sampling::Graded, 3).unwrap(),
            shapes::uv_sphere(120, 60, 1.0),
        ];
        for (k, s) in meshes.iter().enumerate() {
            let c = run(&s.mesh, 0.1);
            let err = shapes::relative_error(&c.mean, s);
            assert!(err < 0.01, "mesh {k}: relative error {err}");
            assert!(c.mean.iter().all(|h| h.is_finite()));
        }
    }

    /// A ball far larger than MAX_POINTS is subsampled; the subsample gives the value of
    /// whole balls of the same scale on a coarser triangulation of the same sphere (within
    /// 0.5 % on average, every vertex within 2 %).
    #[test]
    fn subsampled_balls_keep_the_value() {
        let dense = shapes::geodesic_sphere(34, 1.0); // 11.6k vertices
        let coarse = shapes::geodesic_sphere(16, 1.0); // 2.6k: whole balls
        let classes =
            |m: &TriMesh| Prepared::new(&m.positions, &Topology::build(m).unwrap(), 0.6).classes;
        assert!(
            classes(&dense.mesh) > 1,
            "the test must exercise subsampling"
        );
        assert_eq!(classes(&coarse.mesh), 1);
        let mean = |c: &Curvature| c.mean.iter().sum::<f64>() / c.mean.len() as f64;
        let (d, c) = (run(&dense.mesh, 0.6), run(&coarse.mesh, 0.6));
        let (md, mc) = (mean(&d), mean(&c));
        assert!((md / mc - 1.0).abs() < 0.005, "dense {md} coarse {mc}");
        let worst = d
            .mean
            .iter()
            .map(|h| (h / mc - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.02, "worst vertex {worst}");
        assert!(d.quality.iter().all(|q| q.points as usize <= MAX_POINTS));
    }

    /// Hard cases (slivers, lone triangle, isolated vertex, boundaries, f32 offsets) give
    /// finite values and the documented fallbacks, at scales below and above the sampling.
    #[test]
    fn every_value_is_finite_and_fallbacks_are_recorded() {
        let mut p = Vec::new();
        let mut t = Vec::new();
        for i in 0..30u32 {
            p.push([i as f64, 0.0, 0.0]);
            p.push([i as f64 + 0.5, 1e-7 * (i as f64).sin(), 1e-9 * i as f64]);
        }
        for i in 0..29u32 {
            let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
            t.push([a, c, b]);
            t.push([b, c, d]);
        }
        let n = p.len() as u32;
        p.extend([
            [5.0, 5.0, 5.0],
            [6.0, 5.0, 5.0],
            [5.0, 6.0, 5.2],
            [9.0, 9.0, 9.0],
        ]);
        t.push([n, n + 1, n + 2]);
        let hard = TriMesh::new(p, t);
        let far = shapes::offset_to_f32(&shapes::torus(1.0, 0.3, 40, 16), [1e4, -2e4, 3e3]);
        for mesh in [&hard, &shapes::saddle(1.0, 12).mesh, &far.mesh] {
            for scale in [1e-6, 0.05, 0.5, 50.0] {
                let c = run(mesh, scale);
                assert!(c.mean.iter().all(|h| h.is_finite()), "scale {scale}");
            }
        }
        let c = run(&hard, 0.5);
        assert_eq!(c.quality[n as usize + 3].fallback, Fallback::Isolated);
        assert_eq!(c.quality[n as usize].fallback, Fallback::TooFewPoints);
    }

    /// The same values to the bit whatever the thread count.
    #[test]
    fn deterministic_for_any_thread_count() {
        let s = shapes::random_sphere(20_000, 1.0, Sampling::Graded, 5).unwrap();
        let base = run(&s.mesh, 0.1);
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let c = pool.install(|| run(&s.mesh, 0.1));
            let bits = |c: &Curvature| c.mean.iter().map(|h| h.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&c), bits(&base), "{threads} threads");
        }
    }
}
