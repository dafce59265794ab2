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
    if topo.flags[v] != 0 {
        return None; // boundary, non-manifold or isolated
    }
    let n = normalized(normal)?;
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
    if !(area > 0.0) {
        return None;
    }
    let h = dot(lap, n) / (4.0 * area);
    let k = if gaussian {
        (2.0 * PI - angle) / area
    } else {
        0.0
    };
    (h.is_finite() && k.is_finite()).then_some((h, k))
}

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
