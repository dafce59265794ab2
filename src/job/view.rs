//! `curvbake view`: the tuning page of one mesh as one call ([`view_file`]).

use crate::bake;
use crate::gltf::write;
use crate::memory::{self, Limit};
use crate::view::{self, Page, ViewOptions};
use crate::{Context, Result};
use std::path::PathBuf;

/// A tuning page: one mesh of `input` with its curvature lighting, written as one
/// self-contained HTML file `output`.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewJob {
    /// A .gltf, .glb or .obj file.
    pub input: PathBuf,
    /// The HTML file to write.
    pub output: PathBuf,
    /// Mesh, effects, AO overlay, rays, weld tolerance.
    pub options: ViewOptions,
    /// Read URIs outside the input's folder (never network URIs).
    pub allow_external_uris: bool,
    /// Memory it may use; `None`: `CURVBAKE_MAX_MEMORY`, else the available memory.
    pub max_memory: Option<Limit>,
}

/// Runs a [`ViewJob`]: load; when the mesh has no curvature the page can read, bake the
/// document in memory with `curvbake bake`'s defaults (a calibrated material's curvature as
/// the bake would use it) and say so in the notes; build the page; write it atomically
/// (never over the input or a file it references). Nothing is written on error.
pub fn view_file(job: &ViewJob) -> Result<Page> {
    let input = job.input.display().to_string();
    let limit = super::limit_or_default(&job.max_memory)?;
    super::check_load(&job.input, &limit)?;
    let mut doc = crate::load::load_input(&job.input, job.allow_external_uris)?;
    super::guard_inputs(&doc, &job.input).claim(&job.output, "-o")?;
    let baked = view::baked_curvature(&doc, job.options.mesh).with_context(|| input.clone())?;
    let held: usize = doc.buffers.iter().map(Vec::len).sum();
    let mut need = memory::calibrate_need(&doc, 1).saturating_add(held as u64);
    if !baked {
        need = need.saturating_add(memory::bake_need(&doc, false, false));
    }
    memory::check(need, &limit, "the page").with_context(|| input.clone())?;
    let mut notes = Vec::new();
    if !baked {
        let settings = super::BakeSettings {
            weld_tolerance: job.options.weld_tolerance,
            ..Default::default()
        };
        let mut opts = settings.options()?;
        super::apply_calibrated_curvature(&doc, &settings.curvature, &mut opts)
            .with_context(|| input.clone())?;
        bake::bake(&mut doc, &opts, &mut |_, _| {}).with_context(|| input.clone())?;
        notes.push(format!(
            "mesh {} had no baked curvature: baked in memory with `curvbake bake`'s defaults",
            job.options.mesh
        ));
    }
    let title = job
        .input
        .file_name()
        .map_or(input.clone(), |n| n.to_string_lossy().into_owned());
    let page = view::page(&doc, &job.options, &title, notes).with_context(|| input.clone())?;
    write::atomic_write(&job.output, page.html.clone().into_bytes())
        .with_context(|| format!("-o {}", job.output.display()))?;
    Ok(page)
}
