//! The curvature lighting model and its WGSL/GLSL snippets. The reference evaluator that runs
//! the snippets' source in tests is the separate `shader-eval` crate (crates/shader-eval).
//!
//! - [`effects`]: which effects a material calls for (glTF `extras.curvature_lighting`), with
//!   their parameters; parsing, validation and union over a scene.
//! - [`model`]: the model in f64, in exactly the safe form the snippets compute; the reference
//!   for every snippet test. Sign convention: the model's `C` is positive in concave regions, the
//!   baked `H` positive on convex ones, `C = -H * scale` ([`model::curv_from_baked`]).
//! - [`snippet`]: the emitter; `shader_snippets/curvature_lighting.{wgsl,glsl}` are its output
//!   with both effects.
//! - [`scene`]: the effects a glTF scene's materials call for (`curvbake shader --scene`).
//! - [`grid`]: batch evaluation of the model from JSON (`curvbake shader --eval-grid`).
//!
//! Nothing here reads meshes or estimates curvature; only `effects` and `scene` know the glTF
//! JSON shape.

pub mod effects;
pub mod grid;
pub mod model;
pub mod scene;
pub mod snippet;

use crate::{bail, Result};

/// Shader source language of a snippet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Language {
    /// WGSL (WebGPU, Bevy).
    Wgsl,
    /// GLSL (OpenGL, WebGL2, three.js, Godot's shading language is close to it).
    Glsl,
}

impl Language {
    /// "WGSL" or "GLSL".
    pub fn name(self) -> &'static str {
        match self {
            Language::Wgsl => "WGSL",
            Language::Glsl => "GLSL",
        }
    }

    /// File extension of the shipped snippet: "wgsl" or "glsl".
    pub fn extension(self) -> &'static str {
        match self {
            Language::Wgsl => "wgsl",
            Language::Glsl => "glsl",
        }
    }

    /// Parses `wgsl` or `glsl` (case-insensitive).
    pub fn parse(s: &str) -> Result<Language> {
        match s.to_ascii_lowercase().as_str() {
            "wgsl" => Ok(Language::Wgsl),
            "glsl" => Ok(Language::Glsl),
            other => bail!("unknown shader language '{other}' (expected wgsl or glsl)"),
        }
    }
}
