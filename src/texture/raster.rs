//! Triangles in UV space -> which triangle covers each sub-sample of each texel.
//!
//! The image is cut into bands of [`BAND_ROWS`] texel rows; each band rasterises the
//! triangles overlapping it, in index order, into its own sub-sample buffer, so bands run in
//! parallel and the result is the same for any thread count. A sub-sample belongs to the
//! lowest-numbered triangle covering it (overlapping and mirrored UVs: explicit, counted);
//! edges follow the top-left fill rule, so a sample on an edge shared by two triangles
//! belongs to exactly one of them and seams between triangles are not counted as overlaps.

use super::supersample::Pattern;
use rayon::prelude::*;

/// Texel rows per band: a band's sub-sample buffer (rows x width x samples^2 u32) stays a
/// few MiB at 2048 px and 8x8 samples.
pub const BAND_ROWS: usize = 8;

/// No triangle covers the sub-sample.
pub const EMPTY: u32 = u32::MAX;

/// A triangle in texel coordinates (x = u * width, y = v * height), with its edge functions
/// oriented so that the inside is positive whatever its winding.
#[derive(Debug, Clone, Copy)]
struct Edges {
    /// Corner positions.
    p: [[f64; 2]; 3],
    /// Whether edge k (opposite corner k) is a top or left edge (samples exactly on it are in).
    top_left: [bool; 3],
    /// +1 for counter-clockwise in texel space, -1 for mirrored (clockwise).
    sign: f64,
}

impl Edges {
    fn new(p: [[f64; 2]; 3]) -> Option<Edges> {
        let area = cross(p[0], p[1], p[2]);
        if !(area.is_finite() && area != 0.0) {
            return None;
        }
        let sign = area.signum();
        let top_left = std::array::from_fn(|k| {
            let (a, b) = (p[(k + 1) % 3], p[(k + 2) % 3]);
            // Edge a -> b with the inside to its left once oriented counter-clockwise.
            let (dx, dy) = ((b[0] - a[0]) * sign, (b[1] - a[1]) * sign);
            (dy == 0.0 && dx < 0.0) || dy > 0.0
        });
        Some(Edges { p, top_left, sign })
    }

    /// Whether the point is inside (top-left rule on the edges).
    fn contains(&self, q: [f64; 2]) -> bool {
        (0..3).all(|k| {
            let w = cross(self.p[(k + 1) % 3], self.p[(k + 2) % 3], q) * self.sign;
            w > 0.0 || (w == 0.0 && self.top_left[k])
        })
    }
}

/// Twice the signed area of (a, b, c).
fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Barycentric weights of `q` in the triangle `p` (affine, may be outside [0, 1] by rounding).
pub fn barycentric(p: [[f64; 2]; 3], q: [f64; 2]) -> [f64; 3] {
    let area = cross(p[0], p[1], p[2]);
    let b1 = cross(p[0], q, p[2]) / area;
    let b2 = cross(p[0], p[1], q) / area;
    [1.0 - b1 - b2, b1, b2]
}

/// What the rasteriser found, besides the per-band sub-sample owners.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RasterCounts {
    /// Triangles with zero or non-finite UV area (cover nothing).
    pub degenerate_triangles: usize,
    /// Triangles whose UVs wind against the majority of the set (mirrored shells; which way
    /// the majority winds depends on the UV convention, so neither way is "mirrored" by
    /// itself), rasterised like the others.
    pub mirrored_triangles: usize,
    /// Triangles reaching outside the unit square (only the part inside is rasterised).
    pub outside_triangles: usize,
    /// Texels with a sub-sample covered by two or more triangles (the lowest-numbered kept).
    pub overlapping_texels: usize,
}

/// Triangles in texel coordinates and their bands, ready for [`rasterize_band`].
pub struct Prepared {
    edges: Vec<Option<Edges>>,
    /// Triangle indices overlapping each band, ascending.
    bins: Vec<Vec<u32>>,
    width: usize,
    height: usize,
    /// Counts known before rasterising.
    pub counts: RasterCounts,
}

impl Prepared {
    /// Texel-space corners of triangle `t` (it must have covered a sample).
    pub fn corners(&self, t: u32) -> [[f64; 2]; 3] {
        self.edges[t as usize]
            .expect("a covering triangle has edges")
            .p
    }
}

/// Bins `triangles` (corner indices into `uvs`) of a `width` x `height` image by band.
/// Cost: O(triangles + band entries).
pub fn prepare(uvs: &[[f64; 2]], triangles: &[[u32; 3]], width: usize, height: usize) -> Prepared {
    let bands = height.div_ceil(BAND_ROWS);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); bands];
    let mut counts = RasterCounts::default();
    let mut edges = Vec::with_capacity(triangles.len());
    let (mut clockwise, mut anticlockwise) = (0, 0);
    for (i, t) in triangles.iter().enumerate() {
        let uv = t.map(|v| uvs[v as usize]);
        let p = uv.map(|q| [q[0] * width as f64, q[1] * height as f64]);
        let e = Edges::new(p);
        match &e {
            None => counts.degenerate_triangles += 1,
            Some(e) => {
                if e.sign < 0.0 {
                    clockwise += 1;
                } else {
                    anticlockwise += 1;
                }
                if uv.iter().flatten().any(|&c| !(0.0..=1.0).contains(&c)) {
                    counts.outside_triangles += 1;
                }
                let lo = p.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min);
                let hi = p.iter().map(|q| q[1]).fold(f64::NEG_INFINITY, f64::max);
                let (lo, hi) = (lo.max(0.0), hi.min(height as f64 - 1e-9));
                if lo <= hi {
                    let (b0, b1) = (lo as usize / BAND_ROWS, hi as usize / BAND_ROWS);
                    for bin in &mut bins[b0..=b1.min(bands - 1)] {
                        bin.push(i as u32);
                    }
                }
            }
        }
        edges.push(e);
    }
    counts.mirrored_triangles = clockwise.min(anticlockwise);
    Prepared {
        edges,
        bins,
        width,
        height,
        counts,
    }
}

/// The sub-sample owners of band `band`: `rows x width x pattern.count()` triangle indices
/// ([`EMPTY`] where none), texel-major (all samples of a texel together, row by row).
/// Returns the buffer and the number of texels where a second triangle covered a sample.
pub fn rasterize_band(prep: &Prepared, band: usize, pattern: &Pattern) -> (Vec<u32>, usize) {
    let y0 = band * BAND_ROWS;
    let rows = BAND_ROWS.min(prep.height - y0);
    let n = pattern.count();
    let w = prep.width;
    let mut owner = vec![EMPTY; rows * w * n];
    let mut overlap = vec![false; rows * w];
    for &t in &prep.bins[band] {
        let e = prep.edges[t as usize].expect("binned triangles have edges");
        let xs = e.p.iter().map(|q| q[0]);
        let ys = e.p.iter().map(|q| q[1]);
        let x_lo = xs.clone().fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
        let x_hi = (xs.fold(f64::NEG_INFINITY, f64::max).floor() as i64).min(w as i64 - 1);
        let y_lo = (ys.clone().fold(f64::INFINITY, f64::min).floor() as i64).max(y0 as i64);
        let y_hi =
            (ys.fold(f64::NEG_INFINITY, f64::max).floor() as i64).min((y0 + rows) as i64 - 1);
        if x_hi < x_lo as i64 || y_hi < y_lo {
            continue;
        }
        for y in y_lo as usize..=y_hi as usize {
            for x in x_lo..=x_hi as usize {
                let texel = (y - y0) * w + x;
                for (s, off) in pattern.offsets().iter().enumerate() {
                    if !e.contains([x as f64 + off[0], y as f64 + off[1]]) {
                        continue;
                    }
                    let slot = &mut owner[texel * n + s];
                    if *slot == EMPTY {
                        *slot = t;
                    } else {
                        overlap[texel] = true;
                    }
                }
            }
        }
    }
    let overlapping = overlap.iter().filter(|&&o| o).count();
    (owner, overlapping)
}

/// Rasterises every band in parallel and hands each band's owners to `resolve(band, owners)`,
/// collecting its results in band order. Deterministic for any thread count.
pub fn for_each_band<T: Send>(
    prep: &Prepared,
    pattern: &Pattern,
    resolve: impl Fn(usize, &[u32]) -> T + Sync,
) -> (Vec<T>, usize) {
    let bands = prep.height.div_ceil(BAND_ROWS);
    let out: Vec<(T, usize)> = (0..bands)
        .into_par_iter()
        .map(|b| {
            let (owner, overlapping) = rasterize_band(prep, b, pattern);
            (resolve(b, &owner), overlapping)
        })
        .collect();
    let overlapping = out.iter().map(|o| o.1).sum();
    (out.into_iter().map(|o| o.0).collect(), overlapping)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn owners(
        uvs: &[[f64; 2]],
        tris: &[[u32; 3]],
        size: usize,
        s: u32,
    ) -> (Vec<u32>, Prepared, usize) {
        let prep = prepare(uvs, tris, size, size);
        let pattern = Pattern::grid(s).unwrap();
        let (bands, overlapping) = for_each_band(&prep, &pattern, |_, o| o.to_vec());
        (bands.concat(), prep, overlapping)
    }

    #[test]
    fn a_square_of_two_triangles_covers_every_sample_once() {
        let uvs = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        // One triangle each way round: the second is mirrored in UV space.
        let tris = [[0, 1, 2], [0, 3, 2]];
        let (o, prep, overlapping) = owners(&uvs, &tris, 16, 4);
        assert!(o.iter().all(|&t| t != EMPTY));
        assert_eq!(overlapping, 0, "the shared diagonal is no overlap");
        assert_eq!(prep.counts.mirrored_triangles, 1);
        // A set winding one way only has no mirrored triangle, either way round.
        for t in [[0, 1, 2], [0, 3, 2]] {
            assert_eq!(prepare(&uvs, &[t, t], 8, 8).counts.mirrored_triangles, 0);
        }
        let first = o.iter().filter(|&&t| t == 0).count();
        assert!(
            (first as f64 - o.len() as f64 / 2.0).abs() <= 16.0 * 4.0,
            "{first}"
        );
    }

    #[test]
    fn overlaps_keep_the_lowest_triangle_and_are_counted() {
        let uvs = [[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]];
        let (o, _, overlapping) = owners(&uvs, &[[0, 1, 2], [0, 2, 1]], 8, 2);
        assert!(o.iter().all(|&t| t == 0 || t == EMPTY));
        // The texels (i, j) with i + j <= 3 of the triangle's 4x4 texel block.
        assert_eq!(overlapping, 10);
    }

    #[test]
    fn outside_and_degenerate_triangles_are_counted() {
        let uvs = [[0.5, 0.5], [1.5, 0.5], [0.5, 1.5], [0.2, 0.2]];
        let (o, prep, _) = owners(&uvs, &[[0, 1, 2], [3, 3, 0]], 8, 2);
        assert_eq!(prep.counts.outside_triangles, 1);
        assert_eq!(prep.counts.degenerate_triangles, 1);
        // Only the lower-right quarter, inside the triangle's half of it.
        let covered = o.iter().filter(|&&t| t == 0).count();
        assert_eq!(covered, 4 * 4 * 4);
    }

    #[test]
    fn barycentric_weights_reproduce_the_point() {
        let p = [[0.0, 0.0], [4.0, 1.0], [1.0, 3.0]];
        let q = [1.7, 1.2];
        let b = barycentric(p, q);
        let r: [f64; 2] = std::array::from_fn(|k| b[0] * p[0][k] + b[1] * p[1][k] + b[2] * p[2][k]);
        assert!((r[0] - q[0]).abs() < 1e-12 && (r[1] - q[1]).abs() < 1e-12);
        assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}
