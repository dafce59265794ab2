//! A high-poly source's curvature at the points of a low-poly surface: from the point a
//! texel maps to on the low-poly, along its interpolated normal (both ways, within the cage
//! distance), the nearest hit on the source; where no ray hits, the source's closest point.

use super::surface::UvSurface;
use super::SurfaceValue;
use crate::lighting::bvh::Bvh;
use crate::mesh::normals::vertex_normals;
use crate::mesh::topology::Topology;
use crate::mesh::weld::weld_by_position;
use crate::transfer::SurfaceSampler;
use crate::{Context, Result};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The source: triangles, positions (mesh space, the low-poly's frame) and values per vertex.
pub struct Source {
    bvh: Bvh,
    nearest: SurfaceSampler,
    triangles: Vec<[u32; 3]>,
    values: Vec<f64>,
}

impl Source {
    /// Builds the ray and closest-point structures over the source's triangles; refused (as
    /// [`SurfaceSampler::new`]) when a value is not finite, an index is out of range or no
    /// triangle has finite corners. Cost: O(T log T).
    pub fn new(
        positions: &[[f64; 3]],
        triangles: Vec<[u32; 3]>,
        values: Vec<f64>,
    ) -> Result<Source> {
        let nearest = SurfaceSampler::new(positions, &triangles, values.clone(), 1)?;
        Ok(Source {
            bvh: Bvh::build(positions, &triangles),
            nearest,
            triangles,
            values,
        })
    }

    fn at(&self, triangle: u32, u: f32, v: f32) -> f64 {
        let t = self.triangles[triangle as usize];
        let (u, v) = (u as f64, v as f64);
        (1.0 - u - v) * self.values[t[0] as usize]
            + u * self.values[t[1] as usize]
            + v * self.values[t[2] as usize]
    }
}

/// How the samples of a map found the source (the report's counts).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ProjectionCounts {
    /// Samples whose normal ray met the source within the cage.
    pub ray_hits: usize,
    /// Samples that took the source's closest point instead.
    pub closest_point: usize,
    /// Samples with no value (a non-finite point on the low-poly).
    pub missed: usize,
}

/// The low-poly surface sampling a [`Source`]: a [`SurfaceValue`] for the rasteriser.
pub struct Projection<'a> {
    source: &'a Source,
    low: &'a UvSurface,
    normals: Vec<[f64; 3]>,
    cage: f32,
    hits: AtomicUsize,
    closest: AtomicUsize,
    missed: AtomicUsize,
}

impl<'a> Projection<'a> {
    /// `low` sampling `source` within `cage` (mesh units) along its normals: the NORMAL
    /// attribute, or area-weighted normals of the welded surface (so a UV seam does not split
    /// them). Errors name the welding step.
    pub fn new(source: &'a Source, low: &'a UvSurface, cage: f64) -> Result<Projection<'a>> {
        let normals = match &low.normals {
            Some(n) => n.clone(),
            None => {
                let w = weld_by_position(&low.positions, &low.triangles, 0.0)
                    .context("welding the low-poly for its normals")?;
                let topo = Topology::build(&w.mesh).context("the low-poly's topology")?;
                let n = vertex_normals(&w.mesh.positions, &topo);
                w.remap.iter().map(|&r| n[r as usize]).collect()
            }
        };
        Ok(Projection {
            source,
            low,
            normals,
            cage: cage as f32,
            hits: AtomicUsize::new(0),
            closest: AtomicUsize::new(0),
            missed: AtomicUsize::new(0),
        })
    }

    /// The counts so far (sums: the same for any thread count).
    pub fn counts(&self) -> ProjectionCounts {
        ProjectionCounts {
            ray_hits: self.hits.load(Ordering::Relaxed),
            closest_point: self.closest.load(Ordering::Relaxed),
            missed: self.missed.load(Ordering::Relaxed),
        }
    }
}

impl SurfaceValue for Projection<'_> {
    fn value(&self, triangle: u32, bary: [f64; 3]) -> Option<f64> {
        let t = self.low.triangles[triangle as usize];
        let mut p = [0.0; 3];
        let mut n = [0.0; 3];
        for k in 0..3 {
            for c in 0..3 {
                p[c] += bary[k] * self.low.positions[t[k] as usize][c];
                n[c] += bary[k] * self.normals[t[k] as usize][c];
            }
        }
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let bvh = &self.source.bvh;
        let o = bvh.local(p);
        if self.cage > 0.0 && len > 0.0 && len.is_finite() {
            let d = n.map(|x| (x / len) as f32);
            let back = d.map(|x| -x);
            // A hit at the point itself counts for either ray: both start just behind it.
            let eps = -1e-6 * self.cage;
            let front = bvh.closest(o, d, eps, self.cage);
            // Behind, only nearer than the front hit (the rear ray's boxes cull beyond it).
            let rear = bvh.closest(o, back, eps, front.map_or(self.cage, |h| h.t));
            let best = rear.or(front);
            if let Some(h) = best {
                self.hits.fetch_add(1, Ordering::Relaxed);
                return Some(self.source.at(h.triangle, h.u, h.v));
            }
        }
        let mut v = [0.0];
        if self.source.nearest.sample(p, &mut v).is_some() {
            self.closest.fetch_add(1, Ordering::Relaxed);
            return Some(v[0]);
        }
        self.missed.fetch_add(1, Ordering::Relaxed);
        None
    }
}
