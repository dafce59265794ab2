//! Ray-traced ambient occlusion per vertex.
//!
//! `AO(v)` = the cosine-weighted fraction of the hemisphere around the vertex normal that is
//! open: a direction is open when no triangle is hit within the AO distance `d`. Rays leave
//! from `p + eps * n` (`eps` = [`super::RAY_OFFSET`] x the diagonal) so the vertex's own fan
//! is not hit.

use super::sampling::{cosine_hemisphere, vertex_seed};
use super::{RayOptions, Surface};
use crate::mesh::CHUNK;
use rayon::prelude::*;

/// AO of every vertex with `mask[v]` (all when `mask` is empty), `rays` stratified
/// cosine-weighted directions each (see [`cosine_hemisphere`]). Vertices outside the mask, or
/// without a normal, get 1 (open). Values are multiples of `1 / rays` in [0, 1].
///
/// Monte-Carlo error: at most `0.5 / sqrt(rays)` (one standard deviation, unstratified
/// worst case; stratification lowers it). Deterministic: each vertex's directions depend on
/// the seed and the vertex index only; fixed chunks over rayon. Cost: `rays` any-hit queries
/// of length `d` per vertex.
pub fn ambient_occlusion(s: &Surface, o: &RayOptions, mask: &[bool]) -> Vec<f64> {
    let mut out = vec![1.0; s.positions.len()];
    let d = (o.ao_distance * s.diagonal) as f32;
    let eps = s.ray_offset();
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let mut dirs = vec![[0.0f32; 3]; o.rays];
            for (k, ao) in chunk.iter_mut().enumerate() {
                let v = c * CHUNK + k;
                if !(mask.is_empty() || mask[v]) || s.normals[v] == [0.0; 3] {
                    continue;
                }
                let n = s.normals[v];
                cosine_hemisphere(n, vertex_seed(o.seed, v), &mut dirs);
                let org = s
                    .bvh
                    .local(std::array::from_fn(|a| s.positions[v][a] + eps * n[a]));
                let open = dirs
                    .iter()
                    .filter(|dir| !s.bvh.occluded(org, **dir, 0.0, d))
                    .count();
                *ao = open as f64 / o.rays as f64;
            }
        });
    out
}
