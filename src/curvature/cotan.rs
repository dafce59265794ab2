//! Mixed-Voronoi cotangent Laplace-Beltrami mean curvature (Meyer, Desbrun, Schröder, Barr
//! 2003, "Discrete Differential-Geometry Operators for Triangulated 2-Manifolds").
//!
//! `K(v) = 1 / (2 A_mixed) * sum_j (cot alpha_j + cot beta_j) (x_v - x_j) = 2 H n`, and we
//! take `H = K . n / 2` with the vertex normal n (so the sign follows the orientation; a
//! sphere with outward normals gives +1/r).
//!
//! Boundary rule (explicit, documented): the formula needs the full one-ring — at a
//! boundary vertex the missing half of the fan leaves an in-plane residual that reads as
//! curvature ~1/edge (a 15x error on an open hemisphere). So boundary vertices, vertices on
//! non-manifold edges, vertices without a defined normal and vertices with zero mixed area
//! take the quadric fit instead, recorded as [`Fallback::Boundary`] (or the fit's own
//! fallback when that also failed).

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::quadric::{curvature_at, FitParams, FitScratch, VertexCurvature};
use super::{Curvature, Fallback, Quality};
use crate::mesh::normals::vertex_normal;
use crate::mesh::topology::Topology;
use crate::mesh::{cross, dot, norm, normalized, sub, CHUNK};
use rayon::prelude::*;
use std::f64::consts::PI;

/// The cotangent Laplacian of the positions at interior vertex `v`, summed over its fan:
/// (`sum (cot a + cot b) (x_v - x_j)` halved, i.e. `2 A_mixed K(v)` with `K = 2 H n` on a
/// consistent mesh), the mixed Voronoi area and (when `gaussian`, else 0) the angle sum; `None` for vertices the rule
/// above sends to the fallback (flags set, a zero-area triangle). Cost O(valence).
fn laplacian_at(
    positions: &[[f64; 3]],
    topo: &Topology,
    v: usize,
    gaussian: bool,
) -> Option<([f64; 3], f64, f64)> {
    if topo.flags[v] != 0 {
        return None; // boundary, non-manifold or isolated
    }
    let pv = positions[v];
    let mut lap = [0.0f64; 3];
    let mut area = 0.0f64;
    let mut angle = 0.0f64;
    for &t in topo.triangles_of(v) {
        let tri = topo.triangles[t as usize];
        let (a, b) = if tri[0] as usize == v {
            (tri[1], tri[2])
        } else if tri[1] as usize == v {
            (tri[2], tri[0])
        } else {
            (tri[0], tri[1])
        };
        let (pa, pb) = (positions[a as usize], positions[b as usize]);
        let (ea, eb, eab) = (sub(pa, pv), sub(pb, pv), sub(pb, pa));
        let a2 = norm(cross(ea, eb)); // twice the triangle area, > 0 for valid triangles
        if !(a2 > 0.0) {
            return None;
        }
        let cot_v = dot(ea, eb) / a2;
        let cot_a = -dot(ea, eab) / a2; // angle at a between (pv - pa) and (pb - pa)
        let cot_b = dot(eb, eab) / a2; // angle at b between (pv - pb) and (pa - pb)
        for k in 0..3 {
            lap[k] -= cot_b * ea[k] + cot_a * eb[k];
        }
        let tri_area = 0.5 * a2;
        area += if cot_v < 0.0 {
            0.5 * tri_area
        } else if cot_a < 0.0 || cot_b < 0.0 {
            0.25 * tri_area
        } else {
            (dot(ea, ea) * cot_b + dot(eb, eb) * cot_a) / 8.0
        };
        if gaussian {
            angle += a2.atan2(dot(ea, eb));
        }
    }
    (area > 0.0).then_some((lap, area, angle))
}

/// Cotangent mean curvature H and (when `gaussian`; else 0) the angle-deficit Gaussian
/// curvature K at interior vertex `v`, or `None` when the rule above sends the vertex to the
/// fallback.
/// Cost: O(valence); no allocation.
pub fn cotan_at(
    positions: &[[f64; 3]],
    topo: &Topology,
    normal: [f64; 3],
    v: usize,
    gaussian: bool,
) -> Option<(f64, f64)> {
    let n = normalized(normal)?;
    let (lap, area, angle) = laplacian_at(positions, topo, v, gaussian)?;
    let h = dot(lap, n) / (4.0 * area);
    let k = if gaussian {
        (2.0 * PI - angle) / area
    } else {
        0.0
    };
    (h.is_finite() && k.is_finite()).then_some((h, k))
}

/// How far the cotangent formula is from consistent on this triangulation: the RMS of the
/// mean-curvature normal's tangential part over the RMS of its normal part, over interior
/// vertices. On a smooth surface `K = 2 H n` exactly; the cotangent Laplacian converges to it
/// pointwise only on regular (e.g. valence-6, symmetric) triangulations, and its tangential
/// part measures the error it has elsewhere (Xu 2004, Hildebrandt, Polthier & Wardetzky 2006:
/// no pointwise convergence on irregular meshes, Delaunay or not: the random hull
/// triangulations below are Delaunay on the sphere, so an intrinsic Delaunay Laplacian would
/// not change them). Measured ratio -> cotan error at 10k vertices: geodesic sphere, icosphere
/// ellipsoid, torus, cylinder and saddle grids 0.0000-0.0007 -> < 0.3 %; 13:1 torus grid
/// 0.0043 -> 0.8 %; random hull spheres (uniform, graded) 0.0072-0.0073 -> 30-34 %; graded
/// random ellipsoid 0.013 -> 45 %. Noise is not measured here (cotan amplifies it: f32
/// rounding 1e4 from the origin gives 22 % at ratio 0.0004; see the auto preset's noise
/// measure). 0 when no vertex qualifies. Cost O(T), parallel.
pub fn tangential_ratio(positions: &[[f64; 3]], topo: &Topology) -> f64 {
    let n = topo.vertex_count();
    let sums: Vec<[f64; 2]> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut acc = [0.0f64; 2];
            for v in c * CHUNK..((c + 1) * CHUNK).min(n) {
                let Some(normal) = normalized(vertex_normal(positions, topo, v)) else {
                    continue;
                };
                if let Some((lap, area, _)) = laplacian_at(positions, topo, v, false) {
                    let k = lap.map(|x| x / area);
                    let kn = dot(k, normal);
                    let t = sub(k, normal.map(|x| x * kn));
                    acc[0] += dot(t, t);
                    acc[1] += kn * kn;
                }
            }
            acc
        })
        .collect();
    let (t, nn) = sums
        .iter()
        .fold((0.0, 0.0), |(a, b), s| (a + s[0], b + s[1]));
    let r = (t / nn).sqrt();
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// Above this [`tangential_ratio`] the bake warns that cotan is unreliable on the mesh
/// (measured: errors below 1 % up to 0.0043, 30-45 % from 0.0072).
pub const TANGENTIAL_WARN: f64 = 0.005;

/// Cotangent curvature for every vertex, with the boundary rule of this module; `fallback`
/// configures the quadric fit used there. k1, k2 (from H and the angle-deficit K,
/// `k = H +- sqrt(max(H^2 - K, 0))`) when `principal`; this estimator gives no directions, so
/// `dir1`/`dir2` stay empty (use the quadric method for directions).
///
/// Requires `topo` from `positions`; `normals` from them too, or empty to compute each on
/// the fly. Deterministic, thread-count independent.
/// Cost: O(T) parallel plus the fits at fallback vertices; memory: the outputs only.
pub fn estimate_all(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    fallback: &FitParams,
    principal: bool,
) -> Curvature {
    let n = topo.vertex_count();
    let mut mean = vec![0.0; n];
    let mut quality = vec![Quality::UNSET; n];
    let mut k12 = if principal {
        vec![[0.0; 2]; n]
    } else {
        Vec::new()
    };
    let mut kchunks: Vec<&mut [[f64; 2]]> = k12.chunks_mut(CHUNK).collect();
    kchunks.resize_with(n.div_ceil(CHUNK), Default::default);
    mean.par_chunks_mut(CHUNK)
        .zip(quality.par_chunks_mut(CHUNK))
        .zip(kchunks.into_par_iter())
        .enumerate()
        .for_each(|(c, ((ms, qs), ks))| {
            let mut s: Option<FitScratch> = None;
            for k in 0..ms.len() {
                let v = c * CHUNK + k;
                let normal = match normals.get(v) {
                    Some(&n) => n,
                    None => vertex_normal(positions, topo, v),
                };
                let r = match cotan_at(positions, topo, normal, v, principal) {
                    Some((h, kg)) => {
                        let d = (h * h - kg).max(0.0).sqrt();
                        VertexCurvature {
                            mean: h,
                            k1: h + d,
                            k2: h - d,
                            dir1: [0.0; 3],
                            dir2: [0.0; 3],
                            quality: Quality {
                                points: topo.neighbors(v).len() as u32 + 1,
                                condition: 0.0,
                                fallback: Fallback::None,
                            },
                        }
                    }
                    None => {
                        let s = s.get_or_insert_with(FitScratch::new);
                        let mut r = curvature_at(positions, topo, normals, v, fallback, s);
                        if r.quality.fallback == Fallback::None {
                            r.quality.fallback = Fallback::Boundary;
                        }
                        r
                    }
                };
                ms[k] = r.mean;
                qs[k] = r.quality;
                if !ks.is_empty() {
                    ks[k] = [r.k1, r.k2];
                }
            }
        });
    let (k1, k2) = if principal {
        (
            k12.iter().map(|k| k[0]).collect(),
            k12.iter().map(|k| k[1]).collect(),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    Curvature {
        mean,
        k1,
        k2,
        dir1: Vec::new(),
        dir2: Vec::new(),
        quality,
        normalization_factor: 1.0,
    }
}
