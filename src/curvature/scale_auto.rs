//! `--scale auto`: the length scale of [`super::scale`] chosen from the data, continuously.
//!
//! The scale is the smallest length at which the fitting ball spans a fixed turning of the
//! surface: the smallest `s >= FLOOR_EDGES * mean edge` with `s * kappa(s) >= TURNING`,
//! where `kappa(s)` is the area-weighted median, over an evenly strided subsample of
//! vertices, of the RMS curvature `sqrt((k1^2 + k2^2) / 2)` of the scale fit at `s` itself.
//! This is the scale-selection idea of scale-space analysis (Lindeberg 1998: a scale is
//! chosen where a normalised derivative measure reaches a fixed level; here the
//! dimensionless `s kappa`, the angle the normal turns across the ball), applied to the
//! Gaussian-weighted jet of [`super::scale`] in the spirit of the multi-scale fits of
//! Mellado, Guennebaud et al. 2012 (Growing Least Squares).
//!
//! Why it holds across tessellations and noise: `kappa(s)` is a property of the surface at
//! `s` (the fit integrates over area, not over samples), so a decimated copy measures the
//! same curve wherever it resolves `s`; normal noise raises `kappa` only at scales where
//! the fit's noise is a sizeable part of the signal, i.e. below the chosen one on meshes
//! whose noise is a fraction of an edge (0.1 mean edge moves the horse scan's choice by
//! 0.3 %). The choice is continuous in the data: the crossing is interpolated in log `s`
//! between ladder steps, the medians are of continuous per-vertex values, and the floor is a
//! `max`; no class thresholds.
//!
//! The floor `FLOOR_EDGES` mean edges is where the fit starts to change with `s` (its
//! Gaussian sigma, `s / 2`, reaches one local edge; below it the ball is the sampling's).
//! Cost: the ladder stops at the crossing; each step fits the subsample once
//! (`O(samples x points)`), a small part of the bake. Deterministic for any thread count
//! (fixed chunks, order-independent medians).

use super::scale::{probe, Prepared, Probe, ScaleScratch};
use crate::mesh::topology::Topology;
use rayon::prelude::*;

/// The smallest scale in mean edge lengths (see the module doc).
pub const FLOOR_EDGES: f64 = 2.0;
/// The turning `s * kappa(s)` (radians across the ball's scale) the chosen scale reaches.
pub const TURNING: f64 = 0.3;
/// Ladder steps per doubling of the scale.
const STEPS_PER_OCTAVE: f64 = 4.0;
/// The largest scale the ladder reaches, as a fraction of the bounding-box diagonal.
const MAX_DIAGONAL: f64 = 0.5;
/// Subsample size: `min(V, SAMPLES_BASE + V / SAMPLES_PER, SAMPLES_MAX)`.
const SAMPLES_BASE: usize = 256;
const SAMPLES_PER: usize = 32;
const SAMPLES_MAX: usize = 3000;

/// What the chooser measured and chose.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScaleChoice {
    /// The chosen scale in mesh units.
    pub length: f64,
    /// The mesh's mean edge length (mesh units).
    pub mean_edge: f64,
    /// The median RMS curvature at the chosen scale (1/mesh units; 0 where none was measured).
    pub kappa: f64,
    /// Whether the floor ([`FLOOR_EDGES`] mean edges) decided the scale: the surface turns
    /// by [`TURNING`] within less than the sampling resolves.
    pub floor: bool,
    /// Vertices sampled.
    pub samples: usize,
}

/// The `p`-th weighted percentile of `(value, weight)` pairs (non-finite values and
/// non-positive weights dropped); 0 when none is left.
fn weighted_percentile(mut v: Vec<(f64, f64)>, p: f64) -> f64 {
    v.retain(|x| x.0.is_finite() && x.1 > 0.0);
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = v.iter().map(|x| x.1).sum();
    let target = total * p / 100.0;
    let mut acc = 0.0;
    for &(x, w) in &v {
        acc += w;
        if acc >= target {
            return x;
        }
    }
    v[v.len() - 1].0
}

/// The RMS curvature of a probe.
fn rms_curvature(p: &Probe) -> f64 {
    ((p.k1 * p.k1 + p.k2 * p.k2) / 2.0).sqrt()
}

/// The probes at `picks` for one scale.
fn step(
    positions: &[[f64; 3]],
    topo: &Topology,
    pre: &Prepared,
    picks: &[usize],
    s: f64,
) -> Vec<Option<Probe>> {
    picks
        .par_chunks(16)
        .flat_map_iter(|ch| {
            let mut sc = ScaleScratch::default();
            ch.iter()
                .map(|&v| probe(positions, topo, pre, v, s, &mut sc))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Chooses the scale of `positions` (see the module doc). Always returns a finite length
/// > 0 (the floor, or 1 on a mesh without edges).
pub fn choose(positions: &[[f64; 3]], topo: &Topology) -> ScaleChoice {
    let n = topo.vertex_count();
    let mean_edge = topo.mean_edge_length(positions);
    let floor = FLOOR_EDGES * mean_edge;
    let count = n.min(SAMPLES_BASE + n / SAMPLES_PER).min(SAMPLES_MAX);
    let fallback = ScaleChoice {
        length: if floor.is_finite() && floor > 0.0 {
            floor
        } else {
            1.0
        },
        mean_edge: if mean_edge.is_finite() {
            mean_edge
        } else {
            0.0
        },
        kappa: 0.0,
        floor: true,
        samples: 0,
    };
    if count == 0 || !(floor.is_finite() && floor > 0.0) {
        return fallback;
    }
    let stride = n as f64 / count as f64;
    let picks: Vec<usize> = (0..count).map(|i| (i as f64 * stride) as usize).collect();
    let mut pre = Prepared::new(positions, topo, floor);
    let top = (MAX_DIAGONAL * crate::mesh::bbox_diagonal(positions)).max(floor);
    let ratio = 2f64.powf(1.0 / STEPS_PER_OCTAVE);
    let mut prev: Option<(f64, f64, f64)> = None; // (scale, s kappa, kappa)
    let mut s = floor;
    loop {
        pre.set_scale(s);
        let probes = step(positions, topo, &pre, &picks, s);
        let pairs: Vec<(f64, f64)> = probes
            .iter()
            .zip(&picks)
            .filter_map(|(p, &v)| p.map(|p| (rms_curvature(&p), pre.area(v))))
            .collect();
        let kappa = weighted_percentile(pairs, 50.0);
        let turn = s * kappa;
        if turn >= TURNING || s >= top {
            let (length, kappa) = match prev {
                // Interpolated in log s between the last step below and this one.
                Some((s0, t0, k0)) if turn > t0 && turn >= TURNING => {
                    let x = ((TURNING - t0) / (turn - t0)).clamp(0.0, 1.0);
                    let l = (s0.ln() + x * (s.ln() - s0.ln())).exp();
                    (l, k0 + x * (kappa - k0))
                }
                Some(_) => (s, kappa),
                None => (floor, kappa),
            };
            return ScaleChoice {
                length,
                mean_edge,
                kappa,
                floor: prev.is_none(),
                samples: count,
            };
        }
        prev = Some((s, turn, kappa));
        s = (s * ratio).min(top);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    /// On a sphere of radius r the RMS curvature is 1/r at every scale, so the choice is
    /// `TURNING r` on every triangulation fine enough to resolve it (within the ladder's
    /// interpolation and the fit's bias), and the floor on one that is not.
    #[test]
    fn a_sphere_chooses_a_fixed_turning_of_its_radius() {
        for (mesh, r) in [
            (shapes::geodesic_sphere(40, 2.0).mesh, 2.0),
            (shapes::uv_sphere(160, 80, 2.0).mesh, 2.0),
            (shapes::geodesic_sphere(40, 0.5).mesh, 0.5),
        ] {
            let topo = Topology::build(&mesh).unwrap();
            let c = choose(&mesh.positions, &topo);
            let want = TURNING * r;
            assert!(
                (c.length / want - 1.0).abs() < 0.06 && !c.floor,
                "r {r}: chose {} for {want}",
                c.length
            );
        }
        let coarse = shapes::geodesic_sphere(3, 1.0).mesh;
        let topo = Topology::build(&coarse).unwrap();
        let c = choose(&coarse.positions, &topo);
        assert!(c.floor && c.length == FLOOR_EDGES * c.mean_edge, "{c:?}");
    }

    /// Degenerate input chooses a finite, positive length without panicking.
    #[test]
    fn degenerate_meshes_choose_a_finite_length() {
        let lone = crate::mesh::TriMesh::new(
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [5.0, 5.0, 5.0]],
            vec![[0, 1, 2]],
        );
        let flat = crate::mesh::TriMesh::new(vec![[1.0; 3]; 3], vec![[0, 1, 2]]);
        for m in [lone, flat] {
            let topo = Topology::build(&m).unwrap();
            let c = choose(&m.positions, &topo);
            assert!(c.length.is_finite() && c.length > 0.0, "{c:?}");
        }
    }

    /// The same choice to the bit for any thread count.
    #[test]
    fn deterministic_for_any_thread_count() {
        let s = shapes::random_sphere(8000, 1.0, shapes::Sampling::Graded, 5).unwrap();
        let topo = Topology::build(&s.mesh).unwrap();
        let base = choose(&s.mesh.positions, &topo);
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let c = pool.install(|| choose(&s.mesh.positions, &topo));
            assert_eq!(
                c.length.to_bits(),
                base.length.to_bits(),
                "{threads} threads"
            );
        }
    }
}
