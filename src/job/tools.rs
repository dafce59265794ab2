//! The commands beside the bake, each one call: calibrate a file into a profile, render a
//! preview, inspect a file, a shader snippet's text.

use crate::gltf::write;
use crate::lighting::calibrate::{self, CalibrateOptions, Outcome};
use crate::memory::{self, Limit};
use crate::preview::{self, Figure, PreviewOptions, Timings};
use crate::shading::effects::Effects;
use crate::shading::snippet::CurvatureSource;
use crate::shading::{grid, scene, snippet, Language};
use crate::{bail_usage, Context, Result};
use std::path::PathBuf;

/// A calibration: fit the lighting model per material of `input` against ray-traced
/// references and write the profile to `output` (JSON that `BakeSettings::profile` accepts).
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrateJob {
    /// A .gltf, .glb or .obj file.
    pub input: PathBuf,
    /// The profile file to write.
    pub output: PathBuf,
    /// Effects to fit (not empty).
    pub effects: Effects,
    /// Materials (index or exact name) to calibrate; empty: all.
    pub materials: Vec<String>,
    /// Rays, candidate radii, weld tolerance.
    pub options: CalibrateOptions,
    /// Read URIs outside the input's folder (never network URIs).
    pub allow_external_uris: bool,
    /// Memory it may use; `None`: `CURVBAKE_MAX_MEMORY`, else the available memory.
    pub max_memory: Option<Limit>,
}

/// Runs a [`CalibrateJob`]: load, fit, write the profile atomically; returns what was fitted
/// (with timings). Nothing is written on error.
pub fn calibrate_file(job: &CalibrateJob) -> Result<Outcome> {
    if job.effects.is_empty() {
        bail_usage!("--effects names no effect");
    }
    let input = job.input.display().to_string();
    let limit = super::limit_or_default(&job.max_memory)?;
    super::check_load(&job.input, &limit)?;
    let mut doc = crate::load::load_input(&job.input, job.allow_external_uris)?;
    super::guard_inputs(&doc, &job.input).claim(&job.output, "-o")?;
    // As the bake does before it applies the profile: the same material indices and names.
    if job.materials.is_empty() {
        crate::gltf::materials::add_default(&mut doc.json).with_context(|| input.clone())?;
    }
    let held: usize = doc.buffers.iter().map(Vec::len).sum();
    let need = memory::calibrate_need(&doc, job.options.radii.len()).saturating_add(held as u64);
    memory::check(need, &limit, "the calibration").with_context(|| input.clone())?;
    let req = calibrate::requests(&doc.json, &job.materials, job.effects)
        .with_context(|| input.clone())?;
    let out = calibrate::calibrate(&doc, &req, &job.options).with_context(|| input.clone())?;
    let mut text = serde_json::to_vec_pretty(&calibrate::profile_json(&out, &doc.json))?;
    text.push(b'\n');
    write::atomic_write(&job.output, text)
        .with_context(|| format!("-o {}", job.output.display()))?;
    Ok(out)
}

/// A preview: the paper's Figure 3 for one mesh of `input`, with the ray-traced reference,
/// rendered on the CPU into the PNG `output`.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewJob {
    /// A .gltf, .glb or .obj file.
    pub input: PathBuf,
    /// The PNG to write.
    pub output: PathBuf,
    /// Mesh, size, view, light, effects, rays.
    pub options: PreviewOptions,
    /// Read URIs outside the input's folder (never network URIs).
    pub allow_external_uris: bool,
    /// Memory it may use; `None`: `CURVBAKE_MAX_MEMORY`, else the available memory.
    pub max_memory: Option<Limit>,
}

/// Runs a [`PreviewJob`]: load, render, write the PNG atomically; returns the figure (its
/// image and errors against the reference) and the stage times.
pub fn preview_file(job: &PreviewJob) -> Result<(Figure, Timings)> {
    let input = job.input.display().to_string();
    let limit = super::limit_or_default(&job.max_memory)?;
    super::check_load(&job.input, &limit)?;
    let mut doc = crate::load::load_input(&job.input, job.allow_external_uris)?;
    super::guard_inputs(&doc, &job.input).claim(&job.output, "-o")?;
    let held: usize = doc.buffers.iter().map(Vec::len).sum();
    let need =
        memory::preview_need(&doc, job.options.size, job.options.views).saturating_add(held as u64);
    memory::check(need, &limit, "the preview").with_context(|| input.clone())?;
    let (fig, t) = preview::preview(&mut doc, &job.options).with_context(|| input.clone())?;
    write::atomic_write(&job.output, fig.image.png()?)
        .with_context(|| format!("-o {}", job.output.display()))?;
    Ok((fig, t))
}

/// The tables `curvbake inspect` prints for `path` (meshes, primitives, attributes with the
/// value ranges read from the data, bake records). Errors name the file.
pub fn inspect_file(path: &std::path::Path, allow_external_uris: bool) -> Result<String> {
    let doc = crate::load::load_input(path, allow_external_uris)?;
    crate::inspect::render(&doc).with_context(|| path.display())
}

/// What `curvbake shader` prints.
#[derive(Debug, Clone, PartialEq)]
pub enum ShaderJob {
    /// A snippet holding these effects' functions.
    Snippet {
        /// WGSL or GLSL.
        lang: Language,
        /// The effects to include (empty: the standard model).
        effects: Effects,
    },
    /// A snippet for the effects a glTF's materials call for, each material's parameters
    /// listed in its header.
    Scene {
        /// WGSL or GLSL.
        lang: Language,
        /// The .gltf/.glb whose materials choose the effects.
        path: PathBuf,
    },
    /// The f64 reference model evaluated at the inputs of this JSON file, as JSON.
    EvalGrid(PathBuf),
    /// The map variant of a snippet: the curvature sampled from a `curvbake texture` map.
    MapSnippet {
        /// WGSL or GLSL.
        lang: Language,
        /// The effects to include (at least one: the standard model reads no curvature).
        effects: Effects,
    },
}

/// The text of a [`ShaderJob`] (a snippet, or the evaluated grid's JSON line).
pub fn shader_text(job: &ShaderJob) -> Result<String> {
    Ok(match job {
        ShaderJob::EvalGrid(path) => {
            let bytes = crate::files::read_regular(path, 1 << 30)
                .with_context(|| format!("{}: cannot read", path.display()))?;
            let input: serde_json::Value =
                serde_json::from_slice(&bytes).with_context(|| path.display())?;
            let out = grid::evaluate(&input).with_context(|| path.display())?;
            let mut s = serde_json::to_string(&out)?;
            s.push('\n');
            s
        }
        ShaderJob::Scene { lang, path } => {
            let json = crate::gltf::read_json(path)?;
            let materials = scene::material_effects(&json).with_context(|| path.display())?;
            let effects = scene::union(&materials);
            let mut notes = scene::notes(&path.display().to_string(), &materials, &effects);
            let maps = crate::texture::embed::map_notes(&json);
            let source = if maps.is_empty() || effects.is_empty() {
                CurvatureSource::Attribute
            } else {
                CurvatureSource::Map
            };
            notes.extend(maps);
            snippet::emit_from(*lang, &effects, source, &notes)
        }
        ShaderJob::Snippet { lang, effects } => snippet::emit(*lang, effects),
        ShaderJob::MapSnippet { lang, effects } => {
            if effects.is_empty() {
                crate::bail_usage!(
                    "--map needs at least one effect: the standard model reads no curvature"
                );
            }
            snippet::emit_from(*lang, effects, CurvatureSource::Map, &[])
        }
    })
}
