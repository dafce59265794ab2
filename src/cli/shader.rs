//! `curvbake shader`: prints a WGSL or GLSL snippet of the curvature lighting model holding
//! only the chosen effects, or (`--eval-grid`) the f64 reference model's values as JSON.

use crate::shading::{effects::Effects, grid, scene, snippet, Language};
use crate::{Context, Result};
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
  curvbake shader --lang wgsl > curvature_lighting.wgsl\n  \
  curvbake shader --lang glsl --effects diffuse-gain\n  \
  curvbake shader --lang glsl --scene lit.glb > lit_lighting.glsl\n  \
  curvbake shader --eval-grid inputs.json > reference.json\n\n\
The snippet's header states the model, its safe form and the sign convention (C = -H * scale).")]
pub struct ShaderArgs {
    /// Shader language: wgsl or glsl (GLSL ES 3.00 / 330 core; you supply the #version line).
    #[arg(long, value_name = "wgsl|glsl", required_unless_present = "eval_grid")]
    pub lang: Option<String>,
    /// Effects to include, comma separated: diffuse-gain, ambient-attenuation, or none
    /// (the standard model). Default: both.
    #[arg(long, value_name = "LIST", conflicts_with = "scene")]
    pub effects: Option<String>,
    /// A .gltf/.glb whose materials choose the effects (extras.curvature_lighting); the header
    /// lists each material's parameters.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Instead of a snippet, evaluate the f64 reference model at the inputs in this JSON file
    /// and print the results as JSON. Input: {"diffuse_gain": [[c, alpha, mu, sigma], ...],
    /// "ambient_attenuation": [[c, lambda, gamma], ...], "from_baked": [[h, scale], ...], "shade":
    /// [[c, n3, l3, ambient3, diffuse3, specular3, alpha, mu, sigma, lambda, gamma], ...],
    /// "standard": [[n3, l3, ambient3, diffuse3, specular3], ...]}, any
    /// subset of keys; output: the same keys with one result per row.
    #[arg(long, value_name = "FILE.json", conflicts_with_all = ["lang", "effects", "scene"])]
    pub eval_grid: Option<PathBuf>,
}

pub fn run(args: ShaderArgs) -> Result<()> {
    let text = if let Some(path) = &args.eval_grid {
        let bytes = crate::files::read_regular(path, 1 << 30)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let input: serde_json::Value =
            serde_json::from_slice(&bytes).with_context(|| path.display())?;
        let out = grid::evaluate(&input).with_context(|| path.display())?;
        let mut s = serde_json::to_string(&out)?;
        s.push('\n');
        s
    } else {
        let lang = Language::parse(args.lang.as_deref().unwrap_or_default())?;
        match &args.scene {
            Some(path) => {
                let json = crate::gltf::read_json(path)?;
                let materials = scene::material_effects(&json).with_context(|| path.display())?;
                let effects = scene::union(&materials);
                let notes = scene::notes(&path.display().to_string(), &materials, &effects);
                snippet::emit_with_notes(lang, &effects, &notes)
            }
            None => {
                let effects = match &args.effects {
                    Some(list) => Effects::from_list(list).context("--effects")?,
                    None => Effects::from_list("diffuse-gain,ambient-attenuation")?,
                };
                snippet::emit(lang, &effects)
            }
        }
    };
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .context("cannot write to stdout")
}
