//! `curvbake shader`: the flags -> a [`ShaderJob`], one call to [`job::shader_text`] (a WGSL
//! or GLSL snippet of the curvature lighting model holding only the chosen effects, or with
//! `--eval-grid` the f64 reference model's values as JSON), printed once it all succeeded.

use curvbake::job::{self, ShaderJob};
use curvbake::shading::{effects::Effects, Language};
use curvbake::{Context, Result};
use std::path::PathBuf;

/// `--effects` of `shader`: a list, `none` for the standard model.
fn parse_effects(list: &str) -> Result<Effects> {
    Effects::from_list(list).context("--effects")
}

#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
  curvbake shader --lang wgsl > curvature_lighting.wgsl\n  \
  curvbake shader --lang glsl --effects diffuse-gain\n  \
  curvbake shader --lang glsl --scene lit.glb > lit_lighting.glsl\n  \
  curvbake shader --eval-grid inputs.json > reference.json\n\n\
The snippet's header states the model, its safe form and the sign convention (C = -H * scale).")]
pub struct ShaderArgs {
    /// Shader language: wgsl or glsl (GLSL ES 3.00 / 330 core; you supply the #version line).
    #[arg(
        long,
        value_name = "wgsl|glsl",
        required_unless_present = "eval_grid",
        value_parser = Language::parse
    )]
    pub lang: Option<Language>,
    /// Effects to include, comma separated: diffuse-gain, ambient-attenuation, or none
    /// (the standard model). Default: both.
    #[arg(long, value_name = "LIST", conflicts_with = "scene", value_parser = parse_effects)]
    pub effects: Option<Effects>,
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
    /// The map variant: the curvature sampled and decoded from a `curvbake texture` map
    /// (curv_sample_map, curv_map_decode) instead of the vertex attribute. With --scene it is
    /// chosen when a material records a map.
    #[arg(long, conflicts_with_all = ["scene", "eval_grid"])]
    pub map: bool,
}

/// `curvbake shader`: the text on stdout, written only once everything succeeded.
pub fn run(args: ShaderArgs) -> Result<()> {
    let job = match (&args.eval_grid, args.lang, &args.scene) {
        (Some(path), _, _) => ShaderJob::EvalGrid(path.clone()),
        (None, Some(lang), Some(path)) => ShaderJob::Scene {
            lang,
            path: path.clone(),
        },
        (None, Some(lang), None) => {
            let effects = match args.effects {
                Some(e) => e,
                None => Effects::from_list("diffuse-gain,ambient-attenuation")?,
            };
            if args.map {
                ShaderJob::MapSnippet { lang, effects }
            } else {
                ShaderJob::Snippet { lang, effects }
            }
        }
        (None, None, _) => curvbake::bail_usage!("give --lang wgsl|glsl"),
    };
    let text = job::shader_text(&job)?;
    super::out::stdout(text.as_bytes());
    Ok(())
}
