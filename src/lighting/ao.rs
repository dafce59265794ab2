//! Ray-traced ambient occlusion per vertex.
//!
//! `AO(v)` = the cosine-weighted fraction of the hemisphere around the vertex normal that is
//! open: a direction is open when no triangle is hit within the AO distance `d`. Rays leave
//! from `p + eps * n` (`eps` = [`super::RAY_OFFSET`] x the diagonal) so the vertex's own fan
//! is not hit.

use super::sampling::hemisphere_pass;
use super::{RayOptions, Surface};

/// AO of every vertex with `mask[v]` (all when `mask` is empty), `rays` stratified
/// cosine-weighted directions each (see [`super::sampling::cosine_hemisphere`]). Vertices
/// outside the mask, or without a normal, get 1 (open). Values are multiples of `1 / rays`
/// in [0, 1].
///
/// Monte-Carlo error: at most `0.5 / sqrt(rays)` (one standard deviation, unstratified
/// worst case; stratification lowers it). Deterministic: each vertex's directions depend on
/// the seed and the vertex index only; fixed chunks over rayon ([`hemisphere_pass`]). Cost:
/// `rays` any-hit queries of length `d` per vertex.
pub fn ambient_occlusion(s: &Surface, o: &RayOptions, mask: &[bool]) -> Vec<f64> {
    let d = (o.ao_distance * s.diagonal) as f32;
    hemisphere_pass(s, o, mask, 1.0, |_, org, dirs| {
        let open = dirs
            .iter()
            .filter(|dir| !s.bvh.occluded(org, **dir, 0.0, d))
            .count();
        open as f64 / o.rays as f64
    })
}
