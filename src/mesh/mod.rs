//! Triangle meshes and everything topological: welding, adjacency, neighbourhoods, normals.
//!
//! Knows nothing about file formats or least squares.

pub mod neighborhood;
pub mod normals;
pub mod shapes;
pub mod topology;
pub mod weld;

/// A triangle mesh: f64 positions and u32 vertex-index triangles.
///
/// Triangles may be degenerate (repeated index, zero area) and vertices may be unreferenced;
/// topology filters those out and counts them rather than failing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Self {
        TriMesh {
            positions,
            triangles,
        }
    }
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
}
