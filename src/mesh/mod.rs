//! Triangle meshes and everything topological: welding, adjacency, neighbourhoods, normals.
//!
//! Knows nothing about file formats or least squares.

pub(crate) mod buffer;
pub mod neighborhood;
pub mod normals;
pub mod order;
pub(crate) mod rng;
/// Analytic test surfaces for the tests and the bench (feature `test-support`).
#[cfg(any(test, feature = "test-support"))]
pub mod shapes;
#[cfg(any(test, feature = "test-support"))]
pub mod sphere_hull;
pub mod topology;
pub mod weld;

use crate::par::first_where;
use crate::{bail, Result};

/// A triangle mesh: f64 positions and u32 vertex-index triangles.
///
/// Triangles may be degenerate (repeated index, zero area) and vertices may be unreferenced;
/// topology filters those out and counts them rather than failing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// Vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// A mesh of these positions and triangles (not validated here: the stages check).
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Self {
        TriMesh {
            positions,
            triangles,
        }
    }
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Checks what every algorithm here relies on: all positions finite, every triangle index
    /// `< vertex_count()`, and at most `u32::MAX` vertices.
    /// Returns an error naming the first offending vertex or triangle. Cost: O(V + T).
    pub fn validate(&self) -> Result<()> {
        validate_parts(&self.positions, &self.triangles)
    }

    /// Length of the axis-aligned bounding-box diagonal (0 for an empty mesh). O(V).
    pub fn bbox_diagonal(&self) -> f64 {
        bbox_diagonal(&self.positions)
    }
}

/// [`TriMesh::validate`] over plain slices.
pub fn validate_parts(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<()> {
    if positions.len() > u32::MAX as usize {
        bail!(
            "mesh has {} vertices; at most {} are supported",
            positions.len(),
            u32::MAX
        );
    }
    // Parallel scans; each reports the first offender.
    let bad_position = |p: &[f64; 3]| !p.iter().all(|c| c.is_finite());
    if let Some(i) = first_where(positions, bad_position) {
        bail!("vertex {i} has a non-finite position {:?}", positions[i]);
    }
    let n = positions.len() as u64;
    if let Some(t) = first_where(triangles, |t| t.iter().any(|&i| u64::from(i) >= n)) {
        bail!(
            "triangle {t} has vertex index out of range: {:?} with {} vertices",
            triangles[t],
            n
        );
    }
    Ok(())
}

/// Bounding-box diagonal of a point set (0 when empty). O(V).
pub fn bbox_diagonal(positions: &[[f64; 3]]) -> f64 {
    if positions.is_empty() {
        return 0.0;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let d = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

// Small 3-vector helpers shared by mesh and curvature code (one place for them).
#[inline]
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub(crate) fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
/// `a / |a|`, or `None` when `|a|` is zero or not finite.
#[inline]
pub(crate) fn normalized(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    if n > 0.0 && n.is_finite() {
        Some(scale(a, 1.0 / n))
    } else {
        None
    }
}

/// Vertices per parallel work item. Fixed (not derived from the thread count) so that any
/// per-chunk computation, and hence every result, is identical whatever the thread count.
pub(crate) const CHUNK: usize = 2048;
