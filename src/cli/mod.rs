//! Subcommands: argument structs -> library calls -> printed report. No processing here.

pub mod bake;
pub mod batch;
pub mod bench;
pub mod inspect;
pub mod shader;
