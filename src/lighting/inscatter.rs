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
//! The gain over a light set is the ratio of sums `G(p) = sum_j (D_j + E_j) / sum_j D_j`
//! over the lights that reach `p` directly (`D_j(p) > 0`), the only ones for which the
//! model's `G_D * max(n . L, 0)` is not zero. The same rays give
//! ambient occlusion (open when the nearest hit is beyond the AO distance) when it is asked
//! for too, with exactly the values [`super::ao::ambient_occlusion`] returns.

use super::rig::LightSet;
use super::sampling::hemisphere_pass;
use super::{RayOptions, Surface};
use crate::mesh::CHUNK;
use rayon::prelude::*;

/// Direct irradiance per vertex and light: `D_j(p) = max(n . L_j, 0) * V(p + eps n, L_j)`,
/// for unit lights; the lights come in groups of `weights.len()` (one image each, see
/// [`LightSet`]) and an image's direct light is `sum_k weights[k] D_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectLight {
    /// Number of lights.
    pub lights: usize,
    /// `per_light[v * lights + j]`; 0 for a vertex without a normal.
    pub per_light: Vec<f32>,
    /// Each light of a group's irradiance relative to the key.
    pub weights: Vec<f64>,
}

impl DirectLight {
    /// Lights per image.
    fn group(&self) -> usize {
        self.weights.len().max(1)
    }

    /// Number of images.
    pub fn images(&self) -> usize {
        self.lights / self.group()
    }

    /// Image `i`'s direct light from the row of one vertex (`lights` values).
    fn image(&self, row: &[f32], i: usize) -> f64 {
        let g = self.group();
        let lights = &row[i * g..i * g + g];
        lights
            .iter()
            .zip(&self.weights)
            .map(|(&d, &w)| w * d as f64)
            .sum()
    }

    /// `sum_i D_i(v)` over the images.
    pub fn total(&self) -> Vec<f64> {
        self.per_light
            .chunks(self.lights.max(1))
            .map(|c| (0..self.images()).map(|i| self.image(c, i)).sum())
            .collect()
    }
}

/// [`DirectLight`] of every vertex for the lights of `set`.
/// Cost: one any-hit shadow ray per vertex and light facing it; `4 * lights` bytes per vertex.
pub fn direct_light(s: &Surface, set: &LightSet) -> DirectLight {
    let lights = &set.directions;
    let nl = lights.len();
    let mut out = vec![0.0f32; s.positions.len() * nl];
    let eps = s.ray_offset();
    let l32: Vec<[f32; 3]> = lights.iter().map(|l| l.map(|x| x as f32)).collect();
    out.par_chunks_mut(CHUNK * nl.max(1))
        .enumerate()
        .for_each(|(c, chunk)| {
            for (k, e) in chunk.chunks_mut(nl.max(1)).enumerate() {
                let v = c * CHUNK + k;
                let n = s.normals[v];
                let org = s
                    .bvh
                    .local(std::array::from_fn(|a| s.positions[v][a] + eps * n[a]));
                for ((l, l32), e) in lights.iter().zip(&l32).zip(e.iter_mut()) {
                    let ndl = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
                    if ndl > 0.0 && !s.bvh.occluded(org, *l32, 0.0, f32::INFINITY) {
                        *e = ndl as f32;
                    }
                }
            }
        });
    DirectLight {
        lights: nl,
        per_light: out,
        weights: set.weights.clone(),
    }
}

/// The reference of a sky dome's ambient term per vertex in `mask` (all when empty), in
/// units of the unoccluded dome: its visibility (the AO of `o`) plus the dome's light bounced
/// once off the surface, `(1 / N) sum_k [open_k + rho [front hit_k] AO(q_k)]`: a direction
/// open within the AO distance sees the sky, one blocked by a front face within it sees that
/// point lit by its own open sky (`ao`: the AO of every vertex, interpolated). At most 1.
/// Vertices outside the mask or without a normal get 1. Deterministic; the same directions
/// as the AO of the same seed. Cost: `rays` closest-hit queries of length `d` per vertex.
pub fn sky_with_bounce(s: &Surface, o: &RayOptions, mask: &[bool], ao: &[f64]) -> Vec<f64> {
    let d_ao = (o.ao_distance * s.diagonal) as f32;
    hemisphere_pass(s, o, mask, 1.0, |_, org, dirs| {
        let (mut open, mut bounce) = (0usize, 0.0);
        for dir in dirs {
            let Some(h) = s.bvh.closest(org, *dir, 0.0, d_ao) else {
                open += 1;
                continue;
            };
            let t = s.triangles[h.triangle as usize];
            let (u, w) = (h.u as f64, h.v as f64);
            let bary = [1.0 - u - w, u, w];
            let facing: f64 = (0..3)
                .map(|a| {
                    let n: f64 = (0..3).map(|i| bary[i] * s.normals[t[i] as usize][a]).sum();
                    n * dir[a] as f64
                })
                .sum();
            if facing < 0.0 {
                bounce += (0..3).map(|i| bary[i] * ao[t[i] as usize]).sum::<f64>();
            }
        }
        ((open as f64 + o.albedo * bounce) / o.rays as f64).min(1.0)
    })
}

/// What [`inscattering`] returns, per vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Inscattering {
    /// One-bounce irradiance `sum_j E_j(p)` (same units as the direct light).
    pub indirect: Vec<f64>,
    /// Ambient occlusion from the same rays, when asked for (else empty).
    pub ao: Vec<f64>,
    /// Per-light sums over the lights counted at each vertex ([`LightMoments`]).
    pub moments: Vec<LightMoments>,
}

/// Sums over the lights `j` counted at a vertex (with `lit_only`, those with `D_j > 0`) of
/// its direct light `D_j` and one-bounce irradiance `E_j`, light by light: what the error
/// of a shading model summed over one-light images needs. For a diffuse term
/// `G * D_j` against `D_j + E_j`, `sum_j ((G - 1) D_j - E_j)^2 =
/// dd (G - 1)^2 - 2 de (G - 1) + ee`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LightMoments {
    /// Number of lights counted.
    pub lights: f64,
    /// `sum_j D_j`.
    pub d: f64,
    /// `sum_j D_j^2`.
    pub dd: f64,
    /// `sum_j E_j` (= the vertex's `indirect`).
    pub e: f64,
    /// `sum_j D_j E_j`.
    pub de: f64,
    /// `sum_j E_j^2`.
    pub ee: f64,
}

/// One-bounce irradiance of every vertex in `mask` (all when empty) from the `direct` light
/// ([`direct_light`]), with `o.rays` stratified cosine-weighted rays (the same directions as
/// the AO of the same seed); optionally the AO from those rays. With `lit_only`, only the
/// lights that reach the vertex directly count (`D_j(p) > 0`): the gain `G_D` multiplies the
/// Lambert term, so bounce light arriving while the point itself is unlit is no part of it.
/// Vertices outside the mask or without a normal get 0 (and AO 1, zero moments).
/// Deterministic (per-vertex seeds, fixed chunks). Cost: `rays` closest-hit queries per
/// vertex, plus `6 * lights` multiply-adds per hit.
pub fn inscattering(
    s: &Surface,
    o: &RayOptions,
    mask: &[bool],
    direct: &DirectLight,
    with_ao: bool,
    lit_only: bool,
) -> Inscattering {
    let nl = direct.lights.max(1);
    let dl = &direct.per_light;
    let d_ao = (o.ao_distance * s.diagonal) as f32;
    let skip = (0.0, 1.0, LightMoments::default());
    let per_vertex = hemisphere_pass(s, o, mask, skip, |v, org, dirs| {
        let own = &dl[v * nl..v * nl + direct.lights];
        let on: Vec<usize> = (0..direct.images())
            .filter(|&j| !lit_only || direct.image(own, j) > 0.0)
            .collect();
        let mut per_light = vec![0.0f64; on.len()];
        // One hit corner's direct light per counted image.
        let mut images = vec![0.0f64; on.len()];
        let (mut sum, mut open) = (0.0, 0usize);
        for dir in dirs {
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
                        for i in 0..3 {
                            let row = &dl[t[i] as usize * nl..t[i] as usize * nl + nl];
                            for (x, &j) in images.iter_mut().zip(&on) {
                                *x = direct.image(row, j);
                            }
                            sum += bary[i] * images.iter().sum::<f64>();
                            for (e, d) in per_light.iter_mut().zip(&images) {
                                *e += bary[i] * d;
                            }
                        }
                    }
                }
            }
        }
        let indirect = o.albedo * sum / o.rays as f64;
        let mut m = LightMoments {
            lights: on.len() as f64,
            e: indirect,
            ..LightMoments::default()
        };
        for (&e, &j) in per_light.iter().zip(&on) {
            let (d, e) = (direct.image(own, j), o.albedo * e / o.rays as f64);
            m.d += d;
            m.dd += d * d;
            m.de += d * e;
            m.ee += e * e;
        }
        (indirect, open as f64 / o.rays as f64, m)
    });
    let mut indirect = Vec::with_capacity(per_vertex.len());
    let mut ao = Vec::with_capacity(if with_ao { per_vertex.len() } else { 0 });
    let mut moments = Vec::with_capacity(per_vertex.len());
    for (e, a, m) in per_vertex {
        indirect.push(e);
        if with_ao {
            ao.push(a);
        }
        moments.push(m);
    }
    Inscattering {
        indirect,
        ao,
        moments,
    }
}

/// The inscattering gain per vertex that a diffuse factor `G` should match, and its fit
/// weight, from the light-by-light sums ([`LightMoments`]): `g = 1 + de / dd` with weight
/// `dd`, so that `dd (G - g)^2` is, up to a constant, `sum_j ((G - 1) D_j - E_j)^2`, the
/// squared error of the diffuse term summed over one-light images. (The ratio of sums
/// `sum (D_j + E_j) / sum D_j` would instead fit all lights switched on at once, which
/// over-weights bounce light at grazing lights.) Where `dd` is 0 the gain is 1 with weight
/// 0. Every value finite.
pub fn gain(m: &[LightMoments]) -> (Vec<f64>, Vec<f64>) {
    m.iter()
        .map(|m| {
            let g = 1.0 + m.de / m.dd;
            if m.dd > 0.0 && g.is_finite() {
                (g, m.dd)
            } else {
                (1.0, 0.0)
            }
        })
        .unzip()
}
