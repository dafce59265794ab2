//! Smoothing and clamping of a per-vertex scalar field (the curvature after estimation).

use crate::mesh::normals::triangle_area_vector;
use crate::mesh::topology::Topology;
use crate::mesh::{norm, CHUNK};
use rayon::prelude::*;

/// Barycentric vertex areas: a third of each incident valid triangle's area.
/// Deterministic (gathered per vertex in incident-triangle order). Cost: O(T), parallel.
pub fn vertex_areas(positions: &[[f64; 3]], topo: &Topology) -> Vec<f64> {
    let mut out = vec![0.0; topo.vertex_count()];
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, ch)| {
        for (k, o) in ch.iter_mut().enumerate() {
            *o = topo
                .triangles_of(c * CHUNK + k)
                .iter()
                .map(|&t| norm(triangle_area_vector(positions, topo.triangles[t as usize])))
                .sum::<f64>()
                / 6.0;
        }
    });
    out
}

/// Median of a non-empty slice (reorders it); the mean of the two middle values when even.
fn median(x: &mut [f64]) -> f64 {
    let n = x.len();
    let mid = n / 2;
    let (_, &mut hi, _) = x.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    if n % 2 == 1 {
        hi
    } else {
        let lo = x[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    }
}

/// Values farther than this many robust standard deviations (1.4826 x MAD) from the local
/// median are ignored by the robust smoother — the usual 3-sigma rule.
const ROBUST_SIGMAS: f64 = 3.0;

/// The plain smoothing step of [`laplacian_smooth`] with its weights prepared once: each
/// vertex's clamped area and the sum over its neighbours, so repeated steps (the auto preset's
/// scale sweep) allocate nothing. Per-vertex areas, not per-edge copies: a step reads 8 B per
/// vertex instead of 8 B per CSR entry, gathered at the same indices as the values (the
/// step is memory-bound: see `bench/results/auto.md`). Results are
/// bit-identical to [`laplacian_smooth`]'s plain variant (same operations in the same order).
#[derive(Debug, Clone)]
pub struct Smoother {
    /// Vertex areas clamped to `f64::MIN_POSITIVE` (the weight of a vertex as a neighbour).
    weights: Vec<f64>,
    /// Per vertex: the sum of its neighbours' weights (0 for vertices without neighbours).
    sums: Vec<f64>,
}

impl Smoother {
    /// Prepares the weights from `areas` ([`vertex_areas`]). Cost O(V + E); 16 B per vertex.
    pub fn new(topo: &Topology, areas: &[f64]) -> Smoother {
        let weights: Vec<f64> = areas.iter().map(|&a| a.max(f64::MIN_POSITIVE)).collect();
        let sums = (0..topo.vertex_count())
            .map(|v| {
                topo.neighbors(v)
                    .iter()
                    .fold(0.0, |s, &w| s + weights[w as usize])
            })
            .collect();
        Smoother { weights, sums }
    }

    /// One step `next_i = h_i + step * (mean_i - h_i)` of every vertex (fixed chunks,
    /// parallel, thread-count independent). Requires slices of the vertex count.
    pub fn step(&self, topo: &Topology, cur: &[f64], next: &mut [f64], step: f64) {
        next.par_chunks_mut(CHUNK).enumerate().for_each(|(c, ch)| {
            for (k, o) in ch.iter_mut().enumerate() {
                let v = c * CHUNK + k;
                let (a, b) = (
                    topo.neighbor_offsets[v] as usize,
                    topo.neighbor_offsets[v + 1] as usize,
                );
                let h = cur[v];
                if a == b {
                    *o = h;
                    continue;
                }
                let mut swh = 0.0;
                for &w in &topo.neighbors[a..b] {
                    swh += self.weights[w as usize] * cur[w as usize];
                }
                let sw = self.sums[v];
                let target = if sw > 0.0 { swh / sw } else { h };
                *o = h + step * (target - h);
            }
        });
    }

    /// `iterations` steps of `values` in place, double-buffered through `buf`.
    pub fn run(
        &self,
        topo: &Topology,
        values: &mut Vec<f64>,
        buf: &mut Vec<f64>,
        iterations: u32,
        step: f64,
    ) {
        buf.resize(values.len(), 0.0);
        for _ in 0..iterations {
            self.step(topo, values, buf, step);
            std::mem::swap(values, buf);
        }
    }
}

/// `iterations` Jacobi steps of `h_i += step * (target_i - h_i)`.
///
/// Plain: `target_i` is the area-weighted mean of the one-ring neighbours' values (areas
/// from [`vertex_areas`], so dense regions do not dominate). Robust: `target_i` is the
/// area-weighted mean over the vertex and its neighbours after dropping values more than
/// `ROBUST_SIGMAS` robust deviations from their median, so isolated spikes are pulled in
/// and do not bleed into their neighbours. Vertices without neighbours keep their value.
///
/// Requires `values.len() == areas.len() == topo.vertex_count()`, `step` in (0, 1].
/// Deterministic and thread-count independent (double-buffered). Cost: O(iterations * E).
pub fn laplacian_smooth(
    values: &[f64],
    topo: &Topology,
    areas: &[f64],
    iterations: u32,
    step: f64,
    robust: bool,
) -> Vec<f64> {
    let mut cur = values.to_vec();
    if iterations == 0 {
        return cur;
    }
    let mut next = vec![0.0; cur.len()];
    if !robust {
        Smoother::new(topo, areas).run(topo, &mut cur, &mut next, iterations, step);
        return cur;
    }
    for _ in 0..iterations {
        next.par_chunks_mut(CHUNK).enumerate().for_each(|(c, ch)| {
            let mut buf: Vec<f64> = Vec::new();
            for (k, o) in ch.iter_mut().enumerate() {
                let v = c * CHUNK + k;
                let nb = topo.neighbors(v);
                let h = cur[v];
                if nb.is_empty() {
                    *o = h;
                    continue;
                }
                let (mut sw, mut swh) = (0.0, 0.0);
                buf.clear();
                buf.push(h);
                buf.extend(nb.iter().map(|&w| cur[w as usize]));
                let med = median(&mut buf);
                buf.iter_mut().for_each(|x| *x = (*x - med).abs());
                let cut = ROBUST_SIGMAS * 1.4826 * median(&mut buf);
                for (w, x) in std::iter::once(v as u32)
                    .chain(nb.iter().copied())
                    .map(|w| (w, cur[w as usize]))
                {
                    if (x - med).abs() <= cut {
                        let a = areas[w as usize].max(f64::MIN_POSITIVE);
                        sw += a;
                        swh += a * x;
                    }
                }
                let target = if sw > 0.0 { swh / sw } else { h };
                *o = h + step * (target - h);
            }
        });
        std::mem::swap(&mut cur, &mut next);
    }
    cur
}

/// The value at percentile `p` (0..=100) of `values` by the nearest-rank rule on a sorted copy.
/// Returns 0 for an empty slice. Cost: O(V) expected (selection), allocates a copy.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut c = values.to_vec();
    let n = c.len();
    let rank = ((p.clamp(0.0, 100.0) / 100.0) * (n - 1) as f64).round() as usize;
    *c.select_nth_unstable_by(rank.min(n - 1), |a, b| a.total_cmp(b))
        .1
}

/// Clamps `values` to `[percentile(p), percentile(100 - p)]`: a robust range that ignores the
/// most extreme `p` % on each side (spikes at creases, noise). Requires `0 <= p < 50`.
/// Returns the (low, high) bounds used. Cost: O(V).
pub fn clamp_percentiles(values: &mut [f64], p: f64) -> (f64, f64) {
    let lo = percentile(values, p);
    let hi = percentile(values, 100.0 - p);
    values.iter_mut().for_each(|x| *x = x.clamp(lo, hi));
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TriMesh;

    fn grid(n: u32) -> TriMesh {
        let mut p = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                p.push([i as f64, j as f64, 0.0]);
            }
        }
        let mut t = Vec::new();
        let id = |i: u32, j: u32| j * (n + 1) + i;
        for j in 0..n {
            for i in 0..n {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        TriMesh::new(p, t)
    }

    #[test]
    fn constant_field_is_a_fixed_point_and_spikes_are_removed_robustly() {
        let m = grid(8);
        let topo = Topology::build(&m).unwrap();
        let areas = vertex_areas(&m.positions, &topo);
        assert!((areas.iter().sum::<f64>() - 64.0).abs() < 1e-12);
        let mut vals = vec![2.0; m.positions.len()];
        assert_eq!(laplacian_smooth(&vals, &topo, &areas, 5, 0.5, false), vals);
        let spike = 40;
        vals[spike] = 100.0;
        let r = laplacian_smooth(&vals, &topo, &areas, 1, 1.0, true);
        // The spike is replaced by its neighbours' value and does not leak into them.
        assert_eq!(r[spike], 2.0);
        for &w in topo.neighbors(spike) {
            assert_eq!(r[w as usize], 2.0);
        }
        let p = laplacian_smooth(&vals, &topo, &areas, 1, 1.0, false);
        assert!(p[spike] == 2.0 && p[topo.neighbors(spike)[0] as usize] > 2.0);
        // The gathered-weights smoother is the plain path, so it matches it bit for bit.
        let (mut a, mut buf) = (vals.clone(), Vec::new());
        Smoother::new(&topo, &areas).run(&topo, &mut a, &mut buf, 3, 0.5);
        assert_eq!(a, laplacian_smooth(&vals, &topo, &areas, 3, 0.5, false));
    }

    #[test]
    fn percentile_clamp_bounds() {
        let mut v: Vec<f64> = (0..101).map(|i| i as f64).collect();
        v[3] = 1e9;
        let (lo, hi) = clamp_percentiles(&mut v, 2.0);
        assert_eq!((lo, hi), (2.0, 99.0)); // 3 was replaced by 1e9, shifting ranks
        assert!(v.iter().all(|&x| (2.0..=99.0).contains(&x)));
    }
}
