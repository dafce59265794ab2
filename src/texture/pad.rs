//! Gutter padding by dilation: texels outside every triangle take the mean of their filled
//! 8-neighbours, one ring per pass, so bilinear filtering and mip levels near a chart's edge
//! read the chart's own values instead of the background.

use rayon::prelude::*;

/// The default padding for a `size`-pixel map: enough for mip levels down to 64 px (a mip
/// level L texel spans 2^L base texels, so a gutter of size / 64 keeps charts apart down to
/// the level where the map is 64 px wide), and at least 2 px for bilinear filtering.
pub fn default_padding(size: usize) -> usize {
    (size / 64).max(2)
}

/// Dilates `value` (row-major `width` x `height`) into the texels where `filled` is false,
/// `passes` rings deep; returns how many texels were filled. Texels still empty afterwards
/// keep their value (the caller's background). Each pass computes its ring from the previous
/// pass's texels only, so the order of work does not matter. Cost: one parallel scan for
/// the first ring, then O(9 x filled texels).
pub fn dilate(
    value: &mut [f64],
    filled: &mut [bool],
    width: usize,
    height: usize,
    passes: usize,
) -> usize {
    let neighbours = |i: usize| {
        let (x, y) = ((i % width) as i64, (i / width) as i64);
        (-1i64..=1)
            .flat_map(move |dy| (-1i64..=1).map(move |dx| (x + dx, y + dy)))
            .filter(move |&(xx, yy)| {
                (xx, yy) != (x, y) && xx >= 0 && yy >= 0 && xx < width as i64 && yy < height as i64
            })
            .map(move |(xx, yy)| yy as usize * width + xx as usize)
    };
    let f = &*filled;
    let mut ring: Vec<usize> = (0..width * height)
        .into_par_iter()
        .filter(|&i| !f[i] && neighbours(i).any(|j| f[j]))
        .collect();
    let mut queued = vec![false; width * height];
    let mut total = 0;
    for _ in 0..passes {
        if ring.is_empty() {
            break;
        }
        let means: Vec<f64> = ring
            .iter()
            .map(|&i| {
                let (mut sum, mut n) = (0.0, 0u32);
                for j in neighbours(i).filter(|&j| filled[j]) {
                    sum += value[j];
                    n += 1;
                }
                sum / n as f64
            })
            .collect();
        for (&i, &m) in ring.iter().zip(&means) {
            value[i] = m;
            filled[i] = true;
        }
        total += ring.len();
        let mut next = Vec::new();
        for &i in &ring {
            for j in neighbours(i) {
                if !filled[j] && !queued[j] {
                    queued[j] = true;
                    next.push(j);
                }
            }
        }
        ring = next;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dilation_grows_one_ring_per_pass_with_the_neighbours_mean() {
        let (w, h) = (7, 7);
        let mut v = vec![0.0; w * h];
        let mut f = vec![false; w * h];
        v[3 * w + 3] = 2.0;
        f[3 * w + 3] = true;
        let added = dilate(&mut v, &mut f, w, h, 1);
        assert_eq!(added, 8);
        assert!(v[2 * w + 2] == 2.0 && v[4 * w + 3] == 2.0 && !f[w + 1]);
        let added = dilate(&mut v, &mut f, w, h, 10);
        assert_eq!(added, w * h - 9);
        assert!(v.iter().all(|&x| x == 2.0));
    }

    #[test]
    fn a_gutter_between_two_charts_meets_in_the_middle() {
        let (w, h) = (6, 1);
        let mut v = vec![-1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let mut f = vec![true, false, false, false, false, true];
        dilate(&mut v, &mut f, w, h, default_padding(64));
        assert_eq!(v, vec![-1.0, -1.0, -1.0, 1.0, 1.0, 1.0]);
        assert_eq!(default_padding(2048), 32);
    }
}
