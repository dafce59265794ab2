//! Ray-traced diffuse inscattering per vertex: direct light plus one bounce off the
//! surrounding Lambertian surface (albedo `rho`).
//!
//! For directional lights of unit irradiance from `L_j`, a point's direct irradiance is
//! `D_j(p) = max(n . L_j, 0) * V(p, L_j)` (`V` = 1 when the shadow ray escapes). The
//! surface leaves radiance `rho / pi * D_j(q)` at every point `q`, so one bounce adds
//! `E_j(p) = integral of rho / pi * D_j(q(w)) cos(w) dw`, estimated with `N` cosine-weighted
//! rays as `rho / N * sum_k D_j(q_k)` (`q_k` the nearest hit; a back-facing hit or a ray
//! that escapes adds 0). `D_j(q)` is interpolated barycentrically from the vertices.
//!
//! The gain over a light set is the ratio of sums `G(p) = sum_j (D_j + E_j) / sum_j D_j`,
//! and since `E` is linear in `D` only `sum_j D_j` per vertex is needed. The same rays give
//! ambient occlusion (open when the nearest hit is beyond the AO distance) when it is asked
//! for too, with exactly the values [`super::ao::ambient_occlusion`] returns.

use super::sampling::{cosine_hemisphere, vertex_seed};
use super::{RayOptions, Surface};
use crate::mesh::CHUNK;
use rayon::prelude::*;

/// Per-vertex direct irradiance summed over `lights` (unit vectors towards the lights):
/// `sum_j max(n . L_j, 0) * V(p + eps n, L_j)`. Vertices without a normal get 0.
/// Cost: one any-hit shadow ray per vertex and light facing it.
pub fn direct_light(s: &Surface, lights: &[[f64; 3]]) -> Vec<f64> {
    let mut out = vec![0.0; s.positions.len()];
    let eps = s.ray_offset();
    let l32: Vec<[f32; 3]> = lights.iter().map(|l| l.map(|x| x as f32)).collect();
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
        for (k, e) in chunk.iter_mut().enumerate() {
            let v = c * CHUNK + k;
            let n = s.normals[v];
            let org = s.bvh.local(std::array::from_fn(|a| s.positions[v][a] + eps * n[a]));
            for (l, l32) in lights.iter().zip(&l32) {
                let ndl = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
                if ndl > 0.0 && !s.bvh.occluded(org, *l32, 0.0, f32::INFINITY) {
                    *e += ndl;
                }
            }
        }
    });
    out
}

/// What [`inscattering`] returns, per vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Inscattering {
    /// One-bounce irradiance `sum_j E_j(p)` (same units as the direct light).
    pub indirect: Vec<f64>,
    /// Ambient occlusion from the same rays, when asked for (else empty).
    pub ao: Vec<f64>,
}

/// One-bounce irradiance of every vertex in `mask` (all when empty) from the per-vertex
/// `direct` light ([`direct_light`]), with `o.rays` stratified cosine-weighted rays (the
/// same directions as the AO of the same seed); optionally the AO from those rays.
/// Vertices outside the mask or without a normal get 0 (and AO 1).
/// Deterministic (per-vertex seeds, fixed chunks). Cost: `rays` closest-hit queries per vertex.
pub fn inscattering(
    s: &Surface,
    o: &RayOptions,
    mask: &[bool],
    direct: &[f64],
    with_ao: bool,
) -> Inscattering {
    let nv = s.positions.len();
    let mut indirect = vec![0.0; nv];
    let mut ao = if with_ao { vec![1.0; nv] } else { Vec::new() };
    let d_ao = (o.ao_distance * s.diagonal) as f32;
    let eps = s.ray_offset();
    let chunks: Vec<(usize, &mut [f64])> = indirect.chunks_mut(CHUNK).enumerate().collect();
    let mut ao_chunks: Vec<Option<&mut [f64]>> = if with_ao {
        ao.chunks_mut(CHUNK).map(Some).collect()
    } else {
        (0..chunks.len()).map(|_| None).collect()
    };
    chunks
        .into_par_iter()
        .zip(ao_chunks.par_iter_mut())
        .for_each(|((c, chunk), ao_chunk)| {
            let mut dirs = vec![[0.0f32; 3]; o.rays];
            for (k, e) in chunk.iter_mut().enumerate() {
                let v = c * CHUNK + k;
                if !(mask.is_empty() || mask[v]) || s.normals[v] == [0.0; 3] {
                    continue;
                }
                let n = s.normals[v];
                cosine_hemisphere(n, vertex_seed(o.seed, v), &mut dirs);
                let org = s.bvh.local(std::array::from_fn(|a| s.positions[v][a] + eps * n[a]));
                let (mut sum, mut open) = (0.0, 0usize);
                for dir in &dirs {
                    match s.bvh.closest(org, *dir, 0.0, f32::INFINITY) {
                        None => open += 1,
                        Some(h) => {
                            if h.t >= d_ao {
                                open += 1;
                            }
                            let t = s.triangles[h.triangle as usize];
                            let (u, w) = (h.u as f64, h.v as f64);
                            let bary = [1.0 - u - w, u, w];
                            let nq: [f64; 3] = std::array::from_fn(|a| {
                                (0..3).map(|i| bary[i] * s.normals[t[i] as usize][a]).sum()
                            });
                            let facing = (0..3).map(|a| nq[a] * dir[a] as f64).sum::<f64>();
                            if facing < 0.0 {
                                sum += (0..3).map(|i| bary[i] * direct[t[i] as usize]).sum::<f64>();
                            }
                        }
                    }
                }
                *e = o.albedo * sum / o.rays as f64;
                if let Some(a) = ao_chunk.as_deref_mut() {
                    a[k] = open as f64 / o.rays as f64;
                }
            }
        });
    Inscattering { indirect, ao }
}

/// The inscattering gain `(direct + indirect) / direct` per vertex, and its natural fit
/// weight, the direct light (a point that light barely reaches says little about the gain).
/// Where `direct` is 0 the gain is 1 with weight 0. Every value finite.
pub fn gain(direct: &[f64], indirect: &[f64]) -> (Vec<f64>, Vec<f64>) {
    direct
        .iter()
        .zip(indirect)
        .map(|(&d, &e)| {
            if d > 0.0 && (d + e).is_finite() {
                ((d + e) / d, d)
            } else {
                (1.0, 0.0)
            }
        })
        .unzip()
}
