//! Per-vertex values carried from a source mesh to other points through the closest point on
//! the source's surface: the barycentric interpolation of the source's corner values at that
//! point (a hand-made LOD shaded with its LOD0's curvature, a texel whose cage ray missed).
//!
//! The closest point is [`NearestBvh`]'s exact answer (ties to the lowest triangle index), the
//! interpolation is in f64, and queries are independent, so the result is a function of the
//! inputs alone for any thread count. Cost: one O(T log T) build, then O(log T) per query
//! near the surface.

use rayon::prelude::*;

use crate::lighting::bvh::{Nearest, NearestBvh};
use crate::{bail, Result};

/// Queries per parallel task (fixed, so the split does not depend on the thread count).
const CHUNK: usize = 4096;

/// A source surface and its per-vertex values, ready for closest-point sampling.
#[derive(Debug, Clone)]
pub struct SurfaceSampler {
    tree: NearestBvh,
    triangles: Vec<[u32; 3]>,
    values: Vec<f64>,
    channels: usize,
}

/// Values sampled at many points.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampled {
    /// `channels` values per query point, in query order.
    pub values: Vec<f64>,
    /// Distance from each query point to its closest source point.
    pub distances: Vec<f64>,
}

impl Sampled {
    /// The largest distance from a query point to the source surface (0 with no queries).
    pub fn max_distance(&self) -> f64 {
        self.distances.iter().fold(0.0, |m, &d| m.max(d))
    }
}

impl SurfaceSampler {
    /// A sampler over `triangles` of `positions` with `channels` values per vertex
    /// (`values[v * channels + c]`). Refused: no channel, a value count that is not
    /// `channels` per vertex, a non-finite value, a triangle index out of range, or no
    /// triangle with finite corners.
    pub fn new(
        positions: &[[f64; 3]],
        triangles: &[[u32; 3]],
        values: Vec<f64>,
        channels: usize,
    ) -> Result<SurfaceSampler> {
        if channels == 0 || values.len() != positions.len() * channels {
            bail!(
                "the source has {} values for {} vertices x {channels} channels",
                values.len(),
                positions.len()
            );
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            bail!(
                "the source's value {} of vertex {} is not finite",
                i % channels,
                i / channels
            );
        }
        let n = positions.len();
        if let Some(t) = triangles
            .iter()
            .position(|t| t.iter().any(|&v| v as usize >= n))
        {
            bail!("source triangle {t} has a vertex index beyond the {n} vertices");
        }
        let tree = NearestBvh::build(positions, triangles);
        if tree.triangle_count() == 0 {
            bail!("the source has no triangle with finite corners to sample");
        }
        Ok(SurfaceSampler {
            tree,
            triangles: triangles.to_vec(),
            values,
            channels,
        })
    }

    /// Values per vertex of the source.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The closest source point to `p` and the values interpolated there (written to `out`,
    /// `channels` long); `None` when `p` is not finite.
    pub fn sample(&self, p: [f64; 3], out: &mut [f64]) -> Option<Nearest> {
        let n = self.tree.nearest(p)?;
        let corners = self.triangles[n.triangle as usize];
        for (c, o) in out.iter_mut().enumerate().take(self.channels) {
            *o = (0..3)
                .map(|k| n.weights[k] * self.values[corners[k] as usize * self.channels + c])
                .sum();
        }
        Some(n)
    }

    /// Values at the closest source point of every query point (in parallel over fixed
    /// chunks). Refused: a non-finite query point (named by its index).
    pub fn sample_all(&self, points: &[[f64; 3]]) -> Result<Sampled> {
        if let Some(i) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            bail!("query point {i} is not finite");
        }
        let ch = self.channels;
        let mut values = vec![0.0; points.len() * ch];
        let mut distances = vec![0.0; points.len()];
        values
            .par_chunks_mut(CHUNK * ch)
            .zip(distances.par_chunks_mut(CHUNK))
            .zip(points.par_chunks(CHUNK))
            .for_each(|((vals, dists), pts)| {
                for (i, p) in pts.iter().enumerate() {
                    // Finite points always have an answer (the tree is not empty).
                    if let Some(n) = self.sample(*p, &mut vals[i * ch..(i + 1) * ch]) {
                        dists[i] = n.distance;
                    }
                }
            });
        Ok(Sampled { values, distances })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{icosphere, Rng};

    #[test]
    fn a_linear_field_is_reproduced_on_the_surface() {
        // Values linear in position are interpolated exactly at points on the triangles, so
        // a query at a random point of a source triangle gets that field's value there.
        let s = icosphere(3, 1.0).mesh;
        let field = |p: [f64; 3]| [2.0 * p[0] - p[1] + 0.5 * p[2], p[2] - 3.0];
        let values: Vec<f64> = s.positions.iter().flat_map(|&p| field(p)).collect();
        let sampler = SurfaceSampler::new(&s.positions, &s.triangles, values, 2).unwrap();
        let mut rng = Rng::new(3);
        let points: Vec<[f64; 3]> = (0..2000)
            .map(|_| {
                let t = s.triangles[rng.below(s.triangles.len())];
                let (a, b) = (rng.uniform(), rng.uniform());
                let (u, v) = if a + b > 1.0 {
                    (1.0 - a, 1.0 - b)
                } else {
                    (a, b)
                };
                let c = t.map(|i| s.positions[i as usize]);
                std::array::from_fn(|k| c[0][k] + u * (c[1][k] - c[0][k]) + v * (c[2][k] - c[0][k]))
            })
            .collect();
        let out = sampler.sample_all(&points).unwrap();
        assert_eq!(out.values.len(), 2 * points.len());
        for (i, p) in points.iter().enumerate() {
            let want = field(*p);
            for (got, want) in out.values[2 * i..2 * i + 2].iter().zip(want) {
                assert!((got - want).abs() < 1e-12);
            }
            assert!(out.distances[i] < 1e-12);
        }
        assert!(out.max_distance() < 1e-12);
    }

    #[test]
    fn values_are_those_of_the_nearest_point_and_do_not_depend_on_threads() {
        let s = icosphere(2, 1.0).mesh;
        let values: Vec<f64> = (0..s.positions.len())
            .map(|i| (i as f64 * 0.37).sin())
            .collect();
        let sampler = SurfaceSampler::new(&s.positions, &s.triangles, values.clone(), 1).unwrap();
        let mut rng = Rng::new(8);
        let points: Vec<[f64; 3]> = (0..10_000)
            .map(|_| std::array::from_fn(|_| rng.uniform() * 3.0 - 1.5))
            .collect();
        let out = sampler.sample_all(&points).unwrap();
        for (i, &p) in points.iter().enumerate().step_by(97) {
            let n = sampler.tree.nearest(p).unwrap();
            let t = s.triangles[n.triangle as usize];
            let want: f64 = (0..3).map(|k| n.weights[k] * values[t[k] as usize]).sum();
            assert_eq!(out.values[i], want);
            assert_eq!(out.distances[i], n.distance);
        }
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        assert_eq!(one.install(|| sampler.sample_all(&points).unwrap()), out);
    }

    #[test]
    fn bad_sources_and_queries_are_refused() {
        let p = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let t = [[0, 1, 2]];
        let err = |r: Result<SurfaceSampler>| r.unwrap_err().to_string();
        assert!(err(SurfaceSampler::new(&p, &t, vec![0.0; 2], 1)).contains("2 values for 3"));
        assert!(err(SurfaceSampler::new(&p, &t, vec![], 0)).contains("0 channels"));
        assert!(
            err(SurfaceSampler::new(&p, &t, vec![0.0, f64::NAN, 0.0], 1))
                .contains("vertex 1 is not finite")
        );
        assert!(err(SurfaceSampler::new(&p, &[[0, 1, 3]], vec![0.0; 3], 1))
            .contains("triangle 0 has a vertex index"));
        assert!(err(SurfaceSampler::new(&p, &[], vec![0.0; 3], 1)).contains("no triangle"));
        let s = SurfaceSampler::new(&p, &t, vec![1.0, 2.0, 3.0], 1).unwrap();
        let e = s
            .sample_all(&[[0.0; 3], [f64::INFINITY, 0.0, 0.0]])
            .unwrap_err();
        assert!(e.to_string().contains("query point 1 is not finite"));
    }
}
