//! curvbake: bake robust per-vertex mean curvature into glTF assets, and shade with it.
//!
//! The crate reads as a pipeline (see ARCHITECTURE.md):
//! `gltf`/`obj` (load) -> [`mesh`] (weld, topology) -> [`curvature`] (estimate, smooth,
//! normalise) -> [`bake`] (write attributes); [`shading`] (model, snippets, evaluator) beside it;
//! the CLI ([`cli`]) thin on top.
//!
//! Sign convention, used everywhere: mean curvature `H = (k1 + k2) / 2` is positive where the
//! surface is convex with respect to its outward normal (a sphere of radius r with outward
//! normals gives `H = +1/r`). The lighting model's `C` is positive in concave regions, so
//! `C = -H * scale` (see [`shading`]).

pub mod bake;
pub mod bench;
pub mod cli;
pub mod curvature;
pub mod error;
pub mod gltf;
pub mod lighting;
pub mod mesh;
pub mod obj;
pub mod preview;
pub mod shading;

pub use error::{Context, Error, Result};
