//! curvbake: bake robust per-vertex mean curvature into glTF assets, and shade with it.
//!
//! The crate reads as a pipeline (see ARCHITECTURE.md):
//! [`load`] (glTF/GLB via [`gltf`], OBJ via [`obj`]) -> [`mesh`] (weld, topology) ->
//! [`curvature`] (estimate, smooth, normalise) -> [`bake`] (write attributes) -> [`gltf::write`];
//! [`shading`] (model, snippets) beside it; [`inspect`] summarises a document. The `curvbake`
//! binary (its `cli` module) is thin on top; the benchmarks are the `curvbake-bench` crate and the reference shader evaluator is
//! the separate `shader-eval` crate (tests only).
//!
//! A library user's bake, end to end:
//!
//! ```no_run
//! # fn main() -> curvbake::Result<()> {
//! let mut doc = curvbake::load::load_input("in.glb".as_ref(), false)?;
//! let report = curvbake::bake::bake(&mut doc, &Default::default(), &mut |_, _| {})?;
//! curvbake::gltf::write::write(&doc, "out.glb".as_ref(), &Default::default())?;
//! # let _ = report; Ok(()) }
//! ```
//!
//! Sign convention, used everywhere: mean curvature `H = (k1 + k2) / 2` is positive where the
//! surface is convex with respect to its outward normal (a sphere of radius r with outward
//! normals gives `H = +1/r`). The lighting model's `C` is positive in concave regions, so
//! `C = -H * scale` (see [`shading`]).

pub mod bake;
pub mod curvature;
pub mod error;
pub mod files;
pub mod gltf;
pub mod inspect;
pub mod job;
pub mod lighting;
pub mod load;
pub mod memory;
pub mod mesh;
pub mod obj;
mod par;
pub mod preview;
pub mod shading;

pub use error::{Context, Error, ErrorKind, Result};
