//! The curvature lighting model, its WGSL/GLSL snippets and the naga-IR reference evaluator.

pub mod effects;
pub mod eval;
