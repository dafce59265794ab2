//! Ray-traced lighting references and the calibration of the curvature lighting model
//! against them.
//!
//! - [`bvh`]: the ray-tracing acceleration structure (why hand-written: see its docs).
//! - [`sampling`]: stratified cosine-weighted hemisphere directions and the fixed light set.
//! - [`ao`]: ambient occlusion per vertex.
//! - [`inscatter`]: direct light and one-bounce inscattering per vertex, and their gain.
//! - [`fit`]: weighted least-squares fits of `k * A_A` to AO and of `G_D` to the gain.
//! - [`source`]: a glTF document's meshes as welded surfaces with per-triangle materials
//!   (the bake's weld).
//! - [`rig`]: the light rigs references are traced under (`--rig`).
//! - [`check`]: whether a fitted effect brings the shaded image closer to the reference.
//! - [`calibrate`]: per material, the curvature scale and the model's parameters; the
//!   `calibration` record.
//!
//! Units: distances (AO distance, ray offset, curvature radius) are fractions of each mesh's
//! bounding-box diagonal; the lighting curvature is scale-free, `C = -H * diagonal`
//! ([`curvature_options`]). Everything is deterministic: seeded per vertex, fixed chunks.
//! Depends on `mesh`, `curvature`, `shading::model`/`effects` and (in [`source`]) the glTF
//! decoders; never writes files.

pub mod ao;
pub mod bvh;
pub mod calibrate;
pub mod check;
pub mod fit;
pub mod inscatter;
pub mod rig;
pub mod sampling;
pub mod source;

use crate::curvature::{self, Neighborhood, Normalize, Options, Preset};
use crate::mesh::normals::vertex_normals;
use crate::mesh::topology::Topology;
use crate::mesh::TriMesh;
use crate::shading::model::curv_from_baked;
use crate::{bail, Result};

/// Rays leave `RAY_OFFSET` x the diagonal off the surface (along the vertex normal).
pub const RAY_OFFSET: f64 = 1e-4;
/// Default AO distance, in units of the bounding-box diagonal.
pub const DEFAULT_AO_DISTANCE: f64 = 0.05;
/// Default rays per vertex.
pub const DEFAULT_RAYS: usize = 128;
/// Default albedo of the one-bounce reference (snow-like).
pub const DEFAULT_ALBEDO: f64 = 0.8;
/// Default seed of the per-vertex sample streams.
pub const DEFAULT_SEED: u64 = 1;
/// Curvature radii the calibration tries, in units of the diagonal (the range where
/// curvature measured best against AO on scanned, sculpted and CAD meshes).
pub const CURVATURE_RADII: [f64; 4] = [0.005, 0.01, 0.02, 0.04];

/// How the references are traced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayOptions {
    /// Directions per vertex (>= 1; the calibration's default is 128).
    pub rays: usize,
    /// AO distance `d`, a fraction of the diagonal.
    pub ao_distance: f64,
    /// Lambertian albedo of the bounce.
    pub albedo: f64,
    /// Seed of the per-vertex sample streams (results are a function of it and the input).
    pub seed: u64,
}

impl Default for RayOptions {
    fn default() -> Self {
        RayOptions {
            rays: DEFAULT_RAYS,
            ao_distance: DEFAULT_AO_DISTANCE,
            albedo: DEFAULT_ALBEDO,
            seed: DEFAULT_SEED,
        }
    }
}

impl RayOptions {
    /// Checks the ranges; the message names the option.
    pub fn validate(&self) -> Result<()> {
        if !(1..=1 << 16).contains(&self.rays) {
            bail!("--rays must be in 1..=65536, got {}", self.rays);
        }
        if !(self.ao_distance.is_finite() && self.ao_distance > 0.0) {
            bail!("--ao-distance must be finite and > 0 (a fraction of the bounding-box diagonal), got {}", self.ao_distance);
        }
        if !(self.albedo.is_finite() && (0.0..=1.0).contains(&self.albedo)) {
            bail!("--albedo must be in [0, 1], got {}", self.albedo);
        }
        Ok(())
    }
}

/// A mesh ready for ray tracing: positions, triangles, unit vertex normals (zero where
/// undefined), the hierarchy and the bounding-box diagonal.
pub struct Surface {
    /// The welded mesh.
    pub mesh: TriMesh,
    /// Unit vertex normals, pointing outwards; zero where undefined.
    pub normals: Vec<[f64; 3]>,
    /// The ray-tracing hierarchy over `mesh`.
    pub bvh: bvh::Bvh,
    /// Bounding-box diagonal (mesh units).
    pub diagonal: f64,
    /// +1, or -1 when a closed mesh is wound inside out ([`orientation`]); `normals` are then
    /// already flipped to point outwards, and the curvature the estimator returns (signed by
    /// the winding) must be multiplied by it too.
    pub orientation: f64,
    positions_len: usize,
}

impl Surface {
    /// Topology, area-weighted vertex normals ([`vertex_normals`], the estimator's) and the
    /// hierarchy. Errors on an invalid mesh. Cost: O(T log T).
    pub fn new(mesh: TriMesh) -> Result<Surface> {
        let topo = Topology::build(&mesh)?;
        // Only a closed surface has an inside to be turned out: an open one (a bowl, a
        // terrain patch) keeps the side its winding gives.
        let closed = (0..mesh.positions.len()).all(|v| !topo.is_boundary(v));
        let orientation = if closed { orientation(&mesh) } else { 1.0 };
        let mut normals = vertex_normals(&mesh.positions, &topo);
        if orientation < 0.0 {
            normals.iter_mut().for_each(|n| *n = n.map(|x| -x));
        }
        let bvh = bvh::Bvh::build(&mesh.positions, &mesh.triangles);
        let diagonal = mesh.bbox_diagonal();
        Ok(Surface {
            positions_len: mesh.positions.len(),
            mesh,
            normals,
            bvh,
            diagonal,
            orientation,
        })
    }

    /// Ray offset in mesh units.
    pub fn ray_offset(&self) -> f64 {
        RAY_OFFSET * self.diagonal
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions_len
    }
}

/// Field access used by the tracers.
impl std::ops::Deref for Surface {
    type Target = TriMesh;
    fn deref(&self) -> &TriMesh {
        &self.mesh
    }
}

/// -1 when the mesh is wound inside out (its triangles' area vectors point, on the whole,
/// towards the centre: `sum_t (centroid_t - centre) . area_t < 0`, which is 3x the signed
/// volume for a closed mesh), else +1. Scans sometimes come wound inside out; their vertex
/// normals then point inwards, and rays along them would trace the interior. O(T).
pub fn orientation(mesh: &TriMesh) -> f64 {
    let n = mesh.positions.len().max(1) as f64;
    let c: [f64; 3] = std::array::from_fn(|k| mesh.positions.iter().map(|p| p[k]).sum::<f64>() / n);
    let mut s = 0.0;
    for t in &mesh.triangles {
        let [a, b, d] = t.map(|v| crate::mesh::sub(mesh.positions[v as usize], c));
        s += crate::mesh::dot(a, crate::mesh::cross(b, d));
    }
    if s < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// The curvature the lighting uses at metric radius `radius` (a fraction of the diagonal):
/// a degree-2 quadric fit (the paper's) over the metric ball of `radius` x diagonal, no
/// smoothing, normalised by the diagonal (`--normalize bbox`), so a baked value `H` gives
/// the model's `C = -H` (scale 1). `curvbake bake` uses exactly these options for a
/// material with a calibration, so the baked values and the parameters agree as written.
pub fn curvature_options(radius: f64) -> Options {
    // `fast` is the paper's unsmoothed degree-2 fit; only the neighbourhood and units differ.
    let fast = Options::from_preset(Preset::Fast);
    Options {
        method: fast
            .method
            .with_fixed(Some(Neighborhood::RadiusDiagonal(radius)), None, None),
        normalize: Normalize::BBox,
        ..fast
    }
}

/// The model's `C` per vertex from [`curvature_options`]`(radius)` (or from `opts` when
/// given): `C = curv_from_baked(H, 1)`. Every value finite.
pub fn model_curvature(mesh: &TriMesh, opts: &Options) -> Result<Vec<f64>> {
    let c = curvature::estimate(mesh, opts, curvature::Inputs::default())?.curvature;
    Ok(c.mean.iter().map(|&h| curv_from_baked(h, 1.0)).collect())
}
