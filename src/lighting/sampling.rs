//! Deterministic direction sets: stratified cosine-weighted hemisphere samples around a
//! normal (one seeded stream per vertex), the per-vertex hemisphere pass the AO and the
//! inscattering share ([`hemisphere_pass`]), and the fixed light set of the inscattering gain.

use super::{RayOptions, Surface};
use crate::mesh::rng::Rng;
use crate::mesh::CHUNK;
use rayon::prelude::*;
use std::f64::consts::PI;

/// An orthonormal tangent frame `(t, b)` for unit `n` (Duff et al. 2017, branch-free up to
/// the sign), so `t, b, n` is right-handed.
pub fn frame(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let s = if n[2] >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n[2]);
    let b = n[0] * n[1] * a;
    (
        [1.0 + s * n[0] * n[0] * a, s * b, -s * n[0]],
        [b, s + n[1] * n[1] * a, -n[1]],
    )
}

/// The strata grid for `count` samples: `nx * ny == count`, `nx` the largest divisor of
/// `count` not above its square root (128 -> 8 x 16).
pub fn strata(count: usize) -> (usize, usize) {
    let mut nx = (count as f64).sqrt() as usize;
    while nx > 1 && count % nx != 0 {
        nx -= 1;
    }
    let nx = nx.max(1);
    (nx, count.max(1) / nx)
}

/// Seed of vertex `v`'s sample stream: a function of the run's seed and the vertex alone, so
/// results do not depend on the order or thread in which vertices are processed.
pub fn vertex_seed(seed: u64, v: usize) -> u64 {
    seed ^ (v as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03)
}

/// Fills `out` with `out.len()` cosine-weighted directions on the hemisphere around unit
/// `n`: one jittered sample per cell of the [`strata`] grid over (u1, u2), mapped by
/// `r = sqrt(u1), phi = 2 pi u2` (Malley's method), so the mean of an indicator over them
/// estimates its cosine-weighted hemisphere average with stratified variance. Cost:
/// O(len), no allocation.
pub fn cosine_hemisphere(n: [f64; 3], seed: u64, out: &mut [[f32; 3]]) {
    let (nx, ny) = strata(out.len());
    let (t, b) = frame(n);
    let mut rng = Rng::new(seed);
    for (k, o) in out.iter_mut().enumerate() {
        let (i, j) = (k % nx, k / nx);
        let u1 = (i as f64 + rng.uniform()) / nx as f64;
        let u2 = (j as f64 + rng.uniform()) / ny as f64;
        let r = u1.sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        let (x, y, z) = (r * c, r * s, (1.0 - u1).max(0.0).sqrt());
        *o = std::array::from_fn(|a| (x * t[a] + y * b[a] + z * n[a]) as f32);
    }
}

/// The per-vertex loop of the hemisphere references: for every vertex `v` in `mask` (all
/// when `mask` is empty) that has a normal, `f(v, origin, dirs)` with its `o.rays` stratified
/// cosine-weighted directions ([`cosine_hemisphere`], seeded by [`vertex_seed`]) and the ray
/// origin `p + eps * n` (`eps` = [`Surface::ray_offset`]) in the BVH's local frame; every
/// other vertex gets `skip`. Fixed chunks of 2048 vertices over rayon, so the result
/// is identical for any thread count. Cost: `f` per vertex plus O(rays) to draw the
/// directions; one direction buffer per chunk.
pub fn hemisphere_pass<T: Clone + Send>(
    s: &Surface,
    o: &RayOptions,
    mask: &[bool],
    skip: T,
    f: impl Fn(usize, [f32; 3], &[[f32; 3]]) -> T + Sync,
) -> Vec<T> {
    let mut out = vec![skip; s.positions.len()];
    let eps = s.ray_offset();
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let mut dirs = vec![[0.0f32; 3]; o.rays];
            for (k, r) in chunk.iter_mut().enumerate() {
                let v = c * CHUNK + k;
                if !(mask.is_empty() || mask[v]) || s.normals[v] == [0.0; 3] {
                    continue;
                }
                let n = s.normals[v];
                cosine_hemisphere(n, vertex_seed(o.seed, v), &mut dirs);
                let org = s
                    .bvh
                    .local(std::array::from_fn(|a| s.positions[v][a] + eps * n[a]));
                *r = f(v, org, &dirs);
            }
        });
    out
}

/// Number of light directions of the inscattering gain.
pub const LIGHT_COUNT: usize = 32;

/// The fixed light set of the inscattering gain: [`LIGHT_COUNT`] directions (towards the
/// light) on a Fibonacci sphere, `z_k = 1 - (2k + 1) / n`, `phi_k = k * pi * (3 - sqrt 5)`:
/// nearly uniform over the whole sphere, so the gain averages over every orientation of a
/// surface point, as a curvature-only model must.
pub fn light_directions() -> Vec<[f64; 3]> {
    let n = LIGHT_COUNT;
    (0..n)
        .map(|k| {
            let z = 1.0 - (2 * k + 1) as f64 / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let (s, c) = (k as f64 * PI * (3.0 - 5f64.sqrt())).sin_cos();
            [r * c, r * s, z]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_unit_in_the_hemisphere_and_cosine_distributed() {
        let n = [0.36, -0.48, 0.8];
        let mut d = vec![[0.0f32; 3]; 4096];
        cosine_hemisphere(n, 5, &mut d);
        let mut mean_cos = 0.0;
        for v in &d {
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            assert!((l - 1.0).abs() < 1e-5);
            let c = v[0] as f64 * n[0] + v[1] as f64 * n[1] + v[2] as f64 * n[2];
            assert!(c >= -1e-6);
            mean_cos += c / d.len() as f64;
        }
        // E[cos] under the cosine density is 2/3.
        assert!((mean_cos - 2.0 / 3.0).abs() < 1e-3, "{mean_cos}");
        assert_eq!(strata(128), (8, 16));
        assert_eq!(strata(7), (1, 7));
        let l = light_directions();
        let s: [f64; 3] = std::array::from_fn(|k| l.iter().map(|v| v[k]).sum::<f64>());
        assert!(s.iter().all(|x| x.abs() < 0.1), "{s:?}");
    }
}
