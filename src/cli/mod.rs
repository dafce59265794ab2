//! Subcommands: argument structs -> library calls -> printed report. No processing here.

pub mod bake;
pub mod bench;
pub mod calibrate;
pub mod inspect;
pub mod preview;
pub mod shader;
