//! Subcommands: argument structs -> library calls -> printed report. No processing here.
//!
//! These modules belong to the binary, not the library: they name the library's items as
//! `crate::...` through the imports at the top of `main.rs`.

pub mod bake;
pub mod batch;
pub mod calibrate;
pub mod preview;
pub mod shader;

/// `curvbake inspect FILE`: one call to [`crate::inspect::render`], printed.
pub mod inspect {
    use crate::{Context, Result};
    use std::path::PathBuf;

    #[derive(clap::Args, Debug)]
    pub struct InspectArgs {
        /// A .gltf, .glb or .obj file.
        pub file: PathBuf,
        /// Read URIs outside the file's folder (absolute, `..`); network URIs are never fetched.
        #[arg(long)]
        pub allow_external_uris: bool,
    }

    pub fn run(a: InspectArgs) -> Result<()> {
        let doc = crate::load::load_input(&a.file, a.allow_external_uris)?;
        let text = crate::inspect::render(&doc).with_context(|| a.file.display())?;
        print!("{text}");
        Ok(())
    }
}
