//! Supersampled coverage: an n x n grid of sub-samples per texel, and the texel's value from
//! the sub-samples its triangles cover.
//!
//! Each triangle covering part of a texel is sampled once, at the texel centre on its plane,
//! and weighted by the sub-samples it owns: a texel is the point sample at its centre that
//! bilinear filtering assumes, anti-aliased where triangles meet, and a high-poly source is
//! queried once per triangle and texel instead of once per sub-sample.

use super::raster::{barycentric, Prepared, EMPTY};
use super::SurfaceValue;
use crate::{bail_usage, Result};

/// Most sub-samples per texel side (8 x 8 = 64 per texel).
pub const MAX_SAMPLES: u32 = 8;

/// Sub-sample positions within a texel (offsets in [0, 1) from its corner).
#[derive(Debug, Clone, PartialEq)]
pub struct Pattern {
    offsets: Vec<[f64; 2]>,
}

impl Pattern {
    /// The regular `n` x `n` grid (`n` in 1..=8; 1 samples the texel centre only).
    pub fn grid(n: u32) -> Result<Pattern> {
        if !(1..=MAX_SAMPLES).contains(&n) {
            bail_usage!("--samples must be 1 to {MAX_SAMPLES} (an N x N grid per texel), got {n}");
        }
        let step = 1.0 / n as f64;
        let offsets = (0..n * n)
            .map(|i| {
                let (a, b) = (i % n, i / n);
                [(a as f64 + 0.5) * step, (b as f64 + 0.5) * step]
            })
            .collect();
        Ok(Pattern { offsets })
    }

    /// Sub-samples per texel.
    pub fn count(&self) -> usize {
        self.offsets.len()
    }

    /// The offsets, row by row.
    pub fn offsets(&self) -> &[[f64; 2]] {
        &self.offsets
    }
}

/// One texel's result: the coverage-weighted mean value and how many sub-samples had one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TexelValue {
    /// Mean over the covered sub-samples (finite).
    pub value: f64,
    /// Covered sub-samples that got a value (0: the texel is empty).
    pub covered: u16,
}

/// Most a triangle's plane is extended past its edges to reach a texel centre, in
/// barycentric weight: a texel a sliver barely touches is sampled inside it instead.
const MAX_EXTENSION: f64 = 1.0;

/// Where a triangle covering part of a texel is sampled: at the texel centre on the
/// triangle's plane (extended past its edges for an edge texel, so the bilinear filter
/// reconstructs the field up to the chart's edge and both sides of a seam meet at the same
/// value), or at the centroid of its sub-samples when the centre is too far outside it.
fn at_centre(p: [[f64; 2]; 3], centre: [f64; 2], centroid: [f64; 2]) -> [f64; 3] {
    let b = barycentric(p, centre);
    if b.iter().all(|w| w.is_finite() && *w >= -MAX_EXTENSION) {
        return b;
    }
    let b = barycentric(p, centroid).map(|w| w.clamp(0.0, 1.0));
    let total: f64 = b.iter().sum();
    b.map(|w| w / total)
}

/// The value of texel (`x`, `y`) from its sub-samples' owners (`owners`, [`Pattern::count`]
/// entries). Groups are formed in sub-sample order, so the sum's order is fixed.
pub fn resolve_texel(
    owners: &[u32],
    x: usize,
    y: usize,
    pattern: &Pattern,
    prep: &Prepared,
    surface: &dyn SurfaceValue,
) -> TexelValue {
    // At most 64 sub-samples: a small linear group list beats a map.
    let mut groups: [(u32, f64, f64, u16); MAX_SAMPLES as usize * MAX_SAMPLES as usize] =
        [(EMPTY, 0.0, 0.0, 0); (MAX_SAMPLES * MAX_SAMPLES) as usize];
    let mut n_groups = 0;
    for (s, &t) in owners.iter().enumerate() {
        if t == EMPTY {
            continue;
        }
        let off = pattern.offsets()[s];
        let g = match groups[..n_groups].iter().position(|g| g.0 == t) {
            Some(g) => g,
            None => {
                groups[n_groups] = (t, 0.0, 0.0, 0);
                n_groups += 1;
                n_groups - 1
            }
        };
        groups[g].1 += x as f64 + off[0];
        groups[g].2 += y as f64 + off[1];
        groups[g].3 += 1;
    }
    let (mut sum, mut covered) = (0.0, 0u16);
    let centre = [x as f64 + 0.5, y as f64 + 0.5];
    for &(t, sx, sy, n) in &groups[..n_groups] {
        let p = prep.corners(t);
        let b = at_centre(p, centre, [sx / n as f64, sy / n as f64]);
        if let Some(v) = surface.value(t, b) {
            sum += v * n as f64;
            covered += n;
        }
    }
    TexelValue {
        value: if covered > 0 {
            sum / covered as f64
        } else {
            0.0
        },
        covered,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_are_centred_and_bounded() {
        let p = Pattern::grid(4).unwrap();
        assert_eq!(p.count(), 16);
        let mean: [f64; 2] =
            std::array::from_fn(|k| p.offsets().iter().map(|o| o[k]).sum::<f64>() / 16.0);
        assert!((mean[0] - 0.5).abs() < 1e-12 && (mean[1] - 0.5).abs() < 1e-12);
        assert_eq!(Pattern::grid(1).unwrap().offsets(), &[[0.5, 0.5]]);
        assert!(Pattern::grid(0).is_err() && Pattern::grid(9).is_err());
    }
}
