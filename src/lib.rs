//! curvbake: bake robust per-vertex mean curvature into glTF assets, and shade with it.
//!
//! The crate reads as a pipeline (see ARCHITECTURE.md):
//! [`load`] (glTF/GLB via [`gltf`], OBJ via [`obj`]) -> [`mesh`] (weld, topology) ->
//! [`curvature`] (estimate, smooth, normalise) -> [`bake`] (write attributes) -> [`gltf::write`];
//! [`shading`] (model, snippets) beside it; [`inspect`] summarises a document; [`arrays`] is
//! the bake's curvature of one mesh given as plain arrays (the Python package's entry);
//! [`transfer`] carries per-vertex values to other points through the closest surface point. The
//! `curvbake` binary (its `cli` module) is thin on top; the benchmarks are the `curvbake-bench`
//! crate and the reference shader evaluator is
//! the separate `shader-eval` crate (tests only).
//!
//! A library user's bake, end to end, as `curvbake bake in.glb -o out.glb` runs it (memory
//! checks, effects and profiles, the calibrated-curvature rule, the atomic write):
//!
//! ```no_run
//! # fn main() -> curvbake::Result<()> {
//! use curvbake::job::{bake_file, BakeJob, BakeSettings};
//! let job = BakeJob {
//!     input: "in.glb".into(),
//!     output: "out.glb".into(),
//!     report: None,
//!     settings: BakeSettings::default(),
//! };
//! let report = bake_file(&job, &mut |_done, _total| {})?;
//! println!("baked {} primitive(s)", report.baked());
//! # Ok(()) }
//! ```
//!
//! [`bake::bake`] is the in-memory stage under it (a loaded [`gltf::Document`] in, the same
//! document with the attribute out); [`arrays::curvature`] gives the values for plain arrays.
//! Errors carry an [`ErrorKind`] (input, I/O, resource limit, usage).
//!
//! Sign convention, used everywhere: mean curvature `H = (k1 + k2) / 2` is positive where the
//! surface is convex with respect to its outward normal (a sphere of radius r with outward
//! normals gives `H = +1/r`). The lighting model's `C` is positive in concave regions, so
//! `C = -H * scale` (see [`shading`]).

#![warn(missing_docs)]

pub mod arrays;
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
pub mod texture;
pub mod transfer;
pub mod view;

pub use error::{Context, Error, ErrorKind, Result};
