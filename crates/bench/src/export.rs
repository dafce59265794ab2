//! Writes the benchmark's meshes as `.npy` files plus a `manifest.json`, for Python peers.
//!
//! Layout: `DIR/<size>-<surface>-n<noise>/{positions,triangles,analytic,mask}.npy` and
//! `h_<setting>.npy` for each exported curvbake estimate; `DIR/manifest.json` lists the cases.

use super::cases::Case;
use super::npy;
use curvbake::{Context, Result};
use serde::Serialize;
use std::path::Path;

/// One exported case, as listed in the manifest.
#[derive(Debug, Clone, Serialize)]
pub struct ExportedCase {
    /// Sub-directory name relative to the export directory.
    pub dir: String,
    pub size: String,
    pub surface: String,
    pub noise: f64,
    pub vertices: usize,
    pub triangles: usize,
    pub mean_edge_length: f64,
    /// Setting ids with an `h_<id>.npy` file.
    pub estimates: Vec<String>,
}

/// Writes `case` and its `estimates` (setting id, per-vertex H) under `dir`.
///
/// `positions` (n, 3) f64, `triangles` (m, 3) u32, `analytic` (n,) f64 mean curvature,
/// `mask` (n,) u8 (1 = vertex counted by the error metric), `h_<id>` (n,) f64.
pub fn write_case(
    dir: &Path,
    size: &str,
    case: &Case,
    estimates: &[(String, Vec<f64>)],
) -> Result<ExportedCase> {
    let name = format!("{size}-{}-n{}", case.surface.name(), case.noise);
    let sub = dir.join(&name);
    std::fs::create_dir_all(&sub).with_context(|| format!("cannot create {}", sub.display()))?;
    let n = case.mesh.vertex_count();
    let flat_pos: Vec<f64> = case.mesh.positions.iter().flatten().copied().collect();
    let flat_tri: Vec<u32> = case.mesh.triangles.iter().flatten().copied().collect();
    npy::write(&sub.join("positions.npy"), &flat_pos, &[n, 3])?;
    npy::write(
        &sub.join("triangles.npy"),
        &flat_tri,
        &[case.mesh.triangles.len(), 3],
    )?;
    npy::write(&sub.join("analytic.npy"), &case.analytic.mean, &[n])?;
    let mask: Vec<u8> = case.analytic.interior.iter().map(|&m| m as u8).collect();
    npy::write(&sub.join("mask.npy"), &mask, &[n])?;
    for (id, values) in estimates {
        npy::write(&sub.join(format!("h_{id}.npy")), values, &[n])?;
    }
    Ok(ExportedCase {
        dir: name,
        size: size.to_string(),
        surface: case.surface.name().to_string(),
        noise: case.noise,
        vertices: n,
        triangles: case.mesh.triangles.len(),
        mean_edge_length: case.mean_edge,
        estimates: estimates.iter().map(|(id, _)| id.clone()).collect(),
    })
}

/// Writes `dir/manifest.json` listing `cases`.
pub fn write_manifest(dir: &Path, cases: &[ExportedCase]) -> Result<()> {
    let path = dir.join("manifest.json");
    let text = serde_json::to_string_pretty(&serde_json::json!({
        "format": "curvbake bench export 1",
        "metric": "sqrt(mean((|h| - |H|)^2)) / mean(|H|) over mask",
        "cases": cases,
    }))?;
    std::fs::write(&path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}
